r"""Kernels derived from bed residence times (mobile-immobile renewal; ``DESIGN.md`` §6).

A grain alternates between the flowing layer, where it diffuses with D and which it leaves at
rate k (exponential stays of mean 1/k), and the bed, where it stays a time drawn from a law
with survival :math:`\Phi_b` (:mod:`memdiff.residence`). For a band tagged in equilibrium the
flowing-layer concentration obeys the memory-flux equation exactly with

.. math:: \hat K(s) = \frac{D}{1 + k\hat\Phi_b(s)},\qquad
          K(t) = 2D\delta(t) + K_\text{reg}(t),\quad
          \hat K_\text{reg}(s) = -\frac{Dk\hat\Phi_b(s)}{1 + k\hat\Phi_b(s)},

and :math:`\hat K(0) = D/(1 + k\bar\tau_b) = D_F`. An exponential bed law of mean 1/(kβ) is
:class:`~memdiff.kernels.Jeffreys`; a Mittag-Leffler law gives, at long times, the power law of
:class:`~memdiff.kernels.PowerLaw` with α = γ and :math:`D_\alpha = D/(k\tau^\gamma)`.

The regular part in time, :math:`K_\text{reg}(t)`, is the numerical inverse Laplace transform
of :math:`\hat K_\text{reg}` (:mod:`memdiff.exact`); its value at 0+ is :math:`-Dk` (every law
starts with :math:`\Phi_b(0) = 1`), so it is integrable and every kernel here runs through the
``"product"`` scheme, and through ``"exponential"`` with a fitted exponential sum where a short
accurate one exists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate, residence
from .base import MemoryKernel
from .registry import register

__all__ = ["MobileImmobile", "HeavyTailed", "Tempered"]


class _Renewal(MemoryKernel):
    """The shared part of the renewal kernels: everything follows from ``D``, ``k`` and :attr:`bed`."""

    D: float
    k: float
    #: the bed's residence-time law: a field of MobileImmobile, a property of the concrete kernels
    bed: residence.ResidenceLaw

    @property
    def local_diffusivity(self) -> float:
        return self.D

    @property
    def laplace_delayed(self) -> bool:
        """Whether the Laplace inversions of :mod:`memdiff.exact` must take the Bromwich line: True
        unless the bed law is completely monotone (then every pole of 1/(s + μK̂) is on the negative
        real axis, inside the contour). Laws with atoms or bounded support (transforms with
        e^{-sτ}) and narrow laws (Gamma of shape > 1: oscillating modes) take the line."""
        return not self.bed.contour_safe

    def laplace(self, s) -> np.ndarray:
        r""":math:`\hat K(s) = D/(1 + k\hat\Phi_b(s))` (complex s, cut plane)."""
        phi = self.bed.laplace_survival(np.asarray(s, dtype=complex))
        return self.D / (1.0 + self.k * phi)

    def laplace_regular(self, s) -> np.ndarray:
        r""":math:`\hat K_\text{reg}(s) = -Dk\hat\Phi_b/(1 + k\hat\Phi_b)`: the transform of the regular part."""
        phi = self.bed.laplace_survival(np.asarray(s, dtype=complex))
        kphi = self.k * phi
        return -self.D * kphi / (1.0 + kphi)

    def regular(self, t) -> np.ndarray:
        """:math:`K_\\text{reg}(t)`, t > 0, by numerical inverse Laplace transform (see
        :func:`memdiff.exact.invert_laplace` for its accuracy); t = 0 gives the limit -D k."""
        from ..exact import invert_laplace  # exact depends on kernels: imported when first needed

        t = np.asarray(t, dtype=float)
        out = np.full(t.shape, -self.D * self.k)
        pos = t > 0
        if np.any(pos):
            out[pos] = invert_laplace(self.laplace_regular, t[pos], delayed=self.laplace_delayed)
        return out

    @property
    def D_F(self) -> float:
        """Long-time diffusivity :math:`D/(1 + k\\bar\\tau_b)` (0 for an infinite-mean bed law)."""
        mean = self.bed.mean
        return 0.0 if math.isinf(mean) else self.D / (1.0 + self.k * mean)

    @property
    def beta(self) -> float:
        """Partition ratio :math:`1/(k\\bar\\tau_b)` (mobile/bed grains at equilibrium; 0 for an infinite mean)."""
        mean = self.bed.mean
        return 0.0 if math.isinf(mean) else 1.0 / (self.k * mean)


def _rates(kernel) -> None:
    object.__setattr__(kernel, "D", _validate.positive("D", kernel.D))
    object.__setattr__(kernel, "k", _validate.positive("k", kernel.k))


@register
@dataclass(frozen=True, repr=False)
class MobileImmobile(_Renewal):
    r"""The kernel of any bed residence-time law: its Laplace transform is D/(1 + k x transform of the bed survival).

    :math:`\hat K(s) = D/(1 + k\hat\Phi_b(s))`.

    Parameters
    ----------
    D : float
        Flowing-layer diffusivity (> 0).
    k : float
        Rate of leaving the flowing layer (> 0).
    bed : memdiff.residence.ResidenceLaw
        The law of the time a grain stays in the bed.

    ``MobileImmobile(D, k, residence.Exponential(1/(k*beta)))`` is ``Jeffreys(D, k, beta)``.
    """

    name = "mobile_immobile"
    parameter_bounds = {"D": (0.0, math.inf), "k": (0.0, math.inf)}
    D: float
    k: float
    bed: residence.ResidenceLaw

    def __post_init__(self) -> None:
        _rates(self)
        if not isinstance(self.bed, residence.ResidenceLaw):
            raise TypeError(f"bed must be a memdiff.residence.ResidenceLaw (e.g. residence.Exponential(mean)), got {self.bed!r}")


@register
@dataclass(frozen=True, repr=False)
class HeavyTailed(_Renewal):
    r"""Mittag-Leffler bed times (the fractal mobile-immobile model): a power law of order gamma at long times.

    :math:`\hat\Phi_b = s^{\gamma-1}/(s^\gamma + \tau^{-\gamma})`.

    The bed law has an infinite mean, so no equilibrium exists (the grains age, and a band is
    started in the flowing layer); :math:`\hat K(s) \to (D/(k\tau^\gamma))\,s^{1-\gamma}` as s → 0:
    the power law Eq. (22) (``plaw_kernel``) with α = γ at long times.

    Parameters
    ----------
    D, k : float
        Flowing-layer diffusivity and rate of leaving it (> 0).
    gamma : float
        Tail exponent of the bed times, in (0, 1): :math:`\Phi_b \sim (t/\tau)^{-\gamma}/\Gamma(1-\gamma)`.
    tau : float
        Time scale of the bed times (> 0).
    """

    name = "heavy_tailed"
    parameter_bounds = {"D": (0.0, math.inf), "k": (0.0, math.inf), "gamma": (0.0, 1.0), "tau": (0.0, math.inf)}
    D: float
    k: float
    gamma: float
    tau: float

    def __post_init__(self) -> None:
        _rates(self)
        object.__setattr__(self, "gamma", _validate.in_interval("gamma", self.gamma, 0.0, 1.0))
        object.__setattr__(self, "tau", _validate.positive("tau", self.tau))

    @property
    def bed(self) -> residence.MittagLeffler:
        return residence.MittagLeffler(self.gamma, self.tau)

    @property
    def D_alpha(self) -> float:
        """The long-time power law's :math:`D_\\alpha = D/(k\\tau^\\gamma)` (α = γ)."""
        return self.D / (self.k * self.tau**self.gamma)


@register
@dataclass(frozen=True, repr=False)
class Tempered(_Renewal):
    r"""Tempered Mittag-Leffler bed times: heavy-tailed (γ) below ``cutoff``, exponentially cut off above.

    Fractional at times between τ and the cutoff, Fickian with :math:`D_F = D/(1 + k\bar\tau_b)`
    beyond it (see :class:`memdiff.residence.TemperedPowerLaw` for the law and its mean).

    Parameters
    ----------
    D, k : float
        Flowing-layer diffusivity and rate of leaving it (> 0).
    gamma : float
        Tail exponent, in (0, 1).
    tau : float
        Time scale of the bed times (> 0).
    cutoff : float
        Tempering time (> 0): bed times beyond it are exponentially rare.
    """

    name = "tempered"
    parameter_bounds = {"D": (0.0, math.inf), "k": (0.0, math.inf), "gamma": (0.0, 1.0), "tau": (0.0, math.inf),
                        "cutoff": (0.0, math.inf)}
    D: float
    k: float
    gamma: float
    tau: float
    cutoff: float

    def __post_init__(self) -> None:
        _rates(self)
        object.__setattr__(self, "gamma", _validate.in_interval("gamma", self.gamma, 0.0, 1.0))
        object.__setattr__(self, "tau", _validate.positive("tau", self.tau))
        object.__setattr__(self, "cutoff", _validate.positive("cutoff", self.cutoff))

    @property
    def bed(self) -> residence.TemperedPowerLaw:
        return residence.TemperedPowerLaw(self.gamma, self.tau, self.cutoff)
