"""Fractional and scaled Brownian grains (``particles.fbm``, ``particles.sbm``) against their exact laws.

The references are closed forms: the covariances K(t^a + s^a - |t-s|^a) and 2K min(t,s)^a, the
lag-1 increment correlation 2^(a-1) - 1 of fractional Gaussian noise, N(0, 2K t^a) marginals, and
on [-L, L] the Neumann heat kernel at theta = K t^a (``exact.heat_modes`` for a point start,
``exact.fickian_pulse`` for a band). A sample covariance of Gaussians with known mean 0 has
standard error sqrt((C_ii C_jj + C_ij^2)/n); every bound is 4 of them. Seeds are fixed, and the
tests below show that the checks reject a process with the wrong covariance.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from scipy import stats

import memdiff
from memdiff import particles
from memdiff.exact import fickian_pulse, heat_modes
from memdiff.particles import _costs, gaussian

K = 0.7
N_SIGMA = 4.0
ALPHAS = (0.5, 1.0, 1.5)
GRID = 0.125 * np.arange(17)  # 0, h, ..., 16 h: Davies-Harte
IRREGULAR = np.array([0.0, 0.07, 0.3, 0.3, 1.1, 1.7, 2.0])  # Cholesky (a repeat and t = 0 included)
PICK_GRID = [1, 2, 8, 13, 16]
PICK_IRREGULAR = [1, 2, 4, 5, 6]


# -- references and checks ------------------------------------------------------------------


def fbm_cov(t, s, alpha, K=K):
    t, s = np.meshgrid(t, s, indexing="ij")
    return K * (t**alpha + s**alpha - np.abs(t - s) ** alpha)


def sbm_cov(t, s, alpha, K=K):
    t, s = np.meshgrid(t, s, indexing="ij")
    return 2.0 * K * np.minimum(t, s) ** alpha


def covariance_z(d, C):
    """z-scores of the sample covariance (known mean 0) of the rows of d, shape (n_t, n), against C:
    (S - C) / sqrt((C_ii C_jj + C_ij^2) / n), upper triangle."""
    n = d.shape[1]
    S = d @ d.T / n
    var = np.diag(C)
    se = np.sqrt((np.outer(var, var) + C**2) / n)
    return ((S - C) / se)[np.triu_indices(C.shape[0])]


def max_cov_z(sample, pick, reference, alpha, K=K):
    t = sample.t[pick]
    return float(np.abs(covariance_z(sample.displacement()[pick], reference(t, t, alpha, K))).max())


def neumann_cell_probabilities(edges, x0, theta, L, n_modes=4000):
    r"""P(x in cell) for the Neumann heat kernel on [-L, L] from x0 at time theta (diffusivity 1):
    modes cos(k pi (x + L) / 2L), each integrated exactly over the cell; the mode factors are
    exact.heat_modes."""
    k = np.arange(1, n_modes + 1, dtype=float)
    w = k * np.pi / (2.0 * L)
    decay = heat_modes(w**2, theta)
    s = np.sin(np.outer(w, edges + L))
    return np.diff(edges) / (2.0 * L) + (2.0 / (k * np.pi) * decay * np.cos(w * (x0 + L))) @ (s[:, 1:] - s[:, :-1])


def chi2_p(sample, grid, probs):
    counts = np.rint(sample.histogram(grid) * sample.n_particles * grid.dz).astype(np.int64)
    ps = []
    for row, p in zip(counts, probs):
        assert row.sum() == sample.n_particles
        expected = p * (sample.n_particles / p.sum())
        assert expected.min() >= 5.0  # the chi^2 law holds
        ps.append(stats.chisquare(row, expected).pvalue)
    return min(ps)


# -- covariance: the exact law at several times ---------------------------------------------


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("times,pick", [(GRID, PICK_GRID), (IRREGULAR, PICK_IRREGULAR)], ids=["davies_harte", "cholesky"])
def test_fbm_covariance(alpha, times, pick):
    u = np.unique(times[times > 0])
    assert (gaussian._grid_step(u) is None) == (times is IRREGULAR)  # the path the id names
    sample = particles.fbm(40_000, alpha=alpha, K=K, t=times, L=math.inf, seed=11)
    assert max_cov_z(sample, pick, fbm_cov, alpha) <= N_SIGMA


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("times,pick", [(GRID, PICK_GRID), (IRREGULAR, PICK_IRREGULAR)], ids=["grid", "irregular"])
def test_sbm_covariance(alpha, times, pick):
    sample = particles.sbm(40_000, alpha=alpha, K=K, t=times, L=math.inf, seed=12)
    assert max_cov_z(sample, pick, sbm_cov, alpha) <= N_SIGMA


@pytest.mark.parametrize("make", ["fbm_grid", "fbm_irregular", "sbm"])
def test_alpha_one_is_brownian_motion(make):
    """At alpha = 1 both are Brownian motion with D = K: covariance 2K min(t, s) (= the fbm formula)."""
    times, pick = (IRREGULAR, PICK_IRREGULAR) if make == "fbm_irregular" else (GRID, PICK_GRID)
    gen = particles.sbm if make == "sbm" else particles.fbm
    sample = gen(40_000, alpha=1.0, K=K, t=times, L=math.inf, seed=13)
    t = sample.t[pick]
    np.testing.assert_allclose(fbm_cov(t, t, 1.0), sbm_cov(t, t, 1.0), rtol=1e-14)
    assert max_cov_z(sample, pick, sbm_cov, 1.0) <= N_SIGMA


# -- the checks can fail ----------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [0.5, 1.5])
def test_covariance_check_rejects_the_other_process(alpha):
    """sbm grains fail fbm's covariance check and fbm grains fail sbm's: same marginals, other law."""
    fbm = particles.fbm(40_000, alpha=alpha, K=K, t=GRID, L=math.inf, seed=14)
    sbm = particles.sbm(40_000, alpha=alpha, K=K, t=GRID, L=math.inf, seed=14)
    assert max_cov_z(sbm, PICK_GRID, fbm_cov, alpha) > 5 * N_SIGMA
    assert max_cov_z(fbm, PICK_GRID, sbm_cov, alpha) > 5 * N_SIGMA


def test_covariance_check_rejects_a_wrong_exponent():
    """fbm with alpha = 1.4 fails the check for alpha = 1.5 (a 7 % error in the variance at t = 2)."""
    wrong = particles.fbm(40_000, alpha=1.4, K=K, t=GRID, L=math.inf, seed=15)
    assert max_cov_z(wrong, PICK_GRID, fbm_cov, 1.5) > 2 * N_SIGMA


def test_the_embedding_check_can_fail(monkeypatch):
    """A row that is not a covariance (gamma(1) > gamma(0)) has negative circulant eigenvalues: refused."""
    monkeypatch.setattr(gaussian, "_fgn_autocovariance", lambda alpha, k: np.where(np.asarray(k) == 1, 2.0, 1.0))
    with pytest.raises(RuntimeError, match="eigenvalue"):
        particles.fbm(10, alpha=1.5, K=K, t=GRID, L=math.inf, seed=1)


# -- increments: where the two processes differ --------------------------------------------


def increment_correlation(sample):
    """Sample correlation of the increments over (10h, 11h] and (11h, 12h]: rows 10, 11, 12 of GRID."""
    d = sample.displacement()
    a, b = d[11] - d[10], d[12] - d[11]
    return float(np.corrcoef(a, b)[0, 1])


@pytest.mark.parametrize("alpha", ALPHAS)
def test_increment_correlation(alpha):
    n = 40_000
    rho = 2.0 ** (alpha - 1.0) - 1.0
    r_fbm = increment_correlation(particles.fbm(n, alpha=alpha, K=K, t=GRID, L=math.inf, seed=16))
    r_sbm = increment_correlation(particles.sbm(n, alpha=alpha, K=K, t=GRID, L=math.inf, seed=16))
    assert abs(r_fbm - rho) <= N_SIGMA * (1.0 - rho**2) / math.sqrt(n)
    assert abs(r_sbm) <= N_SIGMA / math.sqrt(n)
    if alpha != 1.0:  # the check tells them apart
        assert abs(r_sbm - rho) > 5 * N_SIGMA * (1.0 - rho**2) / math.sqrt(n)


# -- one-time law: Gaussian, alpha_2 = 0 ----------------------------------------------------


@pytest.mark.parametrize("alpha", [0.5, 1.5])
@pytest.mark.parametrize("model,times", [("fbm", GRID), ("fbm", IRREGULAR), ("sbm", IRREGULAR)],
                         ids=["fbm_grid", "fbm_irregular", "sbm"])
def test_marginals_are_gaussian(model, times, alpha):
    sample = getattr(particles, model)(40_000, alpha=alpha, K=K, t=times, L=math.inf, seed=17)
    last = sample.displacement()[-1] / math.sqrt(2.0 * K * times[-1] ** alpha)
    assert stats.kstest(last, "norm").pvalue > 1e-3
    m = sample.moments()
    positive = sample.t > 0
    assert np.all(np.abs(m.alpha2[positive]) <= N_SIGMA * m.alpha2_stderr[positive])
    z_msd = (m.msd - 2.0 * K * sample.t**alpha)[positive] / m.msd_stderr[positive]
    assert np.all(np.abs(z_msd) <= N_SIGMA)


# -- walls -----------------------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [0.5, 1.5])
@pytest.mark.parametrize("model,times", [("fbm", [0.5, 1.0]), ("fbm", [0.3, 0.7, 1.0]), ("sbm", [0.3, 0.7, 1.0])],
                         ids=["fbm_grid", "fbm_irregular", "sbm"])
def test_walls_give_the_neumann_heat_kernel(model, times, alpha):
    L, x0, K_wall = 1.0, 0.6, 1.0
    sample = getattr(particles, model)(100_000, alpha=alpha, K=K_wall, t=times, L=L, x0=x0, seed=18)
    assert np.all(np.abs(sample.x) <= L)
    grid = memdiff.Grid(40, L)
    theta = K_wall * np.asarray(times) ** alpha
    probs = [neumann_cell_probabilities(grid.edges, x0, th, L) for th in theta]
    assert chi2_p(sample, grid, probs) > 1e-3


def test_walls_band_start_against_fickian_pulse():
    """A band start |x0| < ell L, against exact.fickian_pulse (beta = 1: D_F = 1/2, so T = 2 theta / L^2,
    and the density is 2 C_d / L), cell-averaged by 8-point Gauss-Legendre."""
    L, ell, alpha, n = 2.0, 0.3, 1.5, 100_000
    x0 = np.random.default_rng(19).uniform(-ell * L, ell * L, n)
    times = np.array([0.5, 1.0])
    sample = particles.fbm(n, alpha=alpha, K=1.0, t=times, L=L, x0=x0, seed=19)
    grid = memdiff.Grid(40, L)
    nodes, weights = np.polynomial.legendre.leggauss(8)
    z = (grid.z[:, None] + 0.5 * grid.dz * nodes[None, :]).ravel() / L
    T = 2.0 * times**alpha / L**2
    density = 2.0 * fickian_pulse(z, T, beta=1.0, ell=ell) / L
    probs = 0.5 * grid.dz * (density.reshape(times.size, grid.n_cells, 8) @ weights)
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, rtol=1e-10)
    assert chi2_p(sample, grid, probs) > 1e-3


def test_walls_without_a_finite_L_are_the_free_line():
    free = particles.fbm(1000, alpha=1.5, K=50.0, t=GRID, L=math.inf, seed=3)
    assert np.abs(free.x).max() > 1.0 and free.L == math.inf


# -- times, seeds and the result ------------------------------------------------------------


@pytest.mark.parametrize("model,times", [("fbm", [0.0, 0.5, 0.5, 1.0, 1.5]), ("fbm", [0.0, 0.4, 0.4, 1.0]),
                                         ("sbm", [0.0, 0.4, 0.4, 1.0])], ids=["fbm_grid", "fbm_irregular", "sbm"])
def test_zero_and_repeated_times(model, times):
    x0 = np.linspace(-0.5, 0.5, 7)
    sample = getattr(particles, model)(7, alpha=0.8, K=K, t=times, L=1.0, x0=x0, seed=4)
    assert sample.x.shape == (len(times), 7)
    np.testing.assert_array_equal(sample.x[0], x0)
    np.testing.assert_array_equal(sample.x[1], sample.x[2])
    assert sample.model == model and sample.mobile is None and dict(sample.params) == {"alpha": 0.8, "K": K}
    with pytest.raises(TypeError):
        sample.params["K"] = 1.0
    with pytest.raises(ValueError):
        sample.x[0, 0] = 0.0


@pytest.mark.parametrize("model,times", [("fbm", GRID), ("fbm", IRREGULAR), ("sbm", IRREGULAR)],
                         ids=["fbm_grid", "fbm_irregular", "sbm"])
def test_seeds_reproduce(model, times):
    gen = getattr(particles, model)
    a = gen(501, alpha=1.3, K=K, t=times, seed=5)
    b = gen(501, alpha=1.3, K=K, t=times, seed=5)
    c = gen(501, alpha=1.3, K=K, t=times, seed=6)
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.array_equal(a.x[-1], c.x[-1])
    rng = np.random.default_rng(5)
    first = gen(501, alpha=1.3, K=K, t=times, seed=rng)
    second = gen(501, alpha=1.3, K=K, t=times, seed=rng)  # the Generator was advanced
    assert not np.array_equal(first.x[-1], second.x[-1])


def test_blocks_do_not_change_the_law(monkeypatch):
    """Small blocks (many FFT rows and products per sample) give the same covariance law."""
    monkeypatch.setattr(_costs, "GAUSSIAN_BLOCK_VALUES", 200)
    blocks, place = [], gaussian._place
    monkeypatch.setattr(gaussian, "_place", lambda x, lo, *rest: (blocks.append(lo), place(x, lo, *rest))[1])
    for times, pick in ((GRID, PICK_GRID), (IRREGULAR, PICK_IRREGULAR)):
        blocks.clear()
        sample = particles.fbm(20_001, alpha=1.5, K=K, t=times, L=math.inf, seed=20)
        assert len(blocks) > 100  # the small blocks were used (one block with the default budget)
        assert max_cov_z(sample, pick, fbm_cov, 1.5) <= N_SIGMA


@pytest.mark.parametrize("model,times", [("fbm", GRID), ("fbm", IRREGULAR), ("sbm", IRREGULAR)],
                         ids=["fbm_grid", "fbm_irregular", "sbm"])
def test_grains_are_independent(model, times):
    """Neighbouring grains (the real and imaginary parts of one Davies-Harte row; the columns of one
    block) are uncorrelated: their correlation at the last time and at the first is within 4/sqrt(n)."""
    sample = getattr(particles, model)(40_000, alpha=1.5, K=K, t=times, L=math.inf, seed=21)
    for row in (-1, 1):
        d = sample.displacement()[row]
        for lag in (1, 2):
            n = d.size - lag
            r = float(np.corrcoef(d[:-lag], d[lag:])[0, 1]) if lag > 1 else float(np.corrcoef(d[0::2], d[1::2])[0, 1])
            assert abs(r) <= N_SIGMA / math.sqrt(n if lag > 1 else d.size // 2), (row, lag, r)


def test_all_times_zero():
    sample = particles.fbm(3, alpha=1.5, K=K, t=[0.0, 0.0], x0=0.25, seed=1)
    np.testing.assert_array_equal(sample.x, 0.25)
    np.testing.assert_array_equal(particles.sbm(3, alpha=1.5, K=K, t=0.0, x0=0.25, seed=1).x, 0.25)


# -- the building blocks of Davies-Harte ----------------------------------------------------


@pytest.mark.parametrize("alpha", [0.02, 0.5, 1.0, 1.37, 1.98])
def test_fgn_autocovariance_against_mpmath(alpha):
    k = np.array([0, 1, 2, 7, 8, 9, 50, 1e3, 1e6, 1e9])
    got = gaussian._fgn_autocovariance(alpha, k)
    mpmath.mp.dps = 50
    a = mpmath.mpf(alpha)
    for ki, g in zip(k, got):
        q = mpmath.mpf(int(ki))
        ref = mpmath.mpf(1) if q == 0 else ((q + 1) ** a - 2 * q**a + (q - 1) ** a) / 2
        assert abs(g - ref) <= 1e-14 * abs(ref), (ki, g, ref)


@pytest.mark.parametrize("alpha", [0.02, 0.5, 1.0, 1.5, 1.98, 1.9999])
@pytest.mark.parametrize("N", [1, 2, 7, 1000, 4096])
def test_circulant_embedding_is_nonnegative(alpha, N):
    lam = gaussian._davies_harte_eigenvalues(alpha, N)
    assert lam.shape == (2 * N,) and np.all(lam >= 0.0)
    # its trace is 2N gamma(0): the eigenvalues carry the whole variance
    assert lam.sum() == pytest.approx(2 * N, rel=1e-9)


def test_fast_length():
    for n in [1, 2, 7, 11, 97, 1000, 4097, 1_000_003]:
        m = gaussian._fast_length(n)
        brute = next(k for k in range(n, 2 * n + 2) if _smooth(k))
        assert m == brute


def _smooth(k):
    for p in (2, 3, 5):
        while k % p == 0:
            k //= p
    return k == 1


# -- bad input and cost refusals ------------------------------------------------------------


@pytest.mark.parametrize("model", ["fbm", "sbm"])
@pytest.mark.parametrize("kwargs,name", [
    ({"alpha": 0.0}, "alpha"), ({"alpha": 2.0}, "alpha"), ({"alpha": math.nan}, "alpha"), ({"alpha": -0.5}, "alpha"),
    ({"K": 0.0}, "K"), ({"K": -1.0}, "K"), ({"K": math.inf}, "K"),
    ({"n_particles": 0}, "n_particles"),
    ({"t": [-0.1, 1.0]}, "t"), ({"t": [1.0, 0.5]}, "t"), ({"t": [0.0, math.nan]}, "t"),
    ({"L": 0.0}, "L"), ({"x0": 2.0}, "x0"), ({"seed": -1}, "seed"),
])
def test_bad_input_names_the_argument(model, kwargs, name):
    args = {"n_particles": 10, "alpha": 1.5, "K": K, "t": [0.5, 1.0], "L": 1.0} | kwargs
    n = args.pop("n_particles")
    with pytest.raises(ValueError, match=rf"^{name} must"):
        getattr(particles, model)(n, **args)


def test_too_many_irregular_times_are_refused():
    t = np.sort(np.random.default_rng(0).uniform(0.1, 1.0, particles.FBM_MAX_CHOLESKY_TIMES + 1))
    with pytest.raises(ValueError, match=r"5001 distinct positive times .* equally spaced"):
        particles.fbm(10, alpha=1.5, K=K, t=t)
    # the same number of equally spaced times is fine
    assert particles.fbm(2, alpha=1.5, K=K, t=np.arange(1, 5002) * 1e-3, L=math.inf, seed=1).x.shape == (5001, 2)


@pytest.mark.parametrize("model", ["fbm", "sbm"])
def test_absurd_samples_are_refused(model):
    gen = getattr(particles, model)
    with pytest.raises(ValueError, match=r"1000000 x 2001 = 2\S* values"):
        gen(10**6, alpha=1.5, K=K, t=np.linspace(0.0, 1.0, 2001))
    with pytest.raises(ValueError, match="overflows"):
        gen(10, alpha=1.5, K=1e300, t=1e10, L=math.inf)
    with pytest.raises(ValueError, match="rms displacement"):
        gen(10, alpha=1.0, K=1e13, t=1.0, L=1.0)


def test_cholesky_cost_is_refused():
    """4000 irregular times and 4e5 grains: 1.3e13 flops, ~40 min at the measured rate."""
    with pytest.raises(ValueError, match=r"Cholesky factor of 4000 times.*the limit is 10 min.*equally spaced"):
        particles.fbm(400_000, alpha=1.5, K=K, t=np.arange(1, 4001) ** 1.5, L=math.inf)


@pytest.mark.parametrize("model,rate", [("fbm", "DAVIES_HARTE_RATE"), ("sbm", "SBM_RATE")])
def test_slow_samples_warn_and_are_refused(model, rate, monkeypatch):
    gen = getattr(particles, model)
    monkeypatch.setattr(_costs, rate, 1.0)  # 100 grains x 16 times: minutes at one value per second
    with pytest.warns(RuntimeWarning, match="min"):
        gen(10, alpha=1.5, K=K, t=GRID, L=math.inf, seed=1)
    with pytest.raises(ValueError, match="the limit is 10 min"):
        gen(100, alpha=1.5, K=K, t=GRID, L=math.inf, seed=1)
