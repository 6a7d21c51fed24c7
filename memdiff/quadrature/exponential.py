"""The ``"exponential"`` rule: exact recursive history for exponential-sum kernels."""

from __future__ import annotations

import numpy as np

from ..kernels import MemoryKernel
from .base import ConvolutionRule, ExponentialPlan, exponential_phi

__all__ = ["Exponential"]


class Exponential(ConvolutionRule):
    """Crank-Nicolson in the flux, exact exponential integration of piecewise-linear
    face gradients in the history (Jeffreys, Fickian, and any kernel that offers
    :meth:`~memdiff.kernels.MemoryKernel.exponential_sum`). Second order; O(M) memory per face.

    Crank-Nicolson damps stiff modes only slowly (its amplification factor tends
    to -1): with non-smooth data and dt far above the stiffest mode's time scale,
    expect ringing that dies out over the first steps. A backward-Euler start
    (Rannacher) does not cure it here, because every stiff spatial mode of the
    Jeffreys model is coupled to a slow exchange mode (rate β k) that keeps the
    start-up error; measured in ``tests/test_solver_convergence.py``.
    """

    name = "exponential"
    order = "2"

    @classmethod
    def supports(cls, kernel: MemoryKernel) -> bool:
        return kernel.exponential_sum() is not None

    @classmethod
    def plan(cls, kernel: MemoryKernel, dt: float, n_steps: int) -> ExponentialPlan:
        es = kernel.exponential_sum()
        phi0, phi1 = exponential_phi(es.rates, dt)
        return ExponentialPlan(
            dt=dt,
            local=float(kernel.local_diffusivity),
            weights=es.weights.copy(),
            decay=np.exp(-es.rates * dt),
            phi0=phi0,
            phi1=phi1,
        )
