"""Time discretisations of the memory flux: one module per scheme, one registry.

=================  =============================================  ==============  ========
name               kernels                                        order in Δt     graded
=================  =============================================  ==============  ========
``exponential``    exponential sums (Fickian, Jeffreys, user);    2               yes
                   fitted sums for Laplace kernels (renewal)
``gl``             Riemann-Liouville power law                    1               no
``l1``             Riemann-Liouville power law                    2-α; 1          yes
``soe``            Riemann-Liouville power law (fast L1)          as ``l1``       yes
``product``        any kernel integrable at 0                     2               no
``time_change``    local flux with a time-dependent diffusivity   2 in θ(t)       yes
                   (``time_change``: GaussianAnomalous); the
                   heat equation in θ by ``exponential``
=================  =============================================  ==============  ========

A scheme (:class:`Scheme`) declares what it supports, owns its weights and its state, and
advances it; :mod:`memdiff.integrator` runs the time loop around it; the weights are the pure
functions of :mod:`memdiff.quadrature`. Adding a scheme is one new module with a
:class:`Scheme` subclass and a call to :func:`register` (see docs/architecture.md).

Convolution rules registered with :func:`memdiff.quadrature.register` are schemes too: their
plan is stepped by the direct-history room (uniform steps) or the exponential one.

A kernel with a :attr:`~memdiff.kernels.MemoryKernel.time_change` is no convolution: only a scheme
that :attr:`~Scheme.runs_time_change` (``time_change``) runs it, and the registry asks
:meth:`Scheme.accepts`, not :meth:`Scheme.supports` alone, so every other scheme refuses it,
the registered ones and those of registered rules included.
"""

from __future__ import annotations

from .. import _validate, quadrature
from ..kernels import MemoryKernel
from ..quadrature import fitted
from ._rule import scheme_of_rule
from .base import Scheme, refusal, time_changed
from .exponential import ExponentialScheme, NaturalExponentialScheme
from .gl import GLScheme
from .l1 import L1Scheme
from .product import ProductScheme
from .soe import SOEScheme
from .time_change import TimeChangeScheme

__all__ = ["ExponentialScheme", "GLScheme", "L1Scheme", "NaturalExponentialScheme", "ProductScheme", "SOEScheme", "Scheme",
           "TimeChangeScheme", "available", "get", "register", "select", "unregister"]

_SCHEMES: dict[str, type[Scheme]] = {}
_FROM_RULES: dict[type, type[Scheme]] = {}


def register(scheme: type[Scheme], *, replace: bool = False) -> type[Scheme]:
    """Register a :class:`Scheme` subclass under ``scheme.name``; returns it (usable as a decorator).

    Refuses (``TypeError``) anything but a concrete Scheme subclass with a string name, and
    (``ValueError``) a name already taken by another class, unless ``replace=True``."""
    name = _validate.registrable("scheme", scheme, Scheme, "memdiff.schemes.Scheme")
    if not isinstance(scheme.graded, bool):
        raise TypeError(f"scheme {name!r}: graded must be True or False, got {scheme.graded!r}")
    own_rule = name in quadrature.available() and getattr(scheme, "rule", None) is quadrature.get(name)
    if _SCHEMES.get(name) is scheme:
        return scheme  # registering the same class again changes nothing
    if (name in _SCHEMES or (name in quadrature.available() and not own_rule)) and not replace:
        raise ValueError(f"a scheme named {name!r} is already registered ({get(name).__name__}); "
                         "pass replace=True to replace it")
    _SCHEMES[name] = scheme
    return scheme


def unregister(name: str) -> None:
    """Remove the scheme ``name`` registered with :func:`register` (``KeyError`` if there is none)."""
    if name not in _SCHEMES:
        raise KeyError(f"no scheme {name!r} was registered with memdiff.schemes.register")
    del _SCHEMES[name]


def available(kernel: MemoryKernel | None = None) -> list[str]:
    """Names of the registered schemes (and rules of :mod:`memdiff.quadrature`); with ``kernel``,
    only those that support it."""
    names = list(_SCHEMES) + [n for n in quadrature.available() if n not in _SCHEMES]
    return [n for n in names if kernel is None or get(n).accepts(kernel)]


def get(name: str) -> type[Scheme]:
    """The scheme class registered as ``name``."""
    if not isinstance(name, str):
        raise TypeError(f"scheme must be a string or None, got {name!r}")
    rule = quadrature.get(name) if name in quadrature.available() else None
    scheme = _SCHEMES.get(name)
    if scheme is not None and (rule is None or getattr(scheme, "rule", rule) is rule):
        return scheme
    if rule is not None:  # a rule registered through memdiff.quadrature (or one replacing a built-in)
        if rule not in _FROM_RULES:
            _FROM_RULES[rule] = scheme_of_rule(rule)
        return _FROM_RULES[rule]
    raise ValueError(f"unknown scheme {name!r}; available: {', '.join(available())}")


def select(kernel: MemoryKernel, scheme: str | None = None, *, n_steps: int | None = None,
           tol: float | None = None) -> type[Scheme]:
    """The scheme for ``kernel``: ``scheme`` if given (checked), else the natural one.

    The natural choice is :func:`memdiff.quadrature.select`'s (``exponential`` for an exponential
    sum; for a power law ``l1``, or ``soe`` beyond ``quadrature.SOE_ABOVE_STEPS`` steps or when
    ``tol`` is given; else ``product``), then any other registered scheme that supports it.

    A kernel with a Laplace transform and no exact sum (the renewal kernels of
    :mod:`memdiff.kernels.renewal`) runs ``exponential`` with a fitted sum
    (:func:`memdiff.quadrature.fit_exponential_sum`, tolerance ``tol``, default 1e-8) when its
    transform is not ``laplace_delayed``; a delayed one (bed laws with atoms or bounded support)
    runs ``product``, silently: no sum of real exponentials follows its kinks, so ``product`` is
    its natural scheme, not a fallback. When the fit finds no sum that meets ``tol`` on the
    run's lags (e.g. a Gamma bed law of shape > 1: complex poles), the run falls back to
    ``product`` with a RuntimeWarning naming why (:class:`NaturalExponentialScheme`, which the
    fit needs the time grid to decide); ``Solution.scheme`` names the one that ran.

    A kernel with a :attr:`~memdiff.kernels.MemoryKernel.time_change` runs ``time_change`` (the
    first registered scheme that :attr:`~Scheme.runs_time_change`); every other scheme refuses it."""
    if not isinstance(kernel, MemoryKernel):
        raise TypeError(f"kernel must be a memdiff.kernels.MemoryKernel, got {kernel!r}")
    if scheme is None and time_changed(kernel):
        for cls in _SCHEMES.values():
            if cls.runs_time_change and cls.accepts(kernel):
                return cls
        raise ValueError(f"no scheme supports kernel {kernel!r} (it has a time_change, and no registered scheme "
                         f"runs one); schemes: {', '.join(available())}")
    if scheme is None:
        try:
            cls = get(quadrature.select(kernel, None, n_steps=n_steps, tol=tol).name)
            if cls is ExponentialScheme and kernel.exponential_sum() is None:
                return NaturalExponentialScheme
            return cls
        except ValueError:
            for name in _SCHEMES:
                if _SCHEMES[name].accepts(kernel):
                    return _SCHEMES[name]
            raise ValueError(f"no scheme supports kernel {kernel!r}; schemes: {', '.join(available())}") from None
    cls = get(scheme)
    if not cls.accepts(kernel):
        ok = available(kernel)
        if time_changed(kernel) and not cls.runs_time_change:
            raise ValueError(f"{refusal(scheme, kernel)}; schemes for it: {', '.join(ok) if ok else 'none'}")
        why = ""
        if issubclass(cls, ExponentialScheme) and kernel.has_laplace and kernel.riemann_liouville is None:
            why = f" ({fitted.refusal(kernel)})"  # a Laplace kernel whose sum is not fitted: say why
        raise ValueError(f"scheme {scheme!r} does not support kernel {type(kernel).__name__}{why}; "
                         f"schemes for it: {', '.join(ok) if ok else 'none'}")
    return cls


for _cls, _rule in ((ExponentialScheme, quadrature.Exponential), (GLScheme, quadrature.GrunwaldLetnikov),
                    (L1Scheme, quadrature.L1), (ProductScheme, quadrature.ProductTrapezoid),
                    (SOEScheme, quadrature.SumOfExponentialsL1)):
    _cls.rule = _rule  # the rule whose weights it steps: a replaced rule is then stepped by its own plan
    register(_cls)
register(TimeChangeScheme)  # no rule of its own: it steps the heat equation with ExponentialScheme
