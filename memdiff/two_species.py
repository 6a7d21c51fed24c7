r"""The two-species model Eq. (1) (``react_diff``) itself, from any initial partition.

.. math::

    \partial_t c_d = D\,\partial_z^2 c_d - k(c_d - \beta c_{nd}),\qquad
    \partial_t c_{nd} = k(c_d - \beta c_{nd}),\qquad \partial_z c_d = 0 \text{ at } z=\pm L.

TR-BDF2 on the coupled semi-discrete system (:func:`memdiff._numba.run_two_species`):
diffusion and the stiff exchange are implicit together, so there is no splitting error
however large k Δt is (the paper's Da ~ 1e-6 makes k Δt ≫ 1 for any practical step).
Second order, L-stable, mass of :math:`c_d + c_{nd}` conserved to round-off. The first
steps are sub-stepped through the start-up layers (:func:`_start_substeps`). From an
equilibrium partition (:math:`\beta c_{nd} = c_d`) it is an independent check of the
Jeffreys kernel.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from . import _backend, _validate, integrator
from .grid import Grid
from .solution import TwoSpeciesSolution

__all__ = ["solve_two_species"]


def solve_two_species(grid, cd0, cnd0, *, D, k, beta, t_final, dt, save_at=None, progress=False,
                      backend=None) -> TwoSpeciesSolution:
    r"""Solve Eq. (1) (``react_diff``) on ``grid``.

    Parameters
    ----------
    grid : Grid
    cd0, cnd0 : array_like, shape (n_cells,), or callable of z
        Initial diffusing and non-diffusing species, any partition.
    D, k, beta : float
        Diffusivity, exchange rate, partition ratio (all > 0).
    t_final, dt, save_at, progress, backend
        As in :func:`memdiff.solve`.

    Returns
    -------
    TwoSpeciesSolution

    Notes
    -----
    **Scheme.** With :math:`u = (c_d, c_{nd})` and the cell-centred Neumann Laplacian L,
    the semi-discrete system is :math:`u' = Mu`,
    :math:`M = \begin{pmatrix} DL - k & k\beta \\ k & -k\beta \end{pmatrix}`. Each step is
    TR-BDF2 with :math:`\gamma = 2 - \sqrt2` (a trapezoidal stage to
    :math:`t + \gamma\Delta t`, then BDF2), both stages solving with :math:`I - pM`,
    :math:`p = (1 - \sqrt2/2)\Delta t`. The exchange is eliminated per cell, leaving one
    tridiagonal solve per stage. L-stable and second order, with diffusion and exchange
    coupled: it replaced Strang splitting, whose splitting error grows with k Δt.
    The first step is split into geometric sub-steps from :math:`1/(4x_{max})`. Until the
    relaxation of an initial disequilibrium :math:`c_d - \beta c_{nd}` (rate
    :math:`k(1+\beta)`) has decayed by :math:`16 + \ln(1 + 1/\beta)` e-folds, the steps are at
    most :math:`0.1/(k(1+\beta))`: 160 … 250 extra steps, once, when k Δt > 0.1. The
    sub-steps depend only on the parameters, so the solution is linear in the data.

    **Measured accuracy** (``experiments/two_species_accuracy.py``; unit band, 200 cells,
    time error against the exact space-discrete solution). From the equilibrium band, over
    k = 1e2 … 1e6, β = 1e-4 … 10 and k Δt = 1e-2 … 1e4, the error in :math:`c_d` is at most
    0.18 times that of :func:`memdiff.solve` with :class:`~memdiff.kernels.Jeffreys` at
    the same dt (Strang splitting: up to 5.9e3 times). At k = 1e4, β = 0.01, T = 0.1 it is
    8.9e-5 at k Δt = 100 and 9.9e-7 at k Δt = 10; Strang gave 0.34 and 0.077, Jeffreys
    1.3e-3 and 9.2e-4. The observed order is 2.00 for smooth data (k Δt < 0.1) and on the
    band at k Δt = 20 … 1.25. From all-mobile or all-bed starts (β = 1e-4 … 1,
    k Δt = 0.3 … 100), the error at every step through the exchange layer is at most
    2.6e-3 of each species' maximum. The total mass is conserved to rounding.
    Non-negative data stayed non-negative in every draw tried, but this is not
    guaranteed: no linear second-order scheme preserves positivity for every Δt.
    """
    if not isinstance(grid, Grid):
        raise TypeError(f"grid must be a memdiff.Grid, got {grid!r}")
    D = _validate.positive("D", D)
    k = _validate.positive("k", k)
    beta = _validate.positive("beta", beta)
    progress = _validate.boolean("progress", progress)
    t_final, n_steps, dt_used = integrator.step_count(t_final, dt)
    t = dt_used * np.arange(n_steps + 1)
    t[-1] = t_final
    saves = integrator.save_steps(save_at, t)
    cd = integrator.initial_field("cd0", cd0, grid)
    cnd = integrator.initial_field("cnd0", cnd0, grid)
    loops = _backend.get(backend)
    dz = grid.dz
    starts = _start_substeps(dt_used, n_steps, D * (2.0 / dz) ** 2 + k * (1.0 + beta), k * (1.0 + beta), beta)

    def advance(n0, n1):
        while n0 < min(n1, len(starts)):
            for h, group in itertools.groupby(starts[n0]):
                if loops.run_two_species(cd, cnd, 0, len(list(group)), dz, h, D, k, beta) != loops.OK:
                    return n0 + 1
            n0 += 1
        return loops.run_two_species(cd, cnd, n0, n1, dz, dt_used, D, k, beta) if n1 > n0 else loops.OK

    snaps, wall = integrator.run(
        advance, lambda: (cd.copy(), cnd.copy()), grid, t, saves, progress=progress
    )
    return TwoSpeciesSolution(
        t=t[saves],
        z=grid.z.copy(),
        cd=np.array([s[0] for s in snaps]),
        cnd=np.array([s[1] for s in snaps]),
        D=D,
        k=k,
        beta=beta,
        dt=dt_used,
        n_steps=n_steps,
        wall_time=wall,
        grid=grid,
    )


# The exchange layer: a start from disequilibrium (c_d != beta c_nd) relaxes like
# exp(-k (1 + beta) t). TR-BDF2 follows exp(z) with a relative error of 0.04 |z|^3 per step
# (z = -k (1 + beta) h) and turns negative for |z| > 2.4, so steps of k dt >~ 1 through the
# layer would misplace the disequilibrium, which is all of c_d there when beta << 1 (c_d
# is the small fraction beta / (1 + beta) at equilibrium). Sub-steps of at most
# _LAYER_RHO / (k (1 + beta)) resolve the layer until the disequilibrium has decayed below
# 1e-7 of the equilibrium c_d (_LAYER_E_FOLDS + ln(1 + 1/beta) e-folds), then grow again.
# Measured (band on 200 cells, starts all mobile, all in the bed, in equilibrium,
# beta = 1e-4 .. 1, k dt = 0.3 .. 100): the largest error at any step, relative to each
# species' own maximum, 2.6e-3 (4.6 % without the layer sub-steps, 200 % with c_d < 0
# at k dt = 3, beta = 1e-4). It costs about (16 + ln(1 + 1/beta)) / 0.1 = 160 .. 250
# sub-steps, once, whenever k dt > 0.1.
_LAYER_RHO = 0.1
_LAYER_E_FOLDS = 16.0


def _start_substeps(dt: float, n_steps: int, stiffness: float, rate: float, beta: float) -> list[list[float]]:
    """Sub-step lengths of the first steps: ``out[n]`` splits step n + 1 (``sum(out[n]) = dt``).

    The sub-step at time t is ``min(max(h1, t), cap(t), dt)``: geometric growth from
    ``h1 = min(1/(4 stiffness), dt/n_steps)`` resolves the start-up layer of rough data (as
    :func:`memdiff.integrator.start_substeps`), and ``cap(t) = _LAYER_RHO/rate`` until the
    exchange layer has passed (then growing by t) resolves the relaxation at ``rate``.
    Depends only on the parameters, never on the data, so the solution stays linear in it.
    """
    h1 = min(0.25 / stiffness, dt / n_steps, dt)
    t_layer = (math.log1p(1.0 / beta) + _LAYER_E_FOLDS) / rate
    cap = _LAYER_RHO / rate

    def wanted(t):
        return min(max(h1, t), cap + max(0.0, t - t_layer), dt)

    out = []
    for n in range(n_steps):
        t0 = n * dt
        if wanted(t0) >= dt:  # wanted() never decreases: no later step needs sub-steps
            break
        subs, t = [], t0
        while True:
            h, rest = wanted(t), t0 + dt - t
            if rest - h < 1e-3 * h:  # the last sub-step takes the rest: no sliver
                subs.append(rest)
                break
            subs.append(h)
            t += h
        out.append(subs)
    return out
