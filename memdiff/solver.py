r"""The memory-integral flux solver.

.. math::

    \partial_t c + \partial_z q = s(z,t),\qquad
    q(z,t) = -\int_0^t K(t-t')\,\partial_z c(z,t')\,dt',\qquad z\in[-L,L],\ q(\pm L,t)=0.

Finite volumes in space (cell averages, face gradients, zero wall flux, so
:math:`\sum_i c_i\Delta z` is conserved to round-off). In time, per step
:math:`(I - W_0 L)\,c^n = c^{n-1} + \delta_z H^n + S^n`: one tridiagonal solve with a
matrix factored once, :math:`W_0` and the history :math:`H^n` coming from the
convolution rule (:mod:`memdiff.quadrature`). The history starts empty: no flux
memory before t = 0, so :math:`q(0) = -D_\text{loc}\partial_z c`.
"""

from __future__ import annotations

import numpy as np

from . import _stepping, quadrature
from .grid import Grid
from .kernels import MemoryKernel
from .quadrature import DirectPlan, ExponentialPlan
from .solution import Solution

__all__ = ["solve"]


def solve(kernel, grid, c0, *, t_final, dt, scheme=None, save_at=None, progress=False, source=None) -> Solution:
    r"""Solve the memory-flux diffusion equation with no-flux walls.

    Parameters
    ----------
    kernel : MemoryKernel
        E.g. ``kernels.Jeffreys(D, k, beta)``, ``kernels.PowerLaw(D_alpha, alpha)``, or a user kernel.
    grid : Grid
    c0 : array_like, shape (n_cells,), or callable
        Initial cell values, or a function of the cell centres ``z``.
    t_final : float
        End time (> 0).
    dt : float
        Requested step (> 0). The step used is ``t_final / ceil(t_final / dt)`` so
        that the last step lands on ``t_final``; it is reported as ``Solution.dt``.
    scheme : str, optional
        ``"exponential"``, ``"gl"``, ``"l1"`` or ``"product"`` (see
        :mod:`memdiff.quadrature`); ``None`` picks the natural rule for the kernel.
    save_at : array_like, optional
        Times in [0, t_final] to save; each snaps to the nearest step. Default:
        every step, or 1001 evenly spaced steps when there are more than 1000.
    progress : bool
        Show a tqdm progress bar (rate and ETA).
    source : callable, optional
        ``s(t, z)`` on the right-hand side of the conservation law, vectorised: called
        with ``t`` of shape (m, 1) and ``z`` of shape (1, n_cells). Integrated over
        each step by 3-point Gauss quadrature.

    Returns
    -------
    Solution

    Raises
    ------
    ValueError, TypeError
        Bad arguments (the message names the argument, its value and the range).
    memdiff.NonFiniteStateError
        The state became non-finite (step and time in the message).
    """
    if not isinstance(grid, Grid):
        raise TypeError(f"grid must be a memdiff.Grid, got {grid!r}")
    rule = quadrature.select(kernel, scheme)
    t_final, n_steps, dt_used = _stepping.step_count(t_final, dt)
    saves = _stepping.save_steps(save_at, t_final, n_steps, dt_used)
    c = _stepping.initial_field("c0", c0, grid)
    plan = rule.plan(kernel, dt_used, n_steps)
    _check_plan(plan, kernel, rule.name)
    advance = _make_advance(plan, grid, c, n_steps)
    snaps, wall = _stepping.run(advance, c.copy, grid, n_steps, dt_used, saves, source=source, progress=progress)
    return Solution(
        t=saves * dt_used,
        z=grid.z.copy(),
        c=np.array(snaps),
        kernel=kernel,
        scheme=rule.name,
        dt=dt_used,
        n_steps=n_steps,
        wall_time=wall,
        grid=grid,
    )


def _check_plan(plan, kernel: MemoryKernel, scheme: str) -> None:
    arrays = (plan.weights, plan.phi0, plan.phi1) if isinstance(plan, ExponentialPlan) else (plan.W, plan.s)
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise ValueError(f"kernel {kernel!r} gives non-finite weights under scheme {scheme!r}")
    if not plan.implicit_weight > 0:
        raise ValueError(
            f"kernel {kernel!r} gives a non-positive implicit weight {plan.implicit_weight:g} under "
            f"scheme {scheme!r}: its local part must dominate the first step of memory"
        )


def _make_advance(plan, grid: Grid, c: np.ndarray, n_steps: int):
    """``advance(n0, n1, source) -> status`` for the plan's kind of history."""
    loops = _stepping.LOOPS
    dz = grid.dz
    off = plan.implicit_weight
    cp, inv = loops.tridiag_factor(off, grid.n_cells, dz)
    if isinstance(plan, ExponentialPlan):
        g_prev = np.diff(c) / dz
        H = np.zeros((plan.n_modes, grid.n_cells - 1))
        q_prev = -plan.local * g_prev
        args = (dz, plan.w_new, plan.w_old, off, cp, inv, plan.local, plan.weights, plan.decay, plan.phi0, plan.phi1)
        return lambda n0, n1, src: loops.run_exponential(c, g_prev, H, q_prev, n0, n1, *args, src)
    if isinstance(plan, DirectPlan):
        G = np.zeros((n_steps + 1, grid.n_cells - 1))
        G[0] = np.diff(c) / dz
        return lambda n0, n1, src: loops.run_direct(c, G, n0, n1, dz, off, cp, inv, plan.W, plan.s, src)
    raise TypeError(f"unknown plan type {type(plan).__name__}")
