"""The ``"exponential"`` rule: exact recursive history for exponential-sum kernels."""

from __future__ import annotations

from ..kernels import MemoryKernel
from .base import ConvolutionRule, ExponentialPlan

__all__ = ["Exponential"]


class Exponential(ConvolutionRule):
    """Exact recursive history for exponential-sum kernels (Jeffreys, Fickian, and any
    kernel that offers :meth:`~memdiff.kernels.MemoryKernel.exponential_sum`): face
    gradients piecewise linear in time, integrated exactly against each exponential.
    O(M) work and memory per face and step.

    The solver steps it with BDF2 in the flux (second order, L-stable), the first
    step taken as geometric backward-Euler sub-steps. Crank-Nicolson would also be
    second order, but it multiplies stiff modes by about -1 every step: on
    non-smooth data with dt >> dz²/D or dt >> 1/k it leaves ringing that never dies
    (the Jeffreys model couples every stiff spatial mode to a slow exchange mode).
    """

    name = "exponential"
    order = "2"

    @classmethod
    def supports(cls, kernel: MemoryKernel) -> bool:
        return kernel.exponential_sum() is not None

    @classmethod
    def plan(cls, kernel: MemoryKernel, dt: float, n_steps: int) -> ExponentialPlan:
        es = kernel.exponential_sum()
        return ExponentialPlan(dt=dt, local=float(kernel.local_diffusivity), weights=es.weights.copy(), rates=es.rates.copy())
