"""Sum-of-exponentials history: the approximation itself, and the fast L1 solver against direct L1."""

from __future__ import annotations

import math

import numpy as np
import pytest

import memdiff
from memdiff import _loops, _numba, kernels
from memdiff.quadrature import soe_approximation
from references import ml_mode_factor, observed_order, semi_discrete


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5, 2 / 3, 0.9])
@pytest.mark.parametrize("tol", [1e-6, 1e-9, 1e-12])
@pytest.mark.parametrize("span", [1e2, 1e6])
def test_soe_error_below_tol_on_dense_grid(alpha, tol, span):
    dt = 1e-4
    soe = soe_approximation(alpha, dt, dt * span, tol)
    # an independent, denser and shifted grid than the one the construction checks
    t = dt * span ** np.linspace(0, 1, 40_001)[1:-1] * (1 + 1e-7)
    exact = t ** (alpha - 1) / math.gamma(alpha)
    err = np.abs(soe(t) / exact - 1).max()
    assert err <= tol
    assert soe.max_rel_error <= tol
    assert np.all(soe.rates > 0) and np.all(np.diff(soe.rates) > 0)


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_soe_size_target(alpha):
    """M <= 50 at tol = 1e-9 over T/dt = 1e6."""
    soe = soe_approximation(alpha, 1e-6, 1.0, 1e-9)
    assert soe.n_terms <= 50, soe.n_terms


@pytest.mark.parametrize("tol", [0.0, -1e-3, 1.0, 2.0, np.nan])
def test_bad_tol(tol):
    with pytest.raises(ValueError, match=r"^tol must be a finite number in \(0, 1\)"):
        soe_approximation(0.5, 1e-3, 1.0, tol)
    grid = memdiff.Grid(8)
    with pytest.raises(ValueError, match=r"^tol must be a finite number in \(0, 1\)"):
        memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, np.ones(8), t_final=1.0, dt=0.1, scheme="soe", tol=tol)


def test_tol_only_for_soe():
    with pytest.raises(ValueError, match="^tol applies to scheme 'soe' only, not to 'l1'"):
        memdiff.solve(kernels.PowerLaw(1.0, 0.5), memdiff.Grid(8), np.ones(8), t_final=1.0, dt=0.1, scheme="l1", tol=1e-8)
    with pytest.raises(ValueError, match="^dt must be < t_final"):
        soe_approximation(0.5, 2.0, 1.0)


@pytest.mark.parametrize("alpha", [0.3, 2 / 3, 0.9])
@pytest.mark.parametrize("tol", [1e-6, 1e-10])
def test_soe_solver_agrees_with_direct_l1(alpha, tol):
    """Same scheme up to the SOE error: max difference <= 10 tol max|c|."""
    grid = memdiff.Grid(60)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    kern = kernels.PowerLaw(0.8, alpha)
    kw = dict(t_final=0.5, dt=0.5 / 400)
    direct = memdiff.solve(kern, grid, c0, scheme="l1", **kw)
    fast = memdiff.solve(kern, grid, c0, scheme="soe", tol=tol, **kw)
    assert fast.scheme == "soe"
    assert np.abs(fast.c - direct.c).max() <= 10 * tol * np.abs(direct.c).max()
    np.testing.assert_allclose(fast.mass(), grid.integrate(c0), rtol=1e-13)


def test_soe_with_source_agrees_and_keeps_order():
    """The manufactured smooth solution of the L1 test: soe converges at 2 - alpha too."""
    alpha, D_alpha = 0.5, 0.7
    grid = memdiff.Grid(40)
    x_h = (2.0 / grid.dz) ** 2 * np.sin(np.pi * grid.dz / 2.0) ** 2
    source = lambda t, z: (2 * t + x_h * D_alpha * 2 * t ** (1 + alpha) / math.gamma(2 + alpha)) * np.cos(np.pi * z)
    kern = kernels.PowerLaw(D_alpha, alpha)
    steps = np.array([25, 50, 100, 200])
    errs = []
    for N in steps:
        sol = memdiff.solve(kern, grid, np.zeros(40), t_final=1.0, dt=1.0 / N, scheme="soe", source=source, save_at=[1.0])
        errs.append(np.abs(sol.c[-1] - np.cos(np.pi * grid.z)).max())
    assert abs(observed_order(1.0 / steps, errs) - 1.5) < 0.15, errs


def test_soe_first_order_at_fixed_T_for_band():
    grid = memdiff.Grid(50)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    ref = semi_discrete(c0, 50, 1.0, 0.1, ml_mode_factor(0.5, 1.0))
    steps = np.array([50, 100, 200, 400, 800])
    errs = [
        np.abs(memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, c0, t_final=0.1, dt=0.1 / N, scheme="soe", save_at=[0.1]).c[-1] - ref).max()
        for N in steps
    ]
    assert abs(observed_order(0.1 / steps, errs) - 1.0) < 0.15


def test_history_machinery_reproduces_a_direct_exponential_convolution():
    """Handed one exponential e^{-s tau} as its history kernel, the U-recursion must hold
    U^n = sum_{k<=n} F^k e^{-s (t_n - t_k)} (1 - e^{-s tau_k}) / (s tau_k), the exact integral
    of the piecewise-constant flux rate against the exponential, on a graded grid too."""
    rng = np.random.default_rng(1)
    n_cells, n_steps, s = 6, 30, 7.0
    dz = 2.0 / n_cells
    t = memdiff.TimeGrid.graded(1.5, n_steps, 2.0).t.copy()
    c = rng.random(n_cells)
    g = np.diff(c) / dz
    U = np.zeros((1, n_cells - 1))
    fluxes = []
    for n in range(1, n_steps + 1):
        before = c.copy()
        _loops.run_soe(c, g, U, n - 1, n, dz, t, 0.0, 0.4, 0.8, np.array([1.3]), np.array([s]), np.zeros((0, n_cells)))
        fluxes.append(dz * np.cumsum(c - before)[:-1])  # F^n from delta^n = div F^n
        tau = np.diff(t[: n + 1])
        direct = sum(F * np.exp(-s * (t[n] - t[k])) * -np.expm1(-s * tau[k - 1]) / (s * tau[k - 1]) for k, F in enumerate(fluxes, start=1))
        np.testing.assert_allclose(U[0], direct, rtol=1e-10, atol=1e-14)


def test_soe_loop_matches_twin():
    rng = np.random.default_rng(2)
    n = 21
    soe = soe_approximation(0.6, 1e-3, 0.2, 1e-8)
    t = memdiff.TimeGrid.uniform(0.2, 200).t.copy()
    dz = 2.0 / n
    c0 = rng.random(n)
    out = []
    for loops in (_numba, _loops):
        c, g = c0.copy(), np.diff(c0) / dz
        U = np.zeros((soe.n_terms, n - 1))
        assert loops.run_soe(c, g, U, 0, 200, dz, t, 0.0, 0.4, 1.0, soe.weights.copy(), soe.rates.copy(), np.zeros((0, n))) == _numba.OK
        out.append((c, U))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=1e-12)
    np.testing.assert_allclose(out[0][1], out[1][1], rtol=1e-10, atol=1e-14 * np.abs(out[1][1]).max())
