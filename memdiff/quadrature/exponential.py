"""The ``"exponential"`` rule: exact recursive history for exponential-sum kernels."""

from __future__ import annotations

from ..kernels import MemoryKernel
from .base import ConvolutionRule, ExponentialPlan
from .fitted import DEFAULT_TOL, fit_exponential_sum, fittable

__all__ = ["Exponential"]


class Exponential(ConvolutionRule):
    """Exact recursive history for exponential-sum kernels (Jeffreys, Fickian, and any
    kernel that offers :meth:`~memdiff.kernels.MemoryKernel.exponential_sum`): face
    gradients piecewise linear in time, integrated exactly against each exponential.
    O(M) work and memory per face and step.

    A kernel with a Laplace transform but no exact sum (the renewal kernels of
    :mod:`memdiff.kernels.renewal`, not delayed: :func:`~memdiff.quadrature.fitted.fittable`) runs
    with a sum fitted on the run's lags to ``tol`` (:func:`~memdiff.quadrature.fit_exponential_sum`).

    The solver steps it with BDF2 in the flux (second order, L-stable), the first
    step taken as geometric backward-Euler sub-steps. Crank-Nicolson would also be
    second order, but it multiplies stiff modes by about -1 every step: on
    non-smooth data with dt >> dz²/D or dt >> 1/k it leaves ringing that never dies
    (the Jeffreys model couples every stiff spatial mode to a slow exchange mode).
    """

    name = "exponential"
    order = "2"
    #: tolerance of a fitted sum (:func:`~memdiff.quadrature.fit_exponential_sum`)
    default_tol = DEFAULT_TOL

    @classmethod
    def supports(cls, kernel: MemoryKernel) -> bool:
        return kernel.exponential_sum() is not None or fittable(kernel)

    @classmethod
    def plan(cls, kernel: MemoryKernel, dt: float, n_steps: int, tol: float | None = None,
             t_final: float | None = None) -> ExponentialPlan:
        """The kernel's exact sum; or, for a kernel without one, its sum fitted on the lags
        ``[dt, t_final]`` (``dt`` the smallest step, ``t_final`` default ``dt * n_steps``) to ``tol``
        (default :attr:`default_tol`; ignored for an exact sum). A fit that meets no tol raises
        ``ValueError`` naming scheme ``"product"``."""
        es = kernel.exponential_sum()
        if es is None:
            t_final = dt * n_steps if t_final is None else t_final
            tol = cls.default_tol if tol is None else tol
            es = fit_exponential_sum(kernel, dt, max(t_final, 2.0 * dt), tol=tol).sum
        return ExponentialPlan(dt=dt, local=float(kernel.local_diffusivity), weights=es.weights.copy(), rates=es.rates.copy())
