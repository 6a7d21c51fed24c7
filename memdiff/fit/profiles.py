"""Fitting concentration profiles on the tumbler with the solver as forward model."""

from __future__ import annotations

import numpy as np

from .. import _validate, quadrature, schemes
from ..grid import Grid
from ..kernels import MemoryKernel
from ..solver import solve
from ..timegrid import TimeGrid
from ._common import starts_from_data
from ._engine import least_squares_fit
from ._models import resolve
from ._result import FitResult


def _grid_of(z, L):
    n = z.size
    if n < 2:
        raise ValueError(f"z must hold at least 2 cell centres, got {n}")
    if L is None:
        dz = float(np.mean(np.diff(z)))
        L = n * dz / 2.0
    L = _validate.positive("L", L)
    grid = Grid(n, L)
    if not np.allclose(z, grid.z, rtol=0.0, atol=1e-9 * L):
        raise ValueError(f"z must be the {n} cell centres of a uniform grid on [-L, L] (L = {L:g}), "
                         f"i.e. -L + (i + 1/2) 2L/{n}; got z[0] = {z[0]!r}, z[-1] = {z[-1]!r}")
    return grid


def _time_grid(tau, substeps, grading, uniform):
    """Step times through every observation time ``tau`` (> 0, increasing): ``substeps`` per
    interval, the first interval graded towards 0 by ``grading``."""
    if uniform:
        gaps = np.diff(np.concatenate([[0.0], tau]))
        if not np.allclose(gaps, gaps[0], rtol=1e-9):
            raise ValueError("t: this kernel runs through the 'product' rule, which needs equally spaced "
                             "observation times (starting one spacing after the initial profile)")
        n = substeps * tau.size
        return TimeGrid.uniform(float(tau[-1]), n), np.arange(1, tau.size + 1) * substeps
    first = tau[0] * (np.arange(substeps + 1) / substeps) ** grading
    pieces = [first]
    for a, b in zip(tau[:-1], tau[1:]):
        pieces.append(np.linspace(a, b, substeps + 1)[1:])
    t = np.concatenate(pieces)
    t[np.arange(1, tau.size + 1) * substeps] = tau  # exact observation times
    return TimeGrid(t), np.arange(1, tau.size + 1) * substeps


def fit_profiles(z, t, c, *, model, c0=None, sigma=None, p0=None, fixed=None, L=None, substeps=24,
                 scale="linear", max_nfev=None) -> FitResult:
    r"""Fit concentration profiles of a band on the tumbler with a memory model.

    The forward model is :func:`memdiff.solve` on the cells ``z`` with no-flux walls: the
    first profile (or ``c0``) is evolved under the model's kernel and compared with every
    later one. Profiles of the flowing layer (imaged at the free surface) of a band tagged in
    equilibrium partition follow ``"jeffreys"`` (Eq. (21) (``mem_kernel``)).

    Parameters
    ----------
    z : array_like, shape (n_z,)
        Cell centres of a uniform grid on [-L, L] (:attr:`memdiff.Grid.z`).
    t : array_like, shape (n_t,)
        Strictly increasing observation times (>= 0).
    c : array_like, shape (n_t, n_z)
        Concentrations (cell averages) at ``t``.
    model : str, kernel class or instance
        As in :func:`fit_msd`. A residence-time kernel is passed as an instance, e.g.
        ``kernels.MobileImmobile(D=0.5, k=10, bed=residence.Gamma(0.5, 0.05))``: its numbers are
        fitted from there, its bed law is held fixed.
    c0 : array_like (n_z,) or callable, optional
        The profile at time 0; then every row of ``c`` is fitted. Without it, ``c[0]`` is the
        initial profile at ``t[0]`` and rows 1.. are fitted.
    sigma : float or array_like broadcastable to the fitted rows, optional
        Standard errors of ``c``; without it one level is estimated (and counted in AIC/BIC).
    p0, fixed, scale, max_nfev
        As in :func:`fit_msd`; ``scale`` defaults to ``"linear"`` here (profiles have zeros).
    L : float, optional
        Half-length; by default from ``z``.
    substeps : int
        Solver steps per observation interval (the first one graded towards the start for
        power-law kernels). The solver error is second order in 1/substeps (first to
        second for power laws); raise it if the noise is below about 1e-4 of max c.

    Returns
    -------
    FitResult
        ``fitted`` and ``residuals`` have the shape of the fitted rows.
    """
    z = _validate.real_array("z", z, ndim=(1,))
    t = _validate.nonnegative_times("t", t, ndim=(1,), increasing="strictly")
    c = _validate.real_array("c", c, ndim=(2,))
    if c.shape != (t.size, z.size):
        raise ValueError(f"c must have shape (t.size, z.size) = {(t.size, z.size)}, got {c.shape}")
    grid = _grid_of(z, L)
    substeps = _validate.positive_int("substeps", substeps, minimum=2)
    if c0 is None:
        if t.size < 2:
            raise ValueError("t: without c0 at least two profiles are needed (the first is the initial one)")
        start, t0, data, obs = c[0], t[0], c[1:], t[1:]
    else:
        start = c0(grid.z) if callable(c0) else _validate.real_array("c0", c0, ndim=(1,))
        if np.shape(start) != (z.size,):
            raise ValueError(f"c0 must have z.size = {z.size} values, got shape {np.shape(start)}")
        if t[0] <= 0:
            raise ValueError("t must be > 0 when c0 (the profile at time 0) is given")
        t0, data, obs = 0.0, c, t
    tau = obs - t0
    mod = resolve(model, p0)
    if t0 > 0 and mod.cls.time_change is not MemoryKernel.time_change:
        raise ValueError(f"model {mod.name!r}: its diffusivity depends on the time since the start (a time change), so "
                         "the first profile cannot stand in for the initial one at t[0] > 0; give c0, the profile at "
                         "time 0")
    if mod.p0 is not None and all(n in mod.p0 for n in mod.names):
        starts = [mod.p0]
    else:
        starts = [{**s, **(mod.p0 or {})} for s in starts_from_data(mod, *_msd_of(grid, start, data, tau))]

    def forward(theta):
        kern = mod.cls(**mod.constants, **theta)
        rl = kern.riemann_liouville
        # equal steps only for a scheme that needs them (gl, product: e.g. a delayed bed law); a
        # residence-time kernel with a completely monotone bed runs 'exponential' on a fitted sum, graded
        uniform = rl is None and not schemes.select(kern).graded
        grading = 1.0 if rl is None else min(max((2.0 - rl.alpha) / rl.alpha, 1.0), 3.0)
        tg, idx = _time_grid(tau, substeps, grading, uniform)
        scheme = "l1" if rl is not None else None
        sol = solve(kern, grid, start, time_grid=tg, scheme=scheme, save_at=tg.t[idx])
        return sol.c

    if max_nfev is not None:
        max_nfev = _validate.positive_int("max_nfev", max_nfev)
    # a residence-time kernel runs on a sum of exponentials fitted to it at each evaluation, exact only
    # to its tolerance: differences over scipy's default step (1.5e-8 relative) would be that jitter
    # (measured: a derivative 8% off at 1e-8, 1% at 1e-6); a step of sqrt(tol) leaves ~sqrt(tol) of each
    diff_step = None
    kern = mod.cls(**mod.constants, **starts[0])
    if kern.riemann_liouville is None and schemes.select(kern) is schemes.NaturalExponentialScheme:
        diff_step = float(np.sqrt(quadrature.fitted.DEFAULT_TOL))
    return least_squares_fit(mod, forward, data, kind="profiles", sigma=sigma, scale=scale, fixed=fixed,
                             starts=starts, max_nfev=max_nfev, diff_step=diff_step)


def _msd_of(grid, start, data, tau):
    """The growth of the profiles' variance, for starting values: profile MSD minus the initial one."""
    from ..analysis import moments

    var0 = moments(grid.z, start).variance
    m = moments(grid.z, data).variance - var0
    return tau, np.where(m > 0, m, np.nan)
