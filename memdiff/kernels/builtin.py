"""The three kernels of the paper: Fickian, Jeffreys (Eq. (21) (``mem_kernel``)) and power law (Eq. (22) (``plaw_kernel``))."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate
from .base import ExponentialSum, MemoryKernel, RiemannLiouville
from .registry import register

__all__ = ["Fickian", "Jeffreys", "PowerLaw"]


@register
@dataclass(frozen=True, repr=False)
class Fickian(MemoryKernel):
    r""":math:`K(t) = 2D\delta(t)`: Fick's law :math:`q = -D\,\partial_z c`.

    Parameters
    ----------
    D : float
        Diffusivity (> 0).
    """

    name = "fickian"
    parameter_bounds = {"D": (0.0, math.inf)}
    D: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "D", _validate.positive("D", self.D))

    @property
    def local_diffusivity(self) -> float:
        return self.D

    def regular(self, t) -> np.ndarray:
        return np.zeros_like(np.asarray(t, dtype=float))

    def exponential_sum(self) -> ExponentialSum:
        return ExponentialSum(np.zeros(0), np.zeros(0))

    def laplace(self, s) -> np.ndarray:
        """:math:`\\hat K(s) = D`."""
        return np.full(np.shape(s), complex(self.D))


@register
@dataclass(frozen=True, repr=False)
class Jeffreys(MemoryKernel):
    r"""Eq. (21) (``mem_kernel``): :math:`K(t) = D\,[2\delta(t) - k\,e^{-k(1+\beta)t}]`.

    The memory-flux form of the two-species model Eq. (1) (``react_diff``) for a band
    tagged in equilibrium partition.

    Parameters
    ----------
    D : float
        Flowing-layer diffusivity (> 0).
    k : float
        Exchange rate (> 0).
    beta : float
        Partition ratio (> 0).
    """

    name = "jeffreys"
    parameter_bounds = {"D": (0.0, math.inf), "k": (0.0, math.inf), "beta": (0.0, math.inf)}
    #: the range of the memory's weight D k and rate k (1 + beta): normal doubles, not subnormal
    #: (below ~2e-308 they lose precision) and not inf
    PRODUCT_RANGE = (1e-300, float(np.finfo(float).max))
    D: float
    k: float
    beta: float

    def __post_init__(self) -> None:
        for f in ("D", "k", "beta"):
            object.__setattr__(self, f, _validate.positive(f, getattr(self, f)))
        # the exponential sum holds the weight D k and the rate k (1 + beta): both must be full-precision doubles
        lo, hi = self.PRODUCT_RANGE
        for name, value in (("D*k", self.D * self.k), ("k*(1+beta)", self.k * (1.0 + self.beta))):
            if not lo <= value <= hi:
                limit = (f"k is then in its exchange limit: use Fickian(D*beta/(1+beta)) = Fickian({self.D_F:.6g})"
                         if value > hi else "rescale time (D and k scale together) or, for k that small, use Fickian(D)")
                raise ValueError(f"Jeffreys(D={self.D!r}, k={self.k!r}, beta={self.beta!r}): {name} = {value:.3g} must lie in "
                                 f"[{lo:g}, {hi:.4g}]: the memory's weight D k and rate k(1+beta) are doubles, and outside "
                                 f"that range they overflow or lose their precision (subnormal); {limit}")

    @property
    def local_diffusivity(self) -> float:
        return self.D

    def regular(self, t) -> np.ndarray:
        return -self.D * self.k * np.exp(-self.k * (1.0 + self.beta) * np.asarray(t, dtype=float))

    def exponential_sum(self) -> ExponentialSum:
        return ExponentialSum(np.array([-self.D * self.k]), np.array([self.k * (1.0 + self.beta)]))

    def laplace(self, s) -> np.ndarray:
        """:math:`\\hat K(s) = D\\,(s + k\\beta)/(s + k(1+\\beta))`, formed as
        :math:`D - Dk/(s + k(1+\\beta))` (no cancellation for large s)."""
        s = np.asarray(s, dtype=complex)
        return self.D - self.D * self.k / (s + self.k * (1.0 + self.beta))

    @property
    def D_F(self) -> float:
        """Long-time (Fickian-limit) diffusivity :math:`D\\beta/(1+\\beta)`."""
        return self.D * self.beta / (1.0 + self.beta)


@register
@dataclass(frozen=True, repr=False)
class PowerLaw(MemoryKernel):
    r"""Eq. (22) (``plaw_kernel``): :math:`K(t) = -D_\alpha\frac{1-\alpha}{\Gamma(\alpha)}t^{\alpha-2}`, 0 < α < 1.

    Applied in its Riemann-Liouville form (Eq. (24) (``rl_int``), first line),
    :math:`q = -D_\alpha\,{}_0\mathcal D_t^{1-\alpha}\partial_z c`, which gives the fractional
    diffusion equation Eq. (25) (``tfrac_de``). The second form of Eq. ``rl_int`` (the
    kernel as written) is not integrable at 0 and is never discretised directly.

    Parameters
    ----------
    D_alpha : float
        Generalised diffusivity (> 0), units length²/time^α.
    alpha : float
        Order, in (0, 1).
    """

    name = "power_law"
    parameter_bounds = {"D_alpha": (0.0, math.inf), "alpha": (0.0, 1.0)}
    D_alpha: float
    alpha: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "D_alpha", _validate.positive("D_alpha", self.D_alpha))
        object.__setattr__(self, "alpha", _validate.in_interval("alpha", self.alpha, 0.0, 1.0))

    def regular(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return -self.D_alpha * (1.0 - self.alpha) / math.gamma(self.alpha) * t ** (self.alpha - 2.0)

    @property
    def riemann_liouville(self) -> RiemannLiouville:
        return RiemannLiouville(self.D_alpha, self.alpha)

    def laplace(self, s) -> np.ndarray:
        """:math:`\\hat K(s) = D_\\alpha s^{1-\\alpha}` (principal branch, cut along the negative axis)."""
        s = np.asarray(s, dtype=complex)
        return self.D_alpha * s ** (1.0 - self.alpha)

    @property
    def integrable(self) -> bool:
        return False
