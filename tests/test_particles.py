"""Tagged-grain Monte Carlo against exact moments and exact fields.

Every statistical bound is derived from n and the sample itself: a 5-sigma z-test
for means (``|mean - exact| <= 5 std / sqrt(n)``), binomial 5-sigma for fractions, and
for histograms 3x the expected multinomial L1 error
``E||c_hat - c||_1 ~ sum_i sqrt(2 p_i (1 - p_i) / (pi n))``. Seeds are fixed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import memdiff
from memdiff import _loops, _numba, particles
from memdiff.analysis import msd_jeffreys
from memdiff.exact import (
    fractional_modes,
    fractional_pulse,
    two_species_modes,
    two_species_pulse,
)
from memdiff.particles import _costs, memory_flux

N_TERMS = 1000
MODES = np.arange(N_TERMS + 1, dtype=float)


# -- helpers ------------------------------------------------------------------------


def z_test(samples, exact, n_sigma=5.0):
    """Per row: |mean - exact| <= n_sigma * std / sqrt(n) (rows with one value are skipped)."""
    samples = np.atleast_2d(samples)
    for row, ex in zip(samples, np.broadcast_to(exact, samples.shape[:1])):
        if row.size < 2:
            continue
        bound = n_sigma * row.std(ddof=1) / math.sqrt(row.size)
        assert abs(row.mean() - ex) <= bound, (row.mean(), ex, bound)


def binomial_test(count, n, p, n_sigma=5.0):
    bound = n_sigma * np.sqrt(p * (1.0 - p) / n)
    assert np.all(np.abs(count / n - p) <= bound), (count / n, p, bound)


def series(coeffs, Z):
    """``a_0/2 + sum_n a_n cos(n pi Z)`` for coeffs (n_T, N+1)."""
    return coeffs[:, :1] / 2 + coeffs[:, 1:] @ np.cos(np.pi * np.outer(MODES[1:], Z))


def cell_average(coeffs, grid):
    """Exact cell averages of the cosine series: integrate each mode over each cell."""
    k = np.pi * MODES[1:]
    S = (np.sin(np.outer(k, grid.edges[1:])) - np.sin(np.outer(k, grid.edges[:-1]))) / (k[:, None] * grid.dz)
    return coeffs[:, :1] / 2 + coeffs[:, 1:] @ S


def expected_l1(cells, grid, n):
    """Expected multinomial L1 error of a histogram of n grains with cell values ``cells``."""
    P = np.clip(cells * grid.dz, 0.0, 1.0)
    return np.sqrt(2.0 * P * (1.0 - P) / (np.pi * n)).sum(axis=-1)


def l1(a, b, grid):
    return np.abs(a - b).sum(axis=-1) * grid.dz


def band_start(n, ell, rng):
    return rng.uniform(-ell, ell, n)


# -- reproducibility and the twins --------------------------------------------------


def _both(seed, **kw):
    t = np.array([0.0, 0.05, 0.2, 0.2, 1.0])
    a = particles.two_state(200, D=1.0, k=3.0, beta=0.5, t=t, seed=seed, **kw)
    b = particles.ctrw(200, alpha=0.6, D_alpha=1.0, t=t, seed=seed, tau=1e-3, **kw)
    return a, b


def test_same_seed_same_sample_and_different_seed_differs():
    for first, again, other in zip(_both(7), _both(7), _both(8)):
        np.testing.assert_array_equal(first.x, again.x)
        assert not np.array_equal(first.x[1:], other.x[1:])
    ts = _both(7)[0], _both(7)[0], _both(8)[0]
    np.testing.assert_array_equal(ts[0].mobile, ts[1].mobile)
    assert not np.array_equal(ts[0].mobile, ts[2].mobile)


def test_generator_seed_is_used_as_given():
    t = [0.0, 0.1, 1.0]
    for run in (lambda seed: particles.two_state(200, D=1.0, k=3.0, beta=0.5, t=t, seed=seed),
                lambda seed: particles.ctrw(200, alpha=0.6, D_alpha=1.0, t=t, seed=seed, tau=1e-3)):
        np.testing.assert_array_equal(run(11).x, run(np.random.default_rng(11)).x)
        # a Generator passed in is advanced, not copied: the next sample is a new one
        rng = np.random.default_rng(11)
        assert not np.array_equal(run(rng).x[1:], run(rng).x[1:])


def _fresh_state(size):
    """The resumable loops' state before the first grain: grain 0, no draw yet."""
    state = np.zeros(size)
    state[1] = -1.0
    return state


@pytest.mark.parametrize("L", [1.0, 0.3, math.inf])
def test_two_state_loop_matches_twin(L):
    n = 300
    rng = np.random.default_rng(3)
    t = np.array([0.0, 0.01, 0.3, 0.3, 1.0, 4.0])
    y0 = rng.uniform(-min(L, 1.0), min(L, 1.0), n)
    m0 = rng.random(n) < 0.4
    walls = math.isfinite(L)
    out = []
    for loops in (_numba, _loops):
        x, mob = np.empty((t.size, n)), np.empty((t.size, n), dtype=bool)
        assert loops.run_two_state(x, mob, y0, m0, t, 1.5, 4.0, 0.3, L if walls else 0.0, walls,
                                   np.random.default_rng(5), _fresh_state(7), 10**9) == _numba.OK
        out.append((x, mob))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(out[0][1], out[1][1])


@pytest.mark.parametrize("alpha, L", [(1.0, 1.0), (0.4, 0.5), (0.75, math.inf)])
def test_ctrw_loop_matches_twin(alpha, L):
    n = 300
    t = np.array([0.0, 0.01, 0.3, 0.3, 1.0])
    tau = (30 * math.gamma(1 + alpha)) ** (-1 / alpha)  # ~30 jumps by t = 1: a fast twin
    y0 = np.random.default_rng(4).uniform(-0.5, 0.5, n)
    walls = math.isfinite(L)
    out = []
    for loops in (_numba, _loops):
        x = np.empty((t.size, n))
        assert loops.run_ctrw(x, y0, t, alpha, tau, 0.3, L if walls else 0.0, walls,
                              np.random.default_rng(6), _fresh_state(5), 10**9) == _numba.OK
        out.append(x)
    np.testing.assert_allclose(out[0], out[1], rtol=0, atol=1e-12)


# -- structure ----------------------------------------------------------------------


def test_sample_fields_are_read_only_and_typed():
    a, b = _both(1, x0=0.1)
    assert a.model == "two_state" and b.model == "ctrw" and b.mobile is None
    assert a.n_particles == 200 and a.x.shape == (5, 200) and a.x0.shape == (200,)
    for arr in (a.t, a.x, a.x0, a.mobile, b.x):
        assert not arr.flags.writeable
    with pytest.raises(TypeError):
        a.params["D"] = 2.0
    assert dict(a.params) == {"D": 1.0, "k": 3.0, "beta": 0.5} and a.seed == 1
    assert b.params["tau"] == 1e-3 and b.params["jump_std"] == pytest.approx(math.sqrt(2.0 * 1e-3**0.6))


def test_time_zero_is_the_initial_state_and_scalar_t_is_allowed():
    x0 = np.linspace(-0.9, 0.9, 50)
    m0 = np.arange(50) % 3 == 0
    a = particles.two_state(50, D=1.0, k=1.0, beta=1.0, t=0.0, x0=x0, mobile0=m0, seed=0)
    assert a.t.shape == (1,)
    np.testing.assert_array_equal(a.x[0], x0)
    np.testing.assert_array_equal(a.mobile[0], m0)
    b = particles.ctrw(50, alpha=0.5, D_alpha=1.0, t=[0.0, 0.0], x0=x0, seed=0)
    np.testing.assert_array_equal(b.x, np.broadcast_to(x0, (2, 50)))


def test_default_tau_gives_a_thousand_expected_jumps():
    alpha, t_max = 0.7, 2.5
    s = particles.ctrw(10, alpha=alpha, D_alpha=2.0, t=[0.5, t_max], seed=0)
    tau = s.params["tau"]
    assert (t_max / tau) ** alpha / math.gamma(1 + alpha) == pytest.approx(1000.0, rel=1e-12)
    assert s.params["jump_std"] == pytest.approx(math.sqrt(2 * 2.0 * tau**alpha), rel=1e-12)


# -- walls ----------------------------------------------------------------------------


@pytest.mark.parametrize("L", [1.0, 0.25])
def test_walls_keep_every_grain_inside_and_conserve_the_count(L):
    n = 20_000
    t = np.array([0.0, 0.1, 1.0, 10.0])
    grid = memdiff.Grid(40, L)
    x0 = np.random.default_rng(2).uniform(-L, L, n)
    a = particles.two_state(n, D=1.0, k=2.0, beta=1.0, t=t, L=L, x0=x0, seed=3)
    b = particles.ctrw(n, alpha=0.5, D_alpha=1.0, t=t, L=L, x0=x0, seed=3, tau=1e-4)
    for s in (a, b):
        assert np.all(np.abs(s.x) <= L)
        np.testing.assert_allclose(grid.integrate(s.histogram(grid)), 1.0, rtol=0, atol=1e-12)
    parts = grid.integrate(a.histogram(grid, "mobile")) + grid.integrate(a.histogram(grid, "frozen"))
    np.testing.assert_allclose(parts, 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(grid.integrate(a.histogram(grid, "mobile")), a.mobile.mean(axis=1), rtol=1e-12)


def test_fold_is_the_mirror_image():
    L = 0.5
    y = np.array([0.0, 0.3, 0.5, 0.7, 1.5, 2.1, -0.7, -2.1, 1e6 + 0.2])
    # the images of x in [-L, L] are 4Lm + x and 4Lm + 2L - x
    x = np.array([_loops._fold(float(v), L, True) for v in y])
    np.testing.assert_allclose(x, [0.0, 0.3, 0.5, 0.3, -0.5, 0.1, -0.3, -0.1, 0.2], atol=1e-9)
    assert _loops._fold(3.7, L, False) == 3.7


# -- two_state: exact moments on the free line ----------------------------------------


def test_two_state_msd_on_the_free_line():
    D, k, beta, n = 1.3, 2.0, 0.5, 100_000
    t = np.array([0.01, 0.1, 0.5, 2.0, 10.0])
    s = particles.two_state(n, D=D, k=k, beta=beta, t=t, L=math.inf, seed=21)
    d2 = s.displacement() ** 2
    z_test(d2, 2.0 * D * beta / (1.0 + beta) * t)  # all grains: 2 D_F t
    mobile_exact = msd_jeffreys(t, D=D, k=k, beta=beta)
    for j in range(t.size):
        z_test(d2[j][s.mobile[j]], mobile_exact[j])
    np.testing.assert_allclose(s.msd(), d2.mean(axis=1), rtol=1e-12)
    np.testing.assert_allclose(s.msd("mobile"), [r[m].mean() for r, m in zip(d2, s.mobile)], rtol=1e-12)


def test_two_state_mobile_fraction():
    k, beta, n = 5.0, 1.0 / 3.0, 100_000
    p = beta / (1.0 + beta)
    t = np.array([0.0, 0.02, 0.1, 0.3, 1.0])
    eq = particles.two_state(n, D=1.0, k=k, beta=beta, t=t, seed=31)
    binomial_test(eq.mobile.sum(axis=1), n, p)
    start = particles.two_state(n, D=1.0, k=k, beta=beta, t=t, seed=32, mobile0=True)
    binomial_test(start.mobile.sum(axis=1), n, p + (1.0 - p) * np.exp(-k * (1.0 + beta) * t))
    # at t = 0 no grain is frozen: its MSD is NaN, the mobile one 0
    assert np.isnan(start.msd("frozen")[0]) and start.msd("mobile")[0] == 0.0


# -- ctrw: exact moments on the free line at any tau ----------------------------------


@pytest.mark.parametrize("alpha", [1.0 / 3.0, 2.0 / 3.0, 1.0])
def test_ctrw_moments_on_the_free_line(alpha):
    D_alpha, n = 0.7, 100_000
    t = np.array([0.001, 0.01, 0.1, 1.0])
    tau = (20 * math.gamma(1 + alpha)) ** (-1 / alpha)  # coarse: E N(1) = 20, E N(0.001) << 1
    s = particles.ctrw(n, alpha=alpha, D_alpha=D_alpha, t=t, L=math.inf, seed=41, tau=tau)
    d = s.displacement()
    z_test(d**2, 2.0 * D_alpha * t**alpha / math.gamma(1 + alpha))
    mean_n = (t / tau) ** alpha / math.gamma(1 + alpha)
    mean_n2 = 2.0 * (t / tau) ** (2 * alpha) / math.gamma(1 + 2 * alpha) + mean_n
    z_test(d**4, 3.0 * s.params["jump_std"] ** 4 * mean_n2)


# -- histograms against exact fields on the tumbler -----------------------------------


def test_two_state_histograms_match_two_species_pulse():
    Da, beta, ell, n = 0.05, 1.0 / 9.0, 0.2, 100_000
    T = np.array([0.01, 0.05, 0.1])
    grid = memdiff.Grid(50)  # dz = 0.04: the band edges +-ell are cell faces
    rng = np.random.default_rng(51)
    s = particles.two_state(n, D=1.0, k=1.0 / Da, beta=beta, t=T, x0=band_start(n, ell, rng), seed=52)
    # the cosine coefficients of two_species_pulse, integrated exactly over each cell
    band = np.sinc(MODES * ell)
    p = beta / (1.0 + beta)
    a, b = two_species_modes((np.pi * MODES)[None, :] ** 2, T[:, None], p * band, (1 - p) * band, beta=beta, Da=Da)
    exact = two_species_pulse(grid.z, T, beta=beta, Da=Da, ell=ell, n_terms=N_TERMS)
    np.testing.assert_allclose(series(a, grid.z), exact.cd, atol=1e-12)
    np.testing.assert_allclose(series(b, grid.z), exact.cnd, atol=1e-12)
    cells = {"mobile": cell_average(a, grid), "frozen": cell_average(b, grid)}
    cells["all"] = cells["mobile"] + cells["frozen"]
    for species, c in cells.items():
        err = l1(s.histogram(grid, species), c, grid)
        assert np.all(err <= 3.0 * expected_l1(c, grid, n)), (species, err, expected_l1(c, grid, n))


@pytest.mark.parametrize("alpha", [0.5, 2.0 / 3.0])
def test_ctrw_histogram_matches_fractional_pulse(alpha):
    D_alpha, ell, n = 1.0, 0.2, 100_000
    T = np.array([0.02, 0.1])
    grid = memdiff.Grid(50)
    tau = T.max() * (400 * math.gamma(1 + alpha)) ** (-1 / alpha)  # E N(T) = 400 jumps of std ~0.03
    rng = np.random.default_rng(61)
    s = particles.ctrw(n, alpha=alpha, D_alpha=D_alpha, t=T, x0=band_start(n, ell, rng), seed=62, tau=tau)
    band = np.sinc(MODES * ell)
    limit = band * fractional_modes((np.pi * MODES)[None, :] ** 2, T[:, None], alpha=alpha, D_alpha=D_alpha)
    np.testing.assert_allclose(series(limit, grid.z),
                               fractional_pulse(grid.z, T, alpha=alpha, ell=ell, D_alpha=D_alpha), atol=1e-12)
    c = cell_average(limit, grid)
    expected = expected_l1(c, grid, n)
    # The walk at this tau is not the fractional limit, but it is known exactly: in
    # Fourier-Laplace space c(kappa, s) = s^(alpha-1) / (s^alpha + (1 - e^{-sigma^2 kappa^2/2}) / tau^alpha),
    # so each mode relaxes as E_alpha(-lambda t^alpha) with lambda = (1 - e^{-sigma^2 kappa^2/2}) / tau^alpha
    # instead of D_alpha kappa^2 (a relative change ~ sigma^2 kappa^2 / 4). Checking that this
    # bias is a third of the sampling error at most makes the 3x bound a test of the sampler.
    sigma = s.params["jump_std"]
    rate = -np.expm1(-0.5 * sigma**2 * (np.pi * MODES) ** 2) / (tau**alpha * D_alpha)
    walk = band * fractional_modes(rate[None, :], T[:, None], alpha=alpha, D_alpha=D_alpha)
    bias = l1(cell_average(walk, grid), c, grid)
    assert np.all(bias <= expected / 3.0), (bias, expected)
    err = l1(s.histogram(grid), c, grid)
    assert np.all(err <= 3.0 * expected), (err, expected)


# -- bad input ------------------------------------------------------------------------

GOOD_TWO = {"D": 1.0, "k": 1.0, "beta": 1.0, "t": [0.0, 1.0]}
GOOD_CTRW = {"alpha": 0.5, "D_alpha": 1.0, "t": [0.0, 1.0]}


@pytest.mark.parametrize(
    "model, n, bad, exc, name",
    [
        ("two_state", 0, {}, ValueError, "n_particles"),
        ("two_state", 2.5, {}, TypeError, "n_particles"),
        ("ctrw", True, {}, TypeError, "n_particles"),
        ("two_state", 4, {"D": 0.0}, ValueError, "D"),
        ("two_state", 4, {"k": -1.0}, ValueError, "k"),
        ("two_state", 4, {"beta": math.nan}, ValueError, "beta"),
        ("two_state", 4, {"D": "1"}, TypeError, "D"),
        ("two_state", 4, {"t": [1.0, 0.5]}, ValueError, "t"),
        ("two_state", 4, {"t": [-0.1, 1.0]}, ValueError, "t"),
        ("ctrw", 4, {"t": [[0.1]]}, ValueError, "t"),
        ("ctrw", 4, {"t": [0.1, math.inf]}, ValueError, "t"),
        ("ctrw", 4, {"t": []}, ValueError, "t"),
        ("two_state", 4, {"L": 0.0}, ValueError, "L"),
        ("ctrw", 4, {"L": -math.inf}, ValueError, "L"),
        ("two_state", 4, {"x0": 1.5}, ValueError, "x0"),
        ("ctrw", 4, {"x0": [0.0, 0.1, 0.2]}, ValueError, "x0"),
        ("ctrw", 4, {"x0": [0.0, 0.1, 0.2, -1.01]}, ValueError, "x0"),
        ("two_state", 4, {"mobile0": [True, False]}, ValueError, "mobile0"),
        ("two_state", 4, {"mobile0": 1}, TypeError, "mobile0"),
        ("two_state", 4, {"seed": -1}, ValueError, "seed"),
        ("ctrw", 4, {"seed": 1.5}, TypeError, "seed"),
        ("ctrw", 4, {"alpha": 0.0}, ValueError, "alpha"),
        ("ctrw", 4, {"alpha": 1.2}, ValueError, "alpha"),
        ("ctrw", 4, {"D_alpha": 0.0}, ValueError, "D_alpha"),
        ("ctrw", 4, {"tau": 0.0}, ValueError, "tau"),
    ],
)
def test_bad_input_names_the_argument(model, n, bad, exc, name):
    fn, kw = (particles.two_state, GOOD_TWO) if model == "two_state" else (particles.ctrw, GOOD_CTRW)
    with pytest.raises(exc, match=rf"^{name} must"):
        fn(n, **{**kw, **bad})


def test_bad_histogram_and_species_requests():
    a, b = _both(1)
    with pytest.raises(ValueError, match="^species must"):
        a.msd("bed")
    with pytest.raises(ValueError, match="species='mobile' needs a two-state sample"):
        b.msd("mobile")
    with pytest.raises(ValueError, match="^grid must span"):
        a.histogram(memdiff.Grid(10, L=2.0))
    with pytest.raises(TypeError, match="^grid must be"):
        a.histogram(10)
    free = particles.ctrw(5, alpha=0.5, D_alpha=1.0, t=[1.0], L=math.inf, seed=0)
    with pytest.raises(ValueError, match="^grid must span"):
        free.histogram(memdiff.Grid(10))


# -- the non-Gaussian parameter: the two observers ------------------------------------


def test_two_state_alpha2_of_each_observer_matches_closed_forms():
    """alpha_2 of all grains, of the flowing-layer grains and of the bed grains (free line,
    equilibrium start) against memdiff.analysis.alpha2_two_state, 5 reported stderr; the MSD of
    all grains is Fickian while its alpha_2 is far from 0 (the tracker's and the imager's views)."""
    from memdiff import analysis as A

    k, beta, n = 0.9, 1.0 / 9.0, 200_000
    t = np.array([0.3, 1.0, 3.0, 10.0])  # a t = 0.3 .. 10
    s = particles.two_state(n, D=1.0, k=k, beta=beta, t=t, L=math.inf, seed=61)
    for species in ("all", "mobile", "frozen"):
        m = s.moments(species)
        exact = A.alpha2_two_state(t, k=k, beta=beta, species=species)
        assert np.all(np.abs(m.alpha2 - exact) <= 5 * m.alpha2_stderr), (species, m.alpha2, exact, m.alpha2_stderr)
        msd = A.msd_two_state(t, D=1.0, k=k, beta=beta, species=species)
        assert np.all(np.abs(m.msd - msd) <= 5 * m.msd_stderr)
    allm = s.moments("all")
    assert np.all(allm.alpha2 - 5 * allm.alpha2_stderr > 0.5)  # clearly non-Gaussian ...
    np.testing.assert_allclose(A.msd_two_state(t, D=1.0, k=k, beta=beta), 2 * beta / (1 + beta) * t)  # ... yet Fickian


@pytest.mark.parametrize("alpha", [1.0 / 3.0, 2.0 / 3.0])
def test_ctrw_alpha2_matches_closed_form(alpha):
    from memdiff import analysis as A

    n, tau = 200_000, 1e-4
    t = np.array([0.01, 0.1, 1.0])
    s = particles.ctrw(n, alpha=alpha, D_alpha=1.0, t=t, L=math.inf, seed=71, tau=tau)
    m = s.moments()
    exact = A.alpha2_ctrw(t, alpha=alpha, tau=tau)
    assert np.all(np.abs(m.alpha2 - exact) <= 5 * m.alpha2_stderr), (m.alpha2, exact, m.alpha2_stderr)
    # with few jumps the walk is measurably more non-Gaussian than fractional diffusion (excess 1/N)
    assert m.alpha2[0] - 5 * m.alpha2_stderr[0] > A.alpha2_fractional(alpha)


# -- work that cannot finish is not started (issue 13, item 7) ------------------------


@pytest.mark.parametrize("call,match", [
    # 100 grains x 1e9 switches: ~1 h; in the exchange limit the answer is Fickian with D_F
    (lambda: particles.two_state(100, D=1.0, k=1e9, beta=1.0, t=[1.0]),
     r"^two_state: about 1e\+11 events \(100 grains x \(1e\+09 expected switches \+ 1 output times\)\), ~56 min at the "
     r"measured 3e\+07 events/s; the limit is 2e\+10 events\. With k max\(t\) = 1e\+09 the grains are deep in the "
     r"exchange limit: .*D_F = D beta/\(1\+beta\) = 0\.5 .*kernels\.Fickian\(0\.5\)"),
    (lambda: particles.two_state(100, D=1.0, k=1e300, beta=1.0, t=[1.0]), r"^two_state: about 1e\+302 events"),
    (lambda: particles.two_state(10, D=1.0, k=1.0, beta=1.0, t=[1e300]), r"^two_state: about 1e\+301 events"),
    # tau = 1e-300: (1/tau)^alpha = 1e150 jumps per grain; tau=None gives 1000
    (lambda: particles.ctrw(100, alpha=0.5, D_alpha=1.0, t=[1.0], tau=1e-300),
     r"^ctrw: about 1\.13e\+152 events \(100 grains x \(1\.13e\+150 expected jumps \+ 1 output times\)\).*the limit is "
     r"2\.5e\+09 events\. A coarser tau gives the same MSD exactly .*tau=None chooses 1000 jumps by max\(t\) \(tau = 1\.27e-06\)"),
    (lambda: particles.ctrw(100, alpha=0.5, D_alpha=1.0, t=[1e300], tau=1.0), r"^ctrw: about 1\.13e\+152 events"),
    (lambda: particles.ctrw(1000, alpha=1.0, D_alpha=1.0, t=np.linspace(0.0, 1.0, 10**7), tau=1.0),
     r"^ctrw: about 1e\+10 events .*Use fewer grains or fewer output times"),
    # with walls, an interval over which the grains spread by more than 1e6 L
    (lambda: particles.two_state(10, D=1e300, k=1.0, beta=1.0, t=[1.0]),
     r"^two_state: the rms displacement over the longest output interval \(1\) is 1\.41e\+150, more than 1e\+06 L"),
    (lambda: particles.ctrw(10, alpha=0.5, D_alpha=1e20, t=[1.0]), r"^ctrw: the rms displacement .* more than 1e\+06 L"),
    (lambda: particles.ctrw(10, alpha=0.5, D_alpha=1e-300, t=[1.0], tau=1e-300), r"^jump_std = sqrt\(2 D_alpha tau\^alpha\) = 0\.0"),
])
def test_work_that_cannot_finish_is_refused_before_it_starts(call, match):
    """The expected events (switches or jumps, plus one per grain and output time) are estimated
    before the loop, n (2 k beta/(1+beta) max(t) + 1 + n_t) and n ((max(t)/tau)^alpha/Gamma(1+alpha)
    + 1 + n_t), and refused above 2e10 (two_state, ~11 min at 3e7/s) and 2.5e9 (ctrw, ~10 min at
    4e6/s) with the estimate and the faster way to the answer. Before, these ran for hours (or
    forever: 1e302 events) and could not be interrupted."""
    import time

    start = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        call()
    assert time.perf_counter() - start < 2.0


def test_free_line_takes_any_spread():
    """Without walls there is no folding and no spread limit: D = 1e300 gives finite positions
    of the right size (sqrt(2 D t) = 1.4e150)."""
    s = particles.two_state(2000, D=1e300, k=1.0, beta=1.0, t=[1.0], L=math.inf, seed=1, mobile0=True)
    assert np.all(np.isfinite(s.x)) and 1e149 < np.abs(s.x).max() < 1e152


def test_work_in_the_middle_band_warns(monkeypatch):
    monkeypatch.setattr(_costs, "TWO_STATE_WARN_EVENTS", 1e4)  # the budgets are read in _costs
    monkeypatch.setattr(_costs, "CTRW_WARN_EVENTS", 1e4)
    with pytest.warns(RuntimeWarning, match=r"^two_state: about 1\.02e\+04 events \(100 grains x \(101 expected switches.*a smaller k"):
        particles.two_state(100, D=1.0, k=100.0, beta=1.0, t=[1.0], seed=0)
    with pytest.warns(RuntimeWarning, match=r"^ctrw: about .* events .*tau=None chooses 1000 jumps") as rec:
        particles.ctrw(100, alpha=0.5, D_alpha=1.0, t=[1.0], tau=1e-6, seed=0)
    assert rec[0].filename == __file__


@pytest.mark.parametrize("L", [1.0, 0.3, math.inf])
def test_loops_return_every_budget_events_and_the_result_does_not_depend_on_it(L, monkeypatch):
    """The compiled loops pause after a budget of events and resume from their state: with a
    budget of 7 events (thousands of calls, pausing inside switch/jump runs and between output
    times) the sample is bit-identical to the one-call sample with the same seed; and the twins,
    paused every 5 events, reproduce the compiled loops."""
    t = np.array([0.0, 0.05, 0.3, 0.3, 1.0, 4.0])
    kw = dict(t=t, L=L, seed=11)
    ref_two = particles.two_state(300, D=1.5, k=4.0, beta=0.3, **kw)
    ref_ctrw = particles.ctrw(300, alpha=0.6, D_alpha=0.8, tau=1e-3, **kw)
    calls = []
    real = memory_flux._run_resumable

    def counting(loops, loop, size, budget, name):
        calls.append(name)
        return real(loops, lambda state, b: (calls.append(name), loop(state, b))[1], size, budget, name)

    monkeypatch.setattr(_costs, "TWO_STATE_CHUNK_EVENTS", 7)
    monkeypatch.setattr(_costs, "CTRW_CHUNK_EVENTS", 7)
    monkeypatch.setattr(memory_flux, "_run_resumable", counting)  # where two_state and ctrw look it up
    two = particles.two_state(300, D=1.5, k=4.0, beta=0.3, **kw)
    ctrw = particles.ctrw(300, alpha=0.6, D_alpha=0.8, tau=1e-3, **kw)
    assert len(calls) > 2000  # it really paused, many times
    assert calls.count("two_state") > 400 and calls.count("ctrw") > 1000  # both loops did
    np.testing.assert_array_equal(two.x, ref_two.x)
    np.testing.assert_array_equal(two.mobile, ref_two.mobile)
    np.testing.assert_array_equal(ctrw.x, ref_ctrw.x)

    walls = math.isfinite(L)
    rng_state = lambda seed: np.random.default_rng(seed)
    y0 = np.zeros(50)
    m0 = np.arange(50) % 3 == 0
    for loops, budget in ((_numba, 10**9), (_loops, 5)):
        x, mob = np.empty((t.size, 50)), np.empty((t.size, 50), dtype=bool)
        state, rng = _fresh_state(7), rng_state(5)
        while loops.run_two_state(x, mob, y0, m0, t, 1.5, 4.0, 0.3, L if walls else 0.0, walls, rng, state, budget) != _numba.OK:
            pass
        xc = np.empty((t.size, 50))
        state, rng = _fresh_state(5), rng_state(6)
        while loops.run_ctrw(xc, y0, t, 0.6, 1e-3, 0.3, L if walls else 0.0, walls, rng, state, budget) != _numba.OK:
            pass
        if loops is _numba:
            first = (x, mob, xc)
    np.testing.assert_allclose(x, first[0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(mob, first[1])
    np.testing.assert_allclose(xc, first[2], rtol=0, atol=1e-12)


def test_ctrl_c_stops_a_long_sample():
    """Ctrl-C during a long sample (10 grains x 5e8 switches, ~3 min) raises KeyboardInterrupt
    within about a second (one budget of events): the loop returns to Python between budgets.
    Before, the compiled loop ran every grain to the end before Python could see the signal."""
    import re
    import signal
    import subprocess
    import sys
    import time

    script = (
        "import sys, time, warnings\n"
        "warnings.simplefilter('ignore')\n"
        "from memdiff import particles\n"
        "particles.two_state(10, D=1.0, k=1.0, beta=1.0, t=[1.0], seed=0)\n"
        "print('start', flush=True)\n"
        "t0 = time.perf_counter()\n"
        "try:\n"
        "    particles.two_state(10, D=1.0, k=5e8, beta=1.0, t=[1.0], seed=0)\n"
        "except KeyboardInterrupt:\n"
        "    print(f'interrupted after {time.perf_counter() - t0:.2f} s', flush=True)\n"
        "    sys.exit(3)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "start"
        time.sleep(1.0)
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        waited = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 3, err
    assert re.search(r"interrupted after [0-9.]+ s", out), out
    assert waited < 5.0, waited


def test_the_numpy_backend_draws_the_same_grains():
    """particles go through the same backend argument as the solver: the NumPy twin of each loop
    gives the compiled sample draw for draw (bit for bit: the same arithmetic in the same order)."""
    t = [0.0, 0.2, 1.0]
    for run in (lambda b: particles.two_state(50, D=1.0, k=3.0, beta=0.5, t=t, seed=4, backend=b),
                lambda b: particles.ctrw(50, alpha=0.6, D_alpha=1.0, t=t, seed=4, tau=0.05, backend=b)):
        fast, slow = run("numba"), run("numpy")
        np.testing.assert_allclose(fast.x, slow.x, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r"^backend must be one of 'numba', 'numpy', got 'gpu'"):
        particles.ctrw(5, alpha=0.6, D_alpha=1.0, t=t, backend="gpu")
