"""Convolution rules: how a kernel's memory integral is applied on the step grid.

=================  =============================================  ===================
name               kernels                                        order in Δt
=================  =============================================  ===================
``exponential``    exponential sums (Fickian, Jeffreys, user)     2
``gl``             Riemann-Liouville power law                    1
``l1``             Riemann-Liouville power law                    2-α smooth; 1 non-smooth
``product``        any kernel integrable at 0                     2
``soe``            Riemann-Liouville power law (fast L1)          as ``l1``
=================  =============================================  ===================

``soe`` is L1 with its history kernel replaced by a sum of exponentials
(:func:`soe_approximation`): O(M) work and memory per face and step instead of O(n).

``select(kernel, None)`` picks the natural rule: ``exponential`` when the kernel
offers an exponential sum, else ``l1`` for a power law, else ``product``.
"""

from __future__ import annotations

from ..kernels import MemoryKernel
from .base import ConvolutionRule, DirectPlan, ExponentialPlan, exponential_phi
from .direct import L1, GrunwaldLetnikov, ProductTrapezoid, gl_weights, l1_weights
from .exponential import Exponential
from .soe import SOEApproximation, SOEPlan, SumOfExponentialsL1, soe_approximation

__all__ = [
    "ConvolutionRule",
    "DirectPlan",
    "Exponential",
    "ExponentialPlan",
    "GrunwaldLetnikov",
    "L1",
    "ProductTrapezoid",
    "SOEApproximation",
    "SOEPlan",
    "SumOfExponentialsL1",
    "available",
    "exponential_phi",
    "get",
    "gl_weights",
    "l1_weights",
    "register",
    "select",
    "soe_approximation",
]

_RULES: dict[str, type[ConvolutionRule]] = {}
_PREFERENCE = ("exponential", "l1", "gl", "product")


def register(rule: type[ConvolutionRule]) -> type[ConvolutionRule]:
    """Register a :class:`ConvolutionRule` subclass under ``rule.name``."""
    _RULES[rule.name] = rule
    return rule


for _rule in (Exponential, GrunwaldLetnikov, L1, ProductTrapezoid, SumOfExponentialsL1):
    register(_rule)


def available(kernel: MemoryKernel | None = None) -> list[str]:
    """Names of the registered rules; with ``kernel``, only those that support it."""
    return [n for n, r in _RULES.items() if kernel is None or r.supports(kernel)]


def get(name: str) -> type[ConvolutionRule]:
    try:
        return _RULES[name]
    except KeyError:
        raise ValueError(f"unknown scheme {name!r}; available: {', '.join(available())}") from None


def select(kernel: MemoryKernel, scheme: str | None = None) -> type[ConvolutionRule]:
    """The rule for ``kernel``: ``scheme`` if given (checked), else the natural one."""
    if not isinstance(kernel, MemoryKernel):
        raise TypeError(f"kernel must be a memdiff.kernels.MemoryKernel, got {kernel!r}")
    if scheme is None:
        for name in _PREFERENCE + tuple(n for n in _RULES if n not in _PREFERENCE):
            if name in _RULES and _RULES[name].supports(kernel):
                return _RULES[name]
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
