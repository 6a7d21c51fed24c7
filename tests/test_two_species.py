"""solve_two_species: the paper's Eq. react_diff, checked three independent ways."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import memdiff
from memdiff import kernels
from references import observed_order

D, K, BETA = 1.0, 20.0, 1.0 / 9.0
N_CELLS = 40


def _band(grid, height=1.0 / 0.4):
    return np.where(np.abs(grid.z) < 0.2, height, 0.0)


def _mol_reference(grid, cd0, cnd0, T, method):
    """Method of lines: the same spatial discretisation, integrated by a stiff ODE solver."""
    n, dz = grid.n_cells, grid.dz
    main = np.full(n, -2.0)
    main[0] = main[-1] = -1.0
    L = sp.diags([np.ones(n - 1), main, np.ones(n - 1)], [-1, 0, 1]) / dz**2
    eye = sp.identity(n)
    A = sp.bmat([[D * L - K * eye, K * BETA * eye], [K * eye, -K * BETA * eye]]).tocsc()
    sol = solve_ivp(lambda t, y: A @ y, (0.0, T), np.concatenate([cd0, cnd0]), method=method,
                    jac=A, rtol=1e-11, atol=1e-13, t_eval=[T])
    assert sol.success
    return sol.y[:n, -1], sol.y[n:, -1]


def _mode_reference(grid, cd0, cnd0, T):
    """Per-mode 2x2 matrix exponential of the space-discrete system."""
    from scipy.fft import dct, idct

    n = grid.n_cells
    x = (2.0 / grid.dz) ** 2 * np.sin(np.arange(n) * np.pi / (2 * n)) ** 2
    a, b = dct(cd0, type=2, norm="ortho"), dct(cnd0, type=2, norm="ortho")
    out = np.array([expm(np.array([[-D * xi - K, K * BETA], [K, -K * BETA]]) * T) @ [ai, bi] for xi, ai, bi in zip(x, a, b)])
    return idct(out[:, 0], type=2, norm="ortho"), idct(out[:, 1], type=2, norm="ortho")


@pytest.mark.parametrize("method", ["BDF", "Radau"])
def test_matches_stiff_method_of_lines(method):
    grid = memdiff.Grid(N_CELLS)
    cd0 = BETA / (1 + BETA) * _band(grid)
    cnd0 = cd0 / BETA
    T = 0.1
    ref_cd, ref_cnd = _mol_reference(grid, cd0, cnd0, T, method)
    two = memdiff.solve_two_species(grid, cd0, cnd0, D=D, k=K, beta=BETA, t_final=T, dt=1e-4, save_at=[T])
    jeff = memdiff.solve(kernels.Jeffreys(D, K, BETA), grid, cd0, t_final=T, dt=1e-4, save_at=[T])
    assert np.abs(two.cd[-1] - ref_cd).max() <= 1e-6
    assert np.abs(two.cnd[-1] - ref_cnd).max() <= 1e-6
    assert np.abs(jeff.c[-1] - ref_cd).max() <= 1e-6


def test_equilibrium_start_equals_jeffreys_kernel_at_second_order():
    """From βc_nd = c_d the two-species c_d and the Jeffreys memory-flux c are the same
    space-discrete function; their difference is time error only, shrinking like dt²."""
    grid = memdiff.Grid(N_CELLS)
    cd0 = 1.0 + np.cos(np.pi * grid.z) + 0.3 * np.cos(3 * np.pi * grid.z)
    T = 0.2
    steps = np.array([20, 40, 80, 160])
    diffs = []
    for N in steps:
        two = memdiff.solve_two_species(grid, cd0, cd0 / BETA, D=D, k=K, beta=BETA, t_final=T, dt=T / N, save_at=[T])
        jeff = memdiff.solve(kernels.Jeffreys(D, K, BETA), grid, cd0, t_final=T, dt=T / N, save_at=[T])
        diffs.append(np.abs(two.cd[-1] - jeff.c[-1]).max())
    assert abs(observed_order(T / steps, diffs) - 2.0) < 0.15, diffs


@pytest.mark.parametrize(
    "partition",
    ["all_mobile", "all_frozen", "mixed"],
)
def test_non_equilibrium_start_matches_mode_expm(partition):
    grid = memdiff.Grid(N_CELLS)
    band = _band(grid)
    cd0, cnd0 = {
        "all_mobile": (band, np.zeros_like(band)),
        "all_frozen": (np.zeros_like(band), band),
        "mixed": (0.5 * band, 1.0 + 0.5 * np.cos(np.pi * grid.z)),
    }[partition]
    T = 0.1
    ref_cd, ref_cnd = _mode_reference(grid, cd0, cnd0, T)
    steps = np.array([50, 100, 200, 400])
    errs = []
    for N in steps:
        s = memdiff.solve_two_species(grid, cd0, cnd0, D=D, k=K, beta=BETA, t_final=T, dt=T / N, save_at=[T])
        errs.append(max(np.abs(s.cd[-1] - ref_cd).max(), np.abs(s.cnd[-1] - ref_cnd).max()))
    assert abs(observed_order(T / steps, errs) - 2.0) < 0.15, errs
    assert errs[-1] < 1e-5


def test_mass_conserved_and_long_time_partition():
    grid = memdiff.Grid(N_CELLS)
    band = _band(grid)
    # slowest symmetric mode decays like exp(-pi^2 D_F t): t = 40 leaves 1e-17 of it
    s = memdiff.solve_two_species(grid, band, np.zeros_like(band), D=D, k=K, beta=BETA, t_final=40.0, dt=0.02)
    m = s.mass()
    np.testing.assert_allclose(m, m[0], rtol=1e-13)
    # steady state: uniform, partitioned beta/(1+beta) : 1/(1+beta) (Eq. cd_cnd_ss)
    np.testing.assert_allclose(s.cd[-1], BETA / (1 + BETA) * 0.5, rtol=1e-8)
    np.testing.assert_allclose(s.cnd[-1], 1 / (1 + BETA) * 0.5, rtol=1e-8)
    assert s.msd("total").shape == s.t.shape
    cd, cnd = s.at(s.t[3])
    np.testing.assert_array_equal(cd, s.cd[3])


def test_bad_input():
    grid = memdiff.Grid(10)
    z = np.zeros(10)
    with pytest.raises(ValueError, match="^k must"):
        memdiff.solve_two_species(grid, z, z, D=1, k=-1, beta=1, t_final=1, dt=0.1)
    with pytest.raises(ValueError, match="^cnd0 must have shape"):
        memdiff.solve_two_species(grid, z, np.zeros(3), D=1, k=1, beta=1, t_final=1, dt=0.1)
    with pytest.raises(ValueError, match="^species must"):
        memdiff.solve_two_species(grid, z, z, D=1, k=1, beta=1, t_final=1, dt=0.1).msd("bed")
