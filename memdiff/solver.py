r"""The memory-integral flux solver.

.. math::

    \partial_t c + \partial_z q = s(z,t),\qquad
    q(z,t) = -\int_0^t K(t-t')\,\partial_z c(z,t')\,dt',\qquad z\in[-L,L],\ q(\pm L,t)=0.

Finite volumes in space (cell averages, face gradients, zero wall flux, so
:math:`\sum_i c_i\Delta z` is conserved to round-off). In time, per step one
tridiagonal solve with a matrix factored once,
:math:`(I - W_0 L)\,\delta^n = \ell\,\delta^{n-1} + \nabla\!\cdot(H^n + W_0 g^{n-1}) + S^n`,
:math:`\delta^n = c^n - c^{n-1}`, with :math:`W_0` and the history :math:`H^n` from the
convolution rule (:mod:`memdiff.quadrature`):

- exponential-sum kernels: BDF2 (ℓ = 1/3), L-stable and second order; the first step
  is taken as geometric backward-Euler sub-steps (:func:`memdiff._stepping.start_substeps`);
- direct-sum rules (gl, l1, product): the rule's own weights, ℓ = 0.

The history starts empty: no flux memory before t = 0, so :math:`q(0) = -D_\text{loc}\partial_z c`.
"""

from __future__ import annotations

import numpy as np

from . import _stepping, _validate, quadrature
from .grid import Grid
from .quadrature import DirectPlan, ExponentialPlan, SOEPlan
from .solution import Solution

__all__ = ["solve"]


def solve(kernel, grid, c0, *, t_final, dt, scheme=None, save_at=None, progress=False, source=None, tol=None) -> Solution:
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
        with ``t`` of shape (m, 1) and ``z`` of shape (1, n_cells).
    tol : float, optional
        Relative tolerance of the sum-of-exponentials history (scheme ``"soe"`` only),
        in (0, 1); default 1e-10.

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
    if source is not None and not callable(source):
        raise TypeError(f"source must be a callable s(t, z) or None, got {source!r}")
    if tol is not None:
        if rule is not quadrature.SumOfExponentialsL1:
            raise ValueError(f"tol applies to scheme 'soe' only, not to {rule.name!r}")
        tol = _validate.in_interval("tol", tol, 0.0, 1.0)
        plan = rule.plan(kernel, dt_used, n_steps, tol=tol)
    else:
        plan = rule.plan(kernel, dt_used, n_steps)
    if isinstance(plan, SOEPlan):
        advance = _soe_stepper(plan, grid, c, source)
    elif isinstance(plan, ExponentialPlan):
        advance = _exponential_stepper(plan, lambda h: rule.plan(kernel, h, 1), grid, c, n_steps, source, kernel)
    elif isinstance(plan, DirectPlan):
        advance = _direct_stepper(plan, grid, c, n_steps, source, f"{kernel!r} under scheme {rule.name!r}")
    else:
        raise TypeError(f"unknown plan type {type(plan).__name__}")
    snaps, wall = _stepping.run(
        advance, c.copy, grid, n_steps, dt_used, saves, with_source=source is not None, progress=progress
    )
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


def _check(what: str, arrays, implicit_weight: float) -> None:
    """``what`` reads "<kernel> under scheme '<name>'"."""
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise ValueError(f"kernel {what} gives non-finite weights")
    if not implicit_weight > 0:
        raise ValueError(
            f"kernel {what} gives a non-positive implicit weight {implicit_weight:g}: "
            "its local part must dominate the first step of memory"
        )


def _soe_stepper(plan: SOEPlan, grid: Grid, c: np.ndarray, source):
    """Fast L1: O(M) exponential modes per face; sources as step integrals (as ``l1``)."""
    loops = _stepping.LOOPS
    _check(f"under scheme 'soe'", (plan.history_weights, plan.decay, plan.gain), plan.off)
    cp, inv = loops.tridiag_factor(plan.off, grid.n_cells, grid.dz)
    g_prev = np.diff(c) / grid.dz
    U = np.zeros((plan.history_weights.size, grid.n_cells - 1))
    empty = np.zeros((0, grid.n_cells))

    def advance(n0, n1):
        src = empty if source is None else _stepping.source_integrals(source, grid, plan.dt, n0, n1)
        return loops.run_soe(c, g_prev, U, n0, n1, grid.dz, plan.off, cp, inv,
                             plan.history_weights, plan.decay, plan.gain, src)

    return advance


def _direct_stepper(plan: DirectPlan, grid: Grid, c: np.ndarray, n_steps: int, source, what: str):
    """GL, L1, product: ``(I - W0 L) delta^n = lag delta^{n-1} + div(H^n + W0 g^{n-1}) + S^n``.

    S^n: the step integral of the source for the one-step rules (GL, L1); for the
    BDF2 product rule ``2 dt/3 s(t_n)``, after a backward-Euler start with ``dt s(t_1)``.
    """
    loops = _stepping.LOOPS
    dt = plan.dt
    G = np.zeros((n_steps + 1, grid.n_cells - 1))
    G[0] = np.diff(c) / grid.dz
    delta = np.zeros(grid.n_cells)
    empty = np.zeros((0, grid.n_cells))

    def integrals(n0, n1):
        return _stepping.source_integrals(source, grid, dt, n0, n1)

    def values(weight):
        return lambda n0, n1: weight * _stepping.source_values(source, grid, dt * np.arange(n0 + 1, n1 + 1))

    def stepper(p, source_rule):
        off = p.W[0]
        _check(what, (p.W, p.s), off)
        cp, inv = loops.tridiag_factor(off, grid.n_cells, grid.dz)

        def run(n0, n1):
            src = empty if source is None else source_rule(n0, n1)
            return loops.run_direct(c, G, delta, n0, n1, grid.dz, off, p.lag, cp, inv, p.W, p.s, src)

        return run

    if plan.start is None:
        return stepper(plan, integrals)
    main, first = stepper(plan, values(2.0 * dt / 3.0)), stepper(plan.start, values(dt))

    def advance(n0, n1):
        if n0 == 0:
            status = first(0, 1)
            if status != _stepping.OK:
                return status
            n0 = 1
        return main(n0, n1) if n1 > n0 else _stepping.OK

    return advance


def _exponential_stepper(plan: ExponentialPlan, plan_for, grid: Grid, c: np.ndarray, n_steps: int, source, kernel):
    """BDF2 in the flux with the exact exponential history; step 1 as geometric
    backward-Euler sub-steps (plans from ``plan_for(h)``)."""
    loops = _stepping.LOOPS
    dz, dt = grid.dz, plan.dt
    g_prev = np.diff(c) / dz
    H = np.zeros((plan.n_modes, grid.n_cells - 1))
    delta = np.zeros(grid.n_cells)
    empty = np.zeros((0, grid.n_cells))

    def stepper(p, w_flux, lag):
        off = p.implicit_weight(w_flux)
        _check(f"{kernel!r} under scheme 'exponential'", (p.weights, p.phi0, p.phi1), off)
        cp, inv = loops.tridiag_factor(off, grid.n_cells, dz)
        args = (dz, w_flux, lag, off, cp, inv, p.local, p.weights, p.decay, p.phi0, p.phi1)
        return lambda n0, n1, src: loops.run_exponential(c, g_prev, H, delta, n0, n1, *args, src)

    main = stepper(plan, 2.0 * dt / 3.0, 1.0 / 3.0)
    stiffness = plan.local * (2.0 / dz) ** 2 + plan.stiffest_rate
    subs = _stepping.start_substeps(dt, stiffness, n_steps)
    first = [(h, stepper(plan if h == dt else plan_for(h), h, 0.0)) for h in subs]

    def advance(n0, n1):
        if n0 == 0:
            c_start, t = c.copy(), 0.0
            for h, sub in first:
                t += h
                src = empty if source is None else h * _stepping.source_values(source, grid, [t])
                status = sub(0, 1, src)
                if status != _stepping.OK:
                    return status
            delta[:] = c - c_start  # BDF2 lags the whole first step
            n0 = 1
        if n1 <= n0:
            return _stepping.OK
        src = empty if source is None else (2.0 * dt / 3.0) * _stepping.source_values(source, grid, dt * np.arange(n0 + 1, n1 + 1))
        return main(n0, n1, src)

    return advance
