"""memdiff.analysis: closed-form MSDs against the solver, local exponents, power-law fits."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import memdiff
from memdiff import TimeGrid, kernels
from memdiff import analysis as A

# a domain long enough that the walls do not matter over t <= 10; the finite-volume
# second moment evolves exactly as the continuum one (summation by parts), so cells
# may be coarse and only time is resolved
GRID = memdiff.Grid(3000, L=30.0)
C0 = np.exp(-GRID.z**2 / (2 * 0.1**2))
TIMES = np.logspace(-3, 1, 25)


def test_msd_jeffreys_matches_solver():
    """<= 1e-3 relative over t in [1e-3/k, 10/k] (D = k = 1, beta = 1/9); measured 7e-7."""
    sol = memdiff.solve(kernels.Jeffreys(1.0, 1.0, 1 / 9), GRID, C0, time_grid=TimeGrid.graded(10.0, 4000, 3.0), save_at=np.r_[0.0, TIMES])
    m = sol.msd() - sol.msd()[0]  # the initial variance adds
    ref = A.msd_jeffreys(sol.t, D=1.0, k=1.0, beta=1 / 9)
    assert np.abs(m[1:] / ref[1:] - 1).max() <= 1e-3


@pytest.mark.parametrize("alpha", [1 / 3, 2 / 3])
def test_msd_fractional_matches_solver(alpha):
    """Graded grid r = max((2-α)/α, 3): measured 1.5e-5 (α = 1/3) and 4.9e-4 (α = 2/3)."""
    tg = TimeGrid.graded(10.0, 4000, max((2 - alpha) / alpha, 3.0))
    sol = memdiff.solve(kernels.PowerLaw(1.0, alpha), GRID, C0, time_grid=tg, scheme="soe", save_at=np.r_[0.0, TIMES])
    m = sol.msd() - sol.msd()[0]
    ref = A.msd_fractional(sol.t, D_alpha=1.0, alpha=alpha)
    assert np.abs(m[1:] / ref[1:] - 1).max() <= 1e-3


def test_msd_of_all_grains_is_fickian():
    """Two-state grains from an equilibrium start: the total profile spreads as 2 D_F t exactly."""
    beta = 1 / 9
    cd0 = beta / (1 + beta) * C0
    sol = memdiff.solve_two_species(GRID, cd0, cd0 / beta, D=1.0, k=1.0, beta=beta, t_final=2.0, dt=2e-3, save_at=[0.0, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(sol.msd("total") - sol.msd("total")[0], A.msd_fickian(sol.t, D=beta / (1 + beta)), rtol=1e-9, atol=1e-14)


def test_local_exponent_minimum_of_jeffreys():
    """1 -> minimum -> 1; for beta = 1/9 the minimum is ~0.36 near a t ~ 4 (a = k(1+beta))."""
    D, k, beta = 1.0, 2.0, 1 / 9
    a = k * (1 + beta)
    exact = minimize_scalar(lambda lt: float(A.local_exponent_jeffreys(np.exp(lt), D=D, k=k, beta=beta)), bounds=(-3, 5),
                            method="bounded", options={"xatol": 1e-10})
    t_star = np.exp(exact.x)
    assert 3.0 < a * t_star < 5.0 and 0.35 < exact.fun < 0.38
    t = np.logspace(-3, 3, 601)
    num = A.local_exponent(t, A.msd_jeffreys(t, D=D, k=k, beta=beta), window=3)
    i = int(np.nanargmin(num))
    assert abs(np.log10(t[i] / t_star)) <= 0.01  # one grid spacing
    np.testing.assert_allclose(num[1:-1], A.local_exponent_jeffreys(t, D=D, k=k, beta=beta)[1:-1], atol=2e-4)
    np.testing.assert_allclose(num[[0, -1]], 1.0, atol=1e-2)


def test_local_exponent_of_pure_power_laws_any_spacing():
    for t in (np.linspace(0.01, 5.0, 300), np.logspace(-2, 2, 300)):
        np.testing.assert_allclose(A.local_exponent(t, 3.0 * t**0.42), 0.42, rtol=1e-12)


def test_local_exponent_averages_noise():
    rng = np.random.default_rng(0)
    t = np.logspace(-1, 2, 400)
    noisy = t**0.7 * np.exp(0.01 * rng.standard_normal(t.size))
    rough = A.local_exponent(t, noisy, window=3)
    smooth = A.local_exponent(t, noisy, window=31)
    assert np.nanstd(smooth - 0.7) < 0.2 * np.nanstd(rough - 0.7)
    assert abs(np.nanmean(smooth) - 0.7) < 0.01


def test_fit_power_law_recovers_exponent_and_stderr_covers():
    """Synthetic MSD = 2 t^0.6 with 5% log-normal noise: the 95% interval covers the truth
    in 95% of 400 replicates (binomial 3-sigma band 91.7% .. 98.3%)."""
    rng = np.random.default_rng(7)
    t = np.logspace(-2, 2, 40)
    covered = 0
    estimates = []
    for _ in range(400):
        y = 2.0 * t**0.6 * np.exp(0.05 * rng.standard_normal(t.size))
        fit = A.fit_power_law(t, y, t_min=0.01, t_max=100.0)
        estimates.append(fit.exponent)
        covered += abs(fit.exponent - 0.6) <= 1.96 * fit.stderr
    assert 0.917 <= covered / 400 <= 0.983
    assert abs(np.mean(estimates) - 0.6) < 3 * np.std(estimates) / np.sqrt(400)
    exact = A.fit_power_law(t, 2.0 * t**0.6, t_min=0.1, t_max=10.0)
    assert exact.exponent == pytest.approx(0.6, abs=1e-12) and exact.prefactor == pytest.approx(2.0, rel=1e-12)
    assert exact.n_points == int(np.sum((t >= 0.1) & (t <= 10.0)))


@pytest.mark.parametrize(
    "kw,pattern",
    [
        (dict(t_min=1.0, t_max=1.0), "^t_min must be < t_max"),
        (dict(t_min=2.0, t_max=1.0), "^t_min must be < t_max"),
        (dict(t_min=1.0, t_max=1.5), r"holds 2 points; at least 3 are needed"),
        (dict(t_min=-1.0, t_max=1.0), "^t_min must"),
    ],
)
def test_fit_power_law_bad_windows(kw, pattern):
    t = np.logspace(-2, 2, 40)
    with pytest.raises(ValueError, match=pattern):
        A.fit_power_law(t, t**0.5, **kw)


def test_fit_power_law_refuses_non_positive_msd():
    t = np.logspace(-2, 2, 40)
    y = t**0.5
    y[10] = 0.0
    with pytest.raises(ValueError, match="^msd must be > 0 in the fit window"):
        A.fit_power_law(t, y, t_min=0.01, t_max=100.0)


def test_moments_and_solution_share_code():
    z = np.linspace(-5, 5, 2001)
    c = np.exp(-((z - 0.3) ** 2) / (2 * 0.5**2))[None, :] * np.array([[1.0], [2.0]])
    m = A.moments(z, c)
    np.testing.assert_allclose(m.mass, [np.sqrt(2 * np.pi) * 0.5, 2 * np.sqrt(2 * np.pi) * 0.5], rtol=1e-10)
    np.testing.assert_allclose(m.mean, 0.3, rtol=1e-10)
    np.testing.assert_allclose(m.variance, 0.25, rtol=1e-10)
    sol = memdiff.solve(kernels.Fickian(0.1), memdiff.Grid(100, L=5.0), lambda x: np.exp(-x**2), t_final=1.0, dt=0.1)
    np.testing.assert_array_equal(sol.msd(), A.msd(sol.z, sol.c, sol.grid.dz))
    with pytest.raises(ValueError, match="^z must be uniformly spaced"):
        A.moments(np.array([0.0, 1.0, 3.0]), np.ones(3))
    with pytest.raises(ValueError, match="^c must have z.size = 3"):
        A.moments(np.array([0.0, 1.0, 2.0]), np.ones(4))


def test_a_row_without_mass_warns_naming_the_row_and_time():
    """A zero-mass field gave NaN moments without a word; a negative mass gives numbers that are no
    distribution's. Each warns once, naming how many rows, the first one and its time, and points
    at the caller."""
    import warnings

    z = np.linspace(-1, 1, 5)
    c = np.array([[0.0] * 5, [1.0, 2.0, 3.0, 2.0, 1.0], [0.0, -1.0, 0.0, 0.0, 0.0]])
    with pytest.warns(RuntimeWarning, match=r"^c: 2 of 3 rows have no positive mass \(first: row 0, mass 0\); their "
                                            r"moments are NaN \(zero mass\) or not those of a distribution") as rec:
        m = A.moments(z, c)
    assert len(rec) == 1 and rec[0].filename == __file__
    assert np.isnan(m.variance[0]) and np.isfinite(m.variance[1])
    with pytest.warns(RuntimeWarning, match=r"^c: 1 of 2 rows have no positive mass \(first: row 1 at t = 0.5, mass -0.5\)"):
        A.msd(z, c[1:], t=[0.0, 0.5])
    with pytest.warns(RuntimeWarning, match=r"^c has no positive mass \(mass 0\)"):
        A.non_gaussian(z, np.zeros(5))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        A.moments(z, c[1])  # a positive mass: silent
    with pytest.raises(ValueError, match=r"^t must have one time per row of c, 3, got 2"):
        A.moments(z, c, t=[0.0, 1.0])


def test_a_solution_whose_field_has_no_mass_warns_with_the_time():
    sol = memdiff.solve(kernels.Fickian(0.1), memdiff.Grid(10), np.zeros(10), t_final=1.0, dt=0.5)
    for call in (sol.msd, sol.spreading, sol.centroid):
        with pytest.warns(RuntimeWarning, match=r"^c: 3 of 3 rows have no positive mass \(first: row 0 at t = 0, mass 0\)") as rec:
            assert np.isnan(call()).all()
        assert rec[0].filename == __file__
    two = memdiff.TwoSpeciesSolution(t=sol.t, z=sol.z, cd=sol.c + 1.0, cnd=sol.c, D=1.0, k=1.0, beta=1.0, dt=0.5,
                                     n_steps=2, wall_time=0.0, grid=sol.grid)
    with pytest.warns(RuntimeWarning, match=r"^cnd: 3 of 3 rows have no positive mass"):
        two.msd("cnd")


def test_closed_forms_limits():
    t = np.logspace(-6, 6, 50)
    D, k, beta = 1.3, 4.0, 0.5
    D_F = D * beta / (1 + beta)
    j = A.msd_jeffreys(t, D=D, k=k, beta=beta)
    np.testing.assert_allclose(j[:3], 2 * D * t[:3], rtol=1e-5)  # full D at first
    np.testing.assert_allclose(j[-3:], 2 * D_F * t[-3:] + 2 * (D - D_F) / (k * (1 + beta)), rtol=1e-12)
    np.testing.assert_allclose(A.msd_fractional(t, D_alpha=1.0, alpha=1.0), A.msd_fickian(t, D=1.0), rtol=1e-14)
    with pytest.raises(ValueError, match="^alpha must"):
        A.msd_fractional(t, D_alpha=1.0, alpha=1.5)
