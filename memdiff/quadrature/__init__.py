"""Convolution rules: how a kernel's memory integral is applied on the step grid.

=================  =============================================  ===================
name               kernels                                        order in Δt
=================  =============================================  ===================
``exponential``    exponential sums (Fickian, Jeffreys, user),    2
                   fitted sums (residence-time kernels)
``gl``             Riemann-Liouville power law                    1
``l1``             Riemann-Liouville power law                    2-α smooth; 1 non-smooth
``product``        any kernel integrable at 0                     2
``soe``            Riemann-Liouville power law (fast L1)          as ``l1``
=================  =============================================  ===================

``soe`` is L1 with its history kernel replaced by a sum of exponentials
(:func:`soe_approximation`): O(M) work and memory per face and step instead of O(n).
:func:`fit_exponential_sum` fits a sum (real rates) to any kernel with a Laplace transform
whose memory is completely monotone, to a tolerance measured in the time domain.

``select(kernel, None, n_steps=n)`` picks the natural rule: ``exponential`` when the kernel
offers an exponential sum; for a power law ``l1``, or ``soe`` beyond :data:`SOE_ABOVE_STEPS`
steps (or when an SOE ``tol`` is given); else ``product``.

A kernel with a :attr:`~memdiff.kernels.MemoryKernel.time_change` (a local flux with a
time-dependent diffusivity) is no convolution: no rule applies to it (:func:`available` lists
none, :func:`select` refuses it); the scheme ``time_change`` of :mod:`memdiff.schemes` runs it.
"""

from __future__ import annotations

from .. import _validate
from ..kernels import MemoryKernel
from .base import ConvolutionRule, DirectPlan, ExponentialPlan, exponential_phi
from .direct import L1, GrunwaldLetnikov, ProductTrapezoid, gl_weights, l1_weights
from .exponential import Exponential
from .fitted import FittedSum, fit_exponential_sum
from .soe import SOEApproximation, SOEPlan, SumOfExponentialsL1, soe_approximation

__all__ = [
    "ConvolutionRule",
    "DirectPlan",
    "Exponential",
    "ExponentialPlan",
    "FittedSum",
    "GrunwaldLetnikov",
    "L1",
    "ProductTrapezoid",
    "SOE_ABOVE_STEPS",
    "SOEApproximation",
    "SOEPlan",
    "SumOfExponentialsL1",
    "available",
    "exponential_phi",
    "fit_exponential_sum",
    "get",
    "gl_weights",
    "l1_weights",
    "register",
    "select",
    "unregister",
    "soe_approximation",
]

_RULES: dict[str, type[ConvolutionRule]] = {}
_PREFERENCE = ("exponential", "l1", "gl", "product")

#: With ``scheme=None``, a power law runs ``soe`` instead of direct ``l1`` beyond this many steps.
#: Direct L1 costs O(n²) per face, soe O(n·M) (M ≈ 30-40 modes) plus ~0.15 s to build its
#: exponential sum. Measured (CPU seconds, best of 2-3, alpha = 0.5, 200 cells, t_final = 1, SOE
#: built afresh each time; 2-core machine): n = 500: l1 0.03 / soe 0.28; 1000: 0.08 / 0.31;
#: 1500: 0.19 / 0.41; 2000: 0.35 / 0.50; 3000: 0.75 / 0.50; 4000: 1.5 / 0.51; 8000: 11.5 / 1.1
#: (50 000 steps: about 3 min / 2.8 s). The crossover is near 2500 steps (alpha = 0.9 likewise;
#: about 6000 at 50 cells, 1500 at 1000 cells): below it l1 loses at most a fraction of a second,
#: above it soe wins by a factor growing like n. soe agrees with l1 to its tol (default 1e-10).
SOE_ABOVE_STEPS = 2500


def register(rule: type[ConvolutionRule], *, replace: bool = False) -> type[ConvolutionRule]:
    """Register a :class:`ConvolutionRule` subclass under ``rule.name``; returns it.

    The rule then runs as a scheme (:mod:`memdiff.schemes`): a :class:`DirectPlan` on uniform
    step times only, an :class:`ExponentialPlan` on any step times if the rule sets
    ``graded = True``. Refuses (``TypeError``) anything but a concrete ConvolutionRule subclass
    with a string name, and (``ValueError``) a name already taken by another class, unless
    ``replace=True``."""
    name = _validate.registrable("rule", rule, ConvolutionRule, "memdiff.quadrature.ConvolutionRule")
    if name in _RULES and _RULES[name] is not rule and not replace:
        raise ValueError(f"a rule named {name!r} is already registered ({_RULES[name].__name__}); "
                         "pass replace=True to replace it")
    _RULES[name] = rule
    return rule


def unregister(name: str) -> None:
    """Remove the rule ``name`` (``KeyError`` if there is none)."""
    if name not in _RULES:
        raise KeyError(f"no rule {name!r} is registered")
    del _RULES[name]


for _rule in (Exponential, GrunwaldLetnikov, L1, ProductTrapezoid, SumOfExponentialsL1):
    register(_rule)


def available(kernel: MemoryKernel | None = None) -> list[str]:
    """Names of the registered rules; with ``kernel``, only those that support it (none for a
    kernel with a ``time_change``, which is no convolution)."""
    if getattr(kernel, "time_change", None) is not None:
        return []
    return [n for n, r in _RULES.items() if kernel is None or r.supports(kernel)]


def get(name: str) -> type[ConvolutionRule]:
    try:
        return _RULES[name]
    except KeyError:
        raise ValueError(f"unknown scheme {name!r}; available: {', '.join(available())}") from None


def select(kernel: MemoryKernel, scheme: str | None = None, *, n_steps: int | None = None,
           tol: float | None = None) -> type[ConvolutionRule]:
    """The rule for ``kernel``: ``scheme`` if given (checked), else the natural one.

    The natural rule of a power law is ``l1`` for up to :data:`SOE_ABOVE_STEPS` steps
    (``n_steps``; None counts as few) and ``soe`` beyond, where direct L1's O(n²) cost
    dominates; ``soe`` also when its tolerance ``tol`` is given.
    """
    if not isinstance(kernel, MemoryKernel):
        raise TypeError(f"kernel must be a memdiff.kernels.MemoryKernel, got {kernel!r}")
    if kernel.time_change is not None:
        # its zero memory and undefined local part would read as a kernel it is not
        what = "no rule applies" if scheme is None else f"scheme {scheme!r} (a convolution rule) does not apply"
        raise ValueError(f"{what} to kernel {type(kernel).__name__} ({kernel!r}): its flux is local with a "
                         "time-dependent diffusivity, not a convolution (kernel.time_change is set); scheme "
                         "'time_change' of memdiff.schemes runs it")
    if scheme is None:
        for name in _PREFERENCE + tuple(n for n in _RULES if n not in _PREFERENCE):
            if name in _RULES and _RULES[name].supports(kernel):
                rule = _RULES[name]
                if rule is L1 and SumOfExponentialsL1.supports(kernel) and (
                        tol is not None or (n_steps is not None and n_steps > SOE_ABOVE_STEPS)):
                    return SumOfExponentialsL1
                return rule
        raise ValueError(f"no scheme supports kernel {kernel!r}; schemes: {', '.join(available())}")
    if not isinstance(scheme, str):
        raise TypeError(f"scheme must be a string or None, got {scheme!r}")
    rule = get(scheme)
    if not rule.supports(kernel):
        ok = available(kernel)
        raise ValueError(
            f"scheme {scheme!r} does not support kernel {type(kernel).__name__}; "
            f"schemes for it: {', '.join(ok) if ok else 'none'}"
        )
    return rule
