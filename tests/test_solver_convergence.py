"""Measured orders of the memory-flux solver against exact references.

Time: the exact solution of the space-discrete problem (DCT modes, per-mode
matrix exponential or Mittag-Leffler), so only the time error is measured.
Space: the exact series solutions of memdiff.exact at fixed T, with dt small
enough that the time error is shown not to matter.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import memdiff
from memdiff import exact, kernels
from references import memory_mode_factor, ml_mode_factor, observed_order, semi_discrete

BETA = 1.0 / 9.0
DA = 0.05
N_CELLS = 50


def _data(grid, which):
    if which == "cosine":
        return 1.0 + np.cos(np.pi * grid.z)
    return np.where(np.abs(grid.z) < 0.2, 1.0 / 0.4, 0.0)


def _time_errors(kernel, scheme, c0, T, steps, factor):
    grid = memdiff.Grid(c0.size)
    ref = semi_discrete(c0, c0.size, 1.0, T, factor)
    errs = []
    for N in steps:
        sol = memdiff.solve(kernel, grid, c0, t_final=T, dt=T / N, scheme=scheme, save_at=[T])
        assert sol.t[-1] == pytest.approx(T) and sol.n_steps == N
        errs.append(np.abs(sol.c[-1] - ref).max())
    return np.array(errs)


@pytest.mark.parametrize(
    "which,T,steps",
    [
        ("cosine", 0.1, [20, 40, 80, 160]),
        ("cosine", 1.0, [160, 320, 640, 1280]),
        ("band", 0.1, [20, 40, 80, 160]),
        ("band", 1.0, [160, 320, 640, 1280]),
    ],
)
def test_jeffreys_is_second_order_in_time(which, T, steps):
    """BDF2 flux with exact exponential history and a geometric start.

    Measured successive orders at T = 1 (memory rate 22, so dt·rate = 2.2 at N = 10):
    0.86, 1.28, 1.60, 1.79, 1.89, 1.95, 1.97 for N = 10 .. 1280; the fit uses the
    asymptotic range. At T = 0.1: 1.78, 1.90, 1.95, 1.98, ...
    """
    grid = memdiff.Grid(N_CELLS)
    kernel = kernels.Jeffreys(D=1.0, k=1.0 / DA, beta=BETA)
    factor = memory_mode_factor(1.0, [-1.0 / DA], [(1.0 + BETA) / DA])
    steps = np.array(steps)
    errs = _time_errors(kernel, "exponential", _data(grid, which), T, steps, factor)
    order = observed_order(T / steps, errs)
    assert abs(order - 2.0) < 0.15, (errs, order)


@pytest.mark.parametrize("scheme", ["gl", "l1"])
@pytest.mark.parametrize("alpha", [0.5, 0.7])
@pytest.mark.parametrize("which", ["cosine", "band"])
def test_power_law_first_order_at_fixed_T(scheme, alpha, which):
    """Non-smooth-in-time solutions (E_α(-λt^α)): both schemes are first order at fixed T."""
    grid = memdiff.Grid(N_CELLS)
    kernel = kernels.PowerLaw(D_alpha=1.0, alpha=alpha)
    steps = np.array([50, 100, 200, 400, 800])
    T = 0.1
    errs = _time_errors(kernel, scheme, _data(grid, which), T, steps, ml_mode_factor(alpha, 1.0))
    order = observed_order(T / steps, errs)
    assert abs(order - 1.0) < 0.15, (errs, order)


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.7])
def test_l1_order_two_minus_alpha_for_smooth_solution(alpha):
    """Manufactured c = t² cos(πz): with the matching source, L1 converges at 2-α, GL at 1.

    On the grid cos(πz_i) is an eigenvector of the discrete Laplacian with eigenvalue x_h,
    and ₀D^{1-α} t² = 2 t^{1+α}/Γ(2+α), so s = [2t + D_α x_h 2t^{1+α}/Γ(2+α)] cos(πz)
    makes t² cos(πz_i) the exact space-discrete solution.
    """
    grid = memdiff.Grid(N_CELLS)
    D_alpha = 0.7
    x_h = (2.0 / grid.dz) ** 2 * np.sin(np.pi * grid.dz / 2.0) ** 2
    source = lambda t, z: (2 * t + x_h * D_alpha * 2 * t ** (1 + alpha) / math.gamma(2 + alpha)) * np.cos(np.pi * z)
    kernel = kernels.PowerLaw(D_alpha=D_alpha, alpha=alpha)
    T = 1.0
    ref = T**2 * np.cos(np.pi * grid.z)
    steps = np.array([25, 50, 100, 200, 400])
    for scheme, expected in (("l1", 2.0 - alpha), ("gl", 1.0)):
        errs = [
            np.abs(
                memdiff.solve(kernel, grid, np.zeros(N_CELLS), t_final=T, dt=T / N, scheme=scheme, save_at=[T], source=source).c[-1]
                - ref
            ).max()
            for N in steps
        ]
        order = observed_order(T / steps, errs)
        assert abs(order - expected) < 0.15, (scheme, errs, order)


def test_fickian_is_the_heat_equation():
    """Fickian kernel = Crank-Nicolson heat equation: second order, and the semi-discrete
    reference is e^{-D x t} per mode."""
    grid = memdiff.Grid(N_CELLS)
    D = 0.3
    c0 = _data(grid, "band")
    steps = np.array([40, 80, 160, 320])
    errs = _time_errors(kernels.Fickian(D), None, c0, 0.2, steps, lambda x, t: np.exp(-D * x * t))
    assert abs(observed_order(0.2 / steps, errs) - 2.0) < 0.15


# --- space -------------------------------------------------------------------------

CELLS = np.array([20, 40, 80, 160])  # multiples of 5: the band edges ±0.2 fall on faces


@pytest.mark.parametrize("T,N", [(0.01, 200), (0.1, 500), (1.0, 6000)])
def test_jeffreys_pulse_spatial_order(T, N):
    Da = 5e-3
    kernel = kernels.Jeffreys(D=1.0, k=1.0 / Da, beta=BETA)
    factor = memory_mode_factor(1.0, [-1.0 / Da], [(1.0 + BETA) / Da])
    errs, time_errs = [], []
    for n in CELLS:
        grid = memdiff.Grid(int(n))
        c0 = np.where(np.abs(grid.z) < 0.2, BETA / (1 + BETA) / 0.4, 0.0)
        c = memdiff.solve(kernel, grid, c0, t_final=T, dt=T / N, save_at=[T]).c[-1]
        ref = exact.two_species_pulse(grid.z, T, beta=BETA, Da=Da, ell=0.2, n_terms=20000).cd
        errs.append(np.abs(c - ref).sum() * grid.dz)
        time_errs.append(np.abs(c - semi_discrete(c0, int(n), 1.0, T, factor)).sum() * grid.dz)
    assert max(time_errs) < 0.1 * errs[-1]  # dt does not matter
    order = observed_order(2.0 / CELLS, errs)
    assert order > 1.7, (errs, order)  # measured 1.85 (T=0.01), 2.03 (0.1), 2.10 (1)


# the L1 scheme's direct history is O(N^2): at 8000 steps its SOE form gives the same L1 answer to
# its tol (1e-10, test_soe_solver_agrees_with_direct_l1) in O(N M), 0.1 s instead of 12 s per grid
@pytest.mark.parametrize("T,N,scheme", [(0.01, 4000, "l1"), (0.1, 4000, "l1"), (1.0, 8000, "soe")])
def test_power_law_pulse_spatial_order(T, N, scheme):
    alpha = 0.5
    kernel = kernels.PowerLaw(D_alpha=1.0, alpha=alpha)
    errs, time_errs = [], []
    for n in CELLS:
        grid = memdiff.Grid(int(n))
        c0 = np.where(np.abs(grid.z) < 0.2, 1.0 / 0.4, 0.0)
        c = memdiff.solve(kernel, grid, c0, t_final=T, dt=T / N, scheme=scheme, save_at=[T]).c[-1]
        ref = exact.fractional_pulse(grid.z, T, alpha=alpha, ell=0.2, n_terms=20000)
        errs.append(np.abs(c - ref).sum() * grid.dz)
        time_errs.append(np.abs(c - semi_discrete(c0, int(n), 1.0, T, ml_mode_factor(alpha, 1.0))).sum() * grid.dz)
    assert max(time_errs) < 0.2 * errs[-1]
    order = observed_order(2.0 / CELLS, errs)
    assert order > 1.2, (errs, order)  # the issue asks >= 0.9 for the discontinuous band


@pytest.mark.parametrize(
    "kernel,factor,richardson",
    [
        (
            kernels.Jeffreys(D=1.0, k=20.0, beta=BETA),
            lambda x, t: exact.two_species_modes(x, t, 1.0, 1.0 / BETA, beta=BETA, Da=0.05)[0],
            False,
        ),
        (kernels.PowerLaw(D_alpha=1.0, alpha=0.6), lambda x, t: exact.fractional_modes(x, t, alpha=0.6), True),
    ],
    ids=["jeffreys", "power_law"],
)
def test_smooth_data_spatial_order_two(kernel, factor, richardson):
    """cos(πz) data: the continuum solution is cos(πz)·f(π², t); the grid's eigenvalue
    differs by O(dz²), so the error is second order.

    L1's first-order time error (8e-5 at dt = 1e-4, the same on every grid) would
    hide the spatial error on the finer grids, so for the power law the time error is
    removed by Richardson extrapolation, 2 c(dt/2) - c(dt), leaving O(dt^{1+α}).
    """
    T, N = 0.1, 1000
    errs = []
    for n in CELLS:
        grid = memdiff.Grid(int(n))
        run = lambda steps, grid=grid: memdiff.solve(kernel, grid, np.cos(np.pi * grid.z), t_final=T, dt=T / steps, save_at=[T]).c[-1]
        c = 2.0 * run(2 * N) - run(N) if richardson else run(N)
        ref = np.cos(np.pi * grid.z) * factor(np.pi**2, T)
        errs.append(np.abs(c - ref).max())
    assert abs(observed_order(2.0 / CELLS, errs) - 2.0) < 0.15, errs
