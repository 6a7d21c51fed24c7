r"""Gaussian anomalous spreading: a local flux whose diffusivity changes in time, no memory.

.. math:: q = -D(t)\,\partial_z c,\qquad D(t) = \alpha K t^{\alpha-1},\qquad
          \theta(t) = \int_0^t D(s)\,ds = K t^\alpha .

This is the one-time propagator of scaled Brownian motion and of fractional Brownian motion:
on the line a point source spreads as a Gaussian of variance (MSD) :math:`2\theta(t) = 2Kt^\alpha`,
non-Gaussian parameter 0. The walls of the tumbler do not move, so in the clock θ the problem is
exactly the heat equation with unit diffusivity, :math:`\partial c/\partial\theta = \partial^2 c/\partial z^2`,
in the continuum and on memdiff's grid alike; the scheme ``"time_change"`` solves it that way.
It is not a convolution: there is no regular part, no Laplace transform and no constant local
diffusivity, and no convolution scheme runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validate
from .base import MemoryKernel
from .registry import register

__all__ = ["GaussianAnomalous"]


@register
@dataclass(frozen=True, repr=False)
class GaussianAnomalous(MemoryKernel):
    r"""Gaussian anomalous spreading: :math:`q = -D(t)\,\partial_z c`, :math:`D(t) = \alpha K t^{\alpha-1}`.

    The diffusivity is local (no memory) but depends on time: subdiffusive for α < 1,
    superdiffusive for α > 1, Fickian with D = K at α = 1. Its :attr:`time_change`
    :math:`\theta(t) = K t^\alpha` turns the problem into
    :math:`\partial c/\partial\theta = \partial^2 c/\partial z^2`; the MSD on the line is
    :math:`2\theta(t)`.

    Parameters
    ----------
    K : float
        Generalised diffusivity (> 0), units length²/time^α.
    alpha : float
        Exponent of the MSD, in (0, 2).
    """

    name = "gaussian_anomalous"
    parameter_bounds = {"K": (0.0, math.inf), "alpha": (0.0, 2.0)}
    K: float
    alpha: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _validate.positive("K", self.K))
        object.__setattr__(self, "alpha", _validate.in_interval("alpha", self.alpha, 0.0, 2.0))

    def theta(self, t) -> np.ndarray:
        r""":math:`\theta(t) = K t^\alpha` for t >= 0 (vectorised): the clock in which the flux has unit diffusivity."""
        t = np.asarray(t, dtype=float)
        return self.K * t**self.alpha

    def diffusivity(self, t) -> np.ndarray:
        r""":math:`D(t) = \theta'(t) = \alpha K t^{\alpha-1}` for t > 0 (vectorised; at t = 0 it is 0 for
        α > 1, inf for α < 1)."""
        t = np.asarray(t, dtype=float)
        with np.errstate(divide="ignore"):  # t = 0 with alpha < 1: D = inf, the limit
            return self.alpha * self.K * t ** (self.alpha - 1.0)

    @property
    def time_change(self):
        """:meth:`theta`."""
        return self.theta

    @property
    def local_diffusivity(self) -> float:
        """Refused (``TypeError``): the diffusivity is :meth:`diffusivity` (t), not a constant."""
        raise TypeError(f"kernel {self!r} has a time-dependent diffusivity D(t) = alpha K t^(alpha-1) "
                        f"(GaussianAnomalous.diffusivity), not a constant local part: it runs as the heat equation "
                        "in the clock theta(t) = K t^alpha (GaussianAnomalous.time_change, scheme 'time_change')")

    def regular(self, t) -> np.ndarray:
        """Zero: there is no convolution memory (the whole flux is local, :meth:`diffusivity`)."""
        return np.zeros_like(np.asarray(t, dtype=float))
