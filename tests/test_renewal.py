"""Mobile-immobile renewal grains (particles.renewal) against the exact per-mode reference
(exact.renewal_modes), DESIGN.md §6.

Bounds: a chi-square test of each histogram (grain counts per cell against the exact cell
probabilities, obtained by integrating the cosine series over each cell; cells expected to hold
fewer than 5 grains are pooled), p > 1e-3 with fixed seeds; second moments within 3 standard
errors estimated from the sample (~130 such comparisons: ~0.35 expected beyond 3 sigma by chance
over the file, none at these seeds); species fractions binomial within 4 sigma (~60 comparisons);
exact identities to rounding.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from scipy import stats

import memdiff
from memdiff import particles, residence
from memdiff.exact import renewal_modes, two_species_modes
from memdiff.params import TumblerParameters
from memdiff.particles import _common, _costs

N_MODES = 200  # the cell probabilities to ~1e-8 (1e-7 with 100 modes)
P_MIN = 1e-3
#: (case) -> (smallest chi-square p-value, largest |z|) of the comparisons with the reference, for the record
RESULTS: dict = {}


# -- helpers ------------------------------------------------------------------------


def chi2_pvalue(counts, probs, min_expected=5.0):
    """Pearson chi-square of multinomial ``counts`` against ``probs`` (summing to 1); the categories
    expected to hold fewer than ``min_expected`` are pooled into one."""
    counts, probs = np.asarray(counts, float), np.asarray(probs, float)
    n = counts.sum()
    expected = n * probs
    small = expected < min_expected
    if small.any():
        counts = np.append(counts[~small], counts[small].sum())
        expected = np.append(expected[~small], expected[small].sum())
        if expected[-1] == 0.0:
            assert counts[-1] == 0, "grains where the exact probability is 0"
            counts, expected = counts[:-1], expected[:-1]
    stat = ((counts - expected) ** 2 / expected).sum()
    return stats.chi2.sf(stat, counts.size - 1)


def cell_probabilities(coeffs, grid):
    """Probability per cell of the density (1/2L)[a_0 + 2 sum_m a_m cos(m pi x/L)], coeffs (n_t, M+1)."""
    L, m = grid.L, np.arange(1, coeffs.shape[1])
    w = m * np.pi / L
    S = (np.sin(np.outer(w, grid.edges[1:])) - np.sin(np.outer(w, grid.edges[:-1]))) / w[:, None]
    return (coeffs[:, :1] * grid.dz + 2.0 * coeffs[:, 1:] @ S) / (2.0 * L)


def stuck_fraction(bed, mean_f, t, breaks=()):
    """Bed grains at equilibrium that have not left by t: (tau_b - int_0^t Phi_b)/(tau_f + tau_b),
    by Gauss-Legendre quadrature of the law's survival function (independent of any Laplace
    transform) on pieces split at the law's jumps ``breaks``, in u = v^2 on the first piece (a
    survival 1 - c t^gamma near 0)."""
    x, w = np.polynomial.legendre.leggauss(200)
    out = []
    for tj in np.atleast_1d(t):
        edges = np.unique(np.concatenate([[0.0, tj], [b for b in breaks if 0.0 < b < tj]]))
        total = 0.0
        for lo, hi in zip(edges[:-1], edges[1:]):
            if lo == 0.0:  # u = v^2
                v = 0.5 * math.sqrt(hi) * (x + 1.0)
                total += 0.5 * math.sqrt(hi) * np.sum(w * 2.0 * v * bed.survival(v**2))
            else:
                u = lo + 0.5 * (hi - lo) * (x + 1.0)
                total += 0.5 * (hi - lo) * np.sum(w * bed.survival(u))
        out.append((bed.mean - total) / (mean_f + bed.mean))
    return np.array(out)


def z_scores(samples, exact):
    """Per row (output time): (mean - exact) / standard error; a row without spread (no grain of
    the species yet) must match to 1e-8, else its score is inf."""
    samples = np.atleast_2d(samples)
    se = samples.std(axis=1, ddof=1) / np.sqrt(samples.shape[1])
    diff = samples.mean(axis=1) - exact
    spread = se > 0
    return np.where(spread, diff / np.where(spread, se, 1.0), np.where(np.abs(diff) <= 1e-8, 0.0, np.inf))


class Reference:
    """renewal_modes at the cosine modes of [-L, L] (the band's cell probabilities) and at three
    small mu (the free-line second moments E[x^2; species] = -2 d/dmu amplitude at 0, by a one-sided
    second-order difference), in one inversion; RuntimeWarnings of the inversion (a series that did
    not settle to 1e-12) are recorded, and their relative change must stay below 1e-8."""

    def __init__(self, bed, D, k, L, ell, t, start, flowing=None, breaks=()):
        m = np.arange(N_MODES + 1)
        h = 1e-4 / (D * float(np.max(t)))
        mu = np.concatenate([[h, 2.0 * h], (m * np.pi / L) ** 2])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            mob, frozen = renewal_modes(mu, t, D=D, k=k, bed=bed, start=start, flowing=flowing)
        for w in caught:
            change = float(re.search(r"relative change between the last two sums ([0-9.e+-]+)\)", str(w.message)).group(1))
            assert change < 1e-8, str(w.message)
        slope = lambda a: (-3.0 * a[:, 2] + 4.0 * a[:, 0] - a[:, 1]) / (2.0 * h)
        self.second = {"mobile": -2.0 * slope(mob), "frozen": -2.0 * slope(frozen), "all": -2.0 * slope(mob + frozen)}
        self.fraction = {"mobile": mob[:, 2], "frozen": frozen[:, 2]}
        mob, frozen = mob[:, 2:], frozen[:, 2:]
        self.grid = grid = memdiff.Grid(50, L)
        band = np.sinc(m * ell / L)
        mean_f = 1.0 / k if flowing is None else flowing.mean
        stuck = np.zeros(len(t)) if start == "mobile" else stuck_fraction(bed, mean_f, t, breaks)
        # The grains that never left the bed keep the band's profile: their part of b does not decay
        # with mu, so it is taken out of the series and its cell probabilities are added exactly.
        assert np.all(np.abs(frozen[:, -1] - stuck) < 1e-3), (frozen[:, -1], stuck)
        inside = np.clip((np.minimum(grid.edges[1:], ell) - np.maximum(grid.edges[:-1], -ell)) / (2 * ell), 0, None)
        self.cells = {"mobile": cell_probabilities(mob * band, grid),
                      "frozen": cell_probabilities((frozen - stuck[:, None]) * band, grid) + stuck[:, None] * inside}
        self.cells["all"] = self.cells["mobile"] + self.cells["frozen"]


def check_against_reference(ref, walls, free, m0, label):
    """``walls``: grains from the band on the tumbler at t = 0 and the reference's times: at 0 the
    band; then chi-square of the histograms per species and time; and the mobile fraction at every
    time, m0 at 0 (binomial, 4 sigma). ``free``: grains from a point on the free line at the
    reference's times: E[x^2; species] for mobile, bed and all grains (3 sigma). Returns the
    smallest p-value, the largest |z| of the moments and of the fractions."""
    n, grid = walls.n_particles, ref.grid
    np.testing.assert_allclose(ref.cells["all"].sum(axis=1), 1.0, atol=1e-9)  # mass conserved
    assert walls.t[0] == 0.0 and np.array_equal(walls.x[0], walls.x0)
    pvalues, zmax = [], 0.0
    for j in range(1, walls.t.size):
        for sp in ("mobile", "frozen", "all"):
            counts = np.rint(walls.histogram(grid, sp)[j] * n * grid.dz)
            probs = ref.cells[sp][j - 1]
            if sp != "all":  # the other species pooled into one category
                counts, probs = np.append(counts, n - counts.sum()), np.append(probs, 1.0 - probs.sum())
            pvalues.append(chi2_pvalue(counts, probs))
            assert pvalues[-1] > P_MIN, (label, sp, walls.t[j], pvalues[-1])
    fraction = np.concatenate([[m0], ref.fraction["mobile"]])
    spread = np.sqrt(fraction * (1.0 - fraction) / n)
    zf = (walls.mobile.mean(axis=1) - fraction) / np.where(spread > 0, spread, 1.0)
    assert np.all(np.abs(zf) < 4.0), (label, "mobile fraction", zf)
    d2 = free.displacement() ** 2
    zmax = 0.0
    for sp, mask in (("mobile", free.mobile), ("frozen", ~free.mobile), ("all", np.ones_like(free.mobile))):
        z = z_scores(np.where(mask, d2, 0.0), ref.second[sp])  # E[x^2; species]: no division by a random count
        assert np.all(np.abs(z) < 3.0), (label, sp, z)
        zmax = max(zmax, float(np.max(np.abs(z))))
    return min(pvalues), zmax, float(np.max(np.abs(zf)))


# -- the bed laws -------------------------------------------------------------------

KM05 = TumblerParameters.khan_morris_2005()

#: 12 measured-like times (a Gamma(2) law of mean 0.7); the output times 0.4 and 0.8 are >= 0.03
#: from every atom, where the reference's Fourier series converges fast
EMPIRICAL_SAMPLES = np.random.default_rng(2024).gamma(2.0, 0.35, 12)

# name -> (bed law, its jumps, D, k, L, band half-width, output times): dimensionless, except the
# drum's own law (SI: s, m; the paper's D and k for Khan & Morris 2005, a 4 mm slice of the drum).
# The laws with atoms or bounded support are inverted on the Bromwich line: one octave of times
# each (one group of the series), away from the times where the modes are not smooth. The drum's
# times stay below its bed times' singular edge 0.806 s, where ~1000 nodes suffice: its transform
# costs ~1-2 ms per node (t = 1, 2 s needs 6000 nodes, 10-20 s).
LAWS = {
    "exponential": (lambda: residence.Exponential(0.7), (), 0.1, 2.0, 1.0, 0.2, [0.3, 1.5]),
    "gamma": (lambda: residence.Gamma(0.5, 0.7), (), 0.1, 2.0, 1.0, 0.2, [0.3, 1.5]),
    "deterministic": (lambda: residence.Deterministic(0.7), (0.7,), 0.1, 2.0, 1.0, 0.2, [0.5, 1.0]),
    "tumbler": (lambda: residence.TumblerBed.from_parameters(KM05), (), KM05.D, KM05.k, 0.002, 0.0004, [0.3, 0.6]),
    "empirical": (lambda: residence.Empirical(EMPIRICAL_SAMPLES), EMPIRICAL_SAMPLES, 0.1, 2.0, 1.0, 0.2, [0.4, 0.8]),
    "tempered": (lambda: residence.TemperedPowerLaw(0.6, 0.2, 5.0), (), 0.1, 2.0, 1.0, 0.2, [0.3, 1.5]),
    "mittag_leffler": (lambda: residence.MittagLeffler(0.6, 0.5), (), 0.1, 2.0, 1.0, 0.2, [0.3, 1.5]),
}
CASES = [(name, start) for name in LAWS for start in ("equilibrium", "mobile") if name != "mittag_leffler" or start == "mobile"]


# -- every bed law, both starts: histograms on the tumbler, moments on the free line --------


@pytest.mark.parametrize("name, start", CASES)
def test_grains_match_renewal_modes(name, start):
    """1e5 grains from a band on the tumbler: chi-square of the mobile, bed and all-grain histograms
    at each time, and the mobile fraction; 2e4 grains from a point on the free line: E[x^2; species]
    within 3 standard errors; from equilibrium the all-grain reference is 2 D_F t with
    D_F = D/(1 + k tau_b) (1e-6), for every finite-mean law."""
    make, breaks, D, k, L, ell, t = LAWS[name]
    bed = make()
    t = np.array(t)
    n = 100_000
    x0 = np.random.default_rng(1).uniform(-ell, ell, n)
    walls = particles.renewal(n, D=D, k=k, bed=bed, t=np.append(0.0, t), L=L, x0=x0, start=start, seed=2)
    free = particles.renewal(20_000, D=D, k=k, bed=bed, t=t, L=math.inf, start=start, seed=3)
    ref = Reference(bed, D, k, L, ell, t, start, breaks=breaks)
    m0 = 1.0 if start == "mobile" else 1.0 / (1.0 + k * bed.mean)
    RESULTS[(name, start)] = check_against_reference(ref, walls, free, m0, (name, start))
    if start == "equilibrium":  # the grains' all-grain MSD is compared with this, 3 sigma, above
        np.testing.assert_allclose(ref.second["all"], 2.0 * D / (1.0 + k * bed.mean) * t, rtol=1e-6)


# -- exponential bed = two_state ------------------------------------------------------


def test_exponential_bed_is_the_two_state_model():
    D, k, beta = 0.8, 3.0, 0.4
    bed = residence.Exponential(1.0 / (k * beta))
    t = np.array([0.0, 0.2, 1.0, 3.0])
    mu = np.array([0.0, 1.0, 10.0, 100.0])
    for start, m0 in (("equilibrium", beta / (1 + beta)), ("mobile", 1.0)):
        m, b = renewal_modes(mu, t, D=D, k=k, bed=bed, start=start)
        # two_species_modes is dimensionless: T = D t / 1 with unit length, Da = D / k
        a_ref, b_ref = two_species_modes(mu[None, :], (t * D)[:, None], m0, 1.0 - m0, beta=beta, Da=D / k)
        np.testing.assert_allclose(m, a_ref, atol=1e-9)
        np.testing.assert_allclose(b, b_ref, atol=1e-9)
    n = 50_000
    t = np.array([0.3, 2.0])
    ren = particles.renewal(n, D=D, k=k, bed=bed, t=t, seed=4)
    two = particles.two_state(n, D=D, k=k, beta=beta, t=t, seed=5)
    grid = memdiff.Grid(20)
    for j in range(t.size):
        for sp in ("mobile", "frozen"):
            a = np.rint(ren.histogram(grid, sp)[j] * n * grid.dz)
            c = np.rint(two.histogram(grid, sp)[j] * n * grid.dz)
            table = np.array([np.append(a, n - a.sum()), np.append(c, n - c.sum())])
            assert stats.chi2_contingency(table[:, table.sum(axis=0) > 0])[1] > P_MIN, (sp, t[j])
        # the MSD of each species: Welch's z
        for sp in ("mobile", "frozen"):
            u, v = ren.moments(sp), two.moments(sp)
            z = (u.msd[j] - v.msd[j]) / math.hypot(u.msd_stderr[j], v.msd_stderr[j])
            assert abs(z) < 3.0, (sp, t[j], z)


def _phase_chain(mu, t, D, n_f, mean_f, n_b, mean_b, start):
    """The Erlang laws Gamma(n, mean) as chains of n exponential phases: mode amplitudes of the
    layer phases (each losing mu D) and bed phases by the matrix exponential. At equilibrium
    every phase of a state is equally occupied (the residual of an Erlang law)."""
    from scipy.linalg import expm

    size = n_f + n_b
    rf, rb = n_f / mean_f, n_b / mean_b
    mobile, frozen = np.empty((t.size, mu.size)), np.empty((t.size, mu.size))
    p_f = mean_f / (mean_f + mean_b)
    x0 = np.zeros(size)
    if start == "mobile":
        x0[0] = 1.0
    else:
        x0[:n_f], x0[n_f:] = p_f / n_f, (1.0 - p_f) / n_b
    for i, m in enumerate(mu):
        A = np.zeros((size, size))
        for j in range(size):
            rate = rf if j < n_f else rb
            A[j, j] -= rate + (m * D if j < n_f else 0.0)
            A[(j + 1) % size, j] += rate  # the last bed phase returns to the first layer phase
        for jt, tj in enumerate(t):
            x = expm(A * tj) @ x0
            mobile[jt, i], frozen[jt, i] = x[:n_f].sum(), x[n_f:].sum()
    return mobile, frozen


@pytest.mark.parametrize("n_f, n_b", [(1, 4), (1, 30), (3, 2)])
@pytest.mark.parametrize("start", ["equilibrium", "mobile"])
def test_erlang_laws_match_their_phase_chain(n_f, n_b, start):
    """Narrow Gamma laws are not completely monotone: their modes oscillate, with poles off the
    negative real axis that a contour bending into the left half-plane misses (measured: the
    contour of exact.laplace_modes is off by up to 2e-3 for a Gamma(4) bed, mu <= 100, t <= 3).
    renewal_modes inverts them on the Bromwich line; against the exact phase-chain exponential it
    must agree to 1e-9 (with the contour forced, all six cases fail)."""
    D, mean_f, mean_b = 1.0, 0.5, 0.7
    mu = np.array([0.0, 1.0, 10.0, 100.0])
    t = np.array([0.0, 0.3, 1.0, 3.0])
    bed = residence.Gamma(float(n_b), mean_b)
    if n_f == 1:
        got = renewal_modes(mu, t, D=D, k=1.0 / mean_f, bed=bed, start=start)
    else:
        got = renewal_modes(mu, t, D=D, k=None, bed=bed, start=start, flowing=residence.Gamma(float(n_f), mean_f))
    for a, b in zip(got, _phase_chain(mu, t, D, n_f, mean_f, n_b, mean_b, start)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


# -- a flowing layer with its own law -----------------------------------------------


#: name -> (layer law, bed law, output times): a narrow Gamma layer (not completely monotone:
#: the Bromwich line), a deterministic transit (delayed) and a completely monotone pair (the contour)
FLOWING = {
    "gamma(3) layer": (lambda: residence.Gamma(3.0, 0.5), lambda: residence.Gamma(0.5, 0.7), [0.6, 1.1]),
    "deterministic layer": (lambda: residence.Deterministic(0.4), lambda: residence.Gamma(2.0, 0.7), [0.6, 1.1]),
    "gamma(0.8) layer": (lambda: residence.Gamma(0.8, 0.5), lambda: residence.TemperedPowerLaw(0.6, 0.2, 5.0),
                         [0.3, 1.5]),
}


def test_flowing_exponential_reduces_to_the_exponential_formulas():
    """flowing = Exponential(1/k) goes through the general alternating-renewal forms (the layer's
    transforms at u = s + mu D) and must give the exponential-layer forms to rounding."""
    mu = np.array([0.0, 0.3, 3.0, 30.0, 3e4])
    t = np.array([0.0, 0.1, 0.5, 2.2, 6.0])  # away from multiples of the deterministic 0.7
    beds = [residence.Gamma(0.5, 0.7), residence.Exponential(0.3), residence.Deterministic(0.7),
            residence.TemperedPowerLaw(0.6, 0.2, 5.0), residence.Gamma(4.0, 0.7)]
    for bed in beds:
        for start in ("equilibrium", "mobile"):
            plain = renewal_modes(mu, t, D=1.3, k=2.0, bed=bed, start=start)
            general = renewal_modes(mu, t, D=1.3, k=None, bed=bed, start=start, flowing=residence.Exponential(0.5))
            for a, g in zip(plain, general):
                np.testing.assert_allclose(g, a, rtol=0, atol=1e-12)
    bed = residence.MittagLeffler(0.6, 0.5)
    plain = renewal_modes(mu, t, D=1.3, k=2.0, bed=bed, start="mobile")
    general = renewal_modes(mu, t, D=1.3, k=2.0, bed=bed, start="mobile", flowing=residence.Exponential(0.5))
    for a, g in zip(plain, general):
        np.testing.assert_allclose(g, a, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", FLOWING)
@pytest.mark.parametrize("start", ["equilibrium", "mobile"])
def test_flowing_law_grains_match_renewal_modes(name, start):
    """The alternating-renewal reference with a layer law against grains drawn with it, as for the
    bed laws; from equilibrium the mobile fraction stays tau_f/(tau_f + tau_b) and the all-grain MSD
    is 2 D tau_f/(tau_f + tau_b) t."""
    make_f, make_b, t = FLOWING[name]
    flowing, bed = make_f(), make_b()
    D, L, ell, t, n = 0.1, 1.0, 0.2, np.array(t), 100_000
    x0 = np.random.default_rng(6).uniform(-ell, ell, n)
    walls = particles.renewal(n, D=D, k=None, bed=bed, t=np.append(0.0, t), L=L, x0=x0, start=start, seed=7,
                              flowing=flowing)
    free = particles.renewal(20_000, D=D, k=None, bed=bed, t=t, L=math.inf, start=start, seed=8, flowing=flowing)
    ref = Reference(bed, D, None, L, ell, t, start, flowing=flowing)
    m0 = 1.0 if start == "mobile" else flowing.mean / (flowing.mean + bed.mean)
    RESULTS[(name, start)] = check_against_reference(ref, walls, free, m0, (name, start))
    if start == "equilibrium":
        c = flowing.mean + bed.mean
        np.testing.assert_allclose(ref.fraction["mobile"], flowing.mean / c, atol=1e-9)
        np.testing.assert_allclose(ref.second["all"], 2.0 * D * flowing.mean / c * t, rtol=1e-6)


# -- structure, reproducibility, walls --------------------------------------------------


def test_sample_structure_seed_and_time_zero():
    bed = residence.Gamma(2.0, 0.5)
    x0 = np.linspace(-0.9, 0.9, 300)
    t = [0.0, 0.0, 0.4, 2.0]
    a = particles.renewal(300, D=1.0, k=2.0, bed=bed, t=t, x0=x0, seed=9)
    again = particles.renewal(300, D=1.0, k=2.0, bed=bed, t=t, x0=x0, seed=np.random.default_rng(9))
    other = particles.renewal(300, D=1.0, k=2.0, bed=bed, t=t, x0=x0, seed=10)
    assert a.model == "renewal" and a.x.shape == (4, 300) and a.mobile.shape == (4, 300)
    np.testing.assert_array_equal(a.x, again.x)
    np.testing.assert_array_equal(a.mobile, again.mobile)
    assert not np.array_equal(a.x[2:], other.x[2:])
    np.testing.assert_array_equal(a.x[0], x0)  # no mobile time yet: the start, bit for bit
    np.testing.assert_array_equal(a.x[1], x0)
    for arr in (a.t, a.x, a.x0, a.mobile):
        assert not arr.flags.writeable
    assert dict(a.params) == {"D": 1.0, "k": 2.0, "bed": bed, "flowing": None, "start": "equilibrium"}
    # a grain mobile at either end of an interval has moved in it; some grains stay in the bed throughout
    moved = a.x[3] != a.x[2]
    assert np.all(moved[a.mobile[2] | a.mobile[3]]) and not moved.all()
    mobile = particles.renewal(300, D=1.0, k=2.0, bed=bed, t=t, start="mobile", seed=9)
    assert mobile.mobile[0].all()
    # every grain leaves the layer soon and rests 100: from then on its position is kept bit for bit
    rest = particles.renewal(2000, D=1.0, k=20.0, bed=residence.Deterministic(100.0), t=[0.0, 1.0, 2.0, 50.0],
                             L=0.3, start="mobile", seed=12)
    assert not rest.mobile[1:].any() and np.all(np.abs(rest.x) <= 0.3)
    np.testing.assert_array_equal(rest.x[2], rest.x[1])
    np.testing.assert_array_equal(rest.x[3], rest.x[1])
    assert np.all(rest.x[1] != rest.x[0])
    flowing = particles.renewal(30, D=1.0, k=None, bed=bed, t=t, seed=9, flowing=residence.Gamma(2.0, 0.25))
    assert flowing.params["k"] == 4.0 and flowing.params["flowing"].mean == 0.25


@pytest.mark.parametrize("L", [1.0, 0.25])
def test_walls_keep_every_grain_inside(L):
    n = 20_000
    t = np.array([0.1, 1.0, 30.0])
    s = particles.renewal(n, D=1.0, k=2.0, bed=residence.Deterministic(0.3), t=t, L=L, seed=11)
    assert np.all(np.abs(s.x) <= L)
    grid = memdiff.Grid(10, L)
    np.testing.assert_allclose(grid.integrate(s.histogram(grid)), 1.0, rtol=0, atol=1e-12)
    # long after, the grains are uniform on [-L, L]
    h = np.rint(s.histogram(grid)[-1] * n * grid.dz)
    assert chi2_pvalue(h, np.full(10, 0.1)) > P_MIN


def test_fold_is_the_loops_fold():
    from memdiff import _loops

    L = 0.5
    y = np.array([0.0, 0.3, 0.5, 0.7, 1.5, 2.1, -0.7, -2.1, 1e6 + 0.2, -0.5, 1.0, 1.2])
    x, reduced = _common.fold(y, L)
    np.testing.assert_allclose(x, [_loops._fold(float(v), L, True) for v in y], rtol=0, atol=1e-9)
    assert np.all((-L <= reduced) & (reduced < 3 * L))
    np.testing.assert_allclose(_common.fold(reduced, L)[0], x, rtol=0, atol=1e-9)


# -- bad input --------------------------------------------------------------------------

GOOD = {"D": 1.0, "k": 1.0, "t": [0.0, 1.0]}


def _good_bed():
    return residence.Exponential(1.0)


@pytest.mark.parametrize("bad, exc, match", [
    ({"n_particles": 0}, ValueError, r"^n_particles must"),
    ({"n_particles": 2.5}, TypeError, r"^n_particles must"),
    ({"D": 0.0}, ValueError, r"^D must be a finite number > 0, got 0\.0"),
    ({"k": -1.0}, ValueError, r"^k must be a finite number > 0, got -1\.0"),
    ({"k": None}, ValueError, r"^k must be a finite number > 0 .* when flowing is None, got None"),
    ({"bed": 0.7}, TypeError, r"^bed must be a memdiff\.residence\.ResidenceLaw, got 0\.7"),
    ({"flowing": "exp"}, TypeError, r"^flowing must be None or a memdiff\.residence\.ResidenceLaw"),
    ({"flowing": residence.Exponential(0.5)}, ValueError, r"^k must be None or 1/flowing\.mean = 2\.0 .*got 1\.0"),
    ({"k": None, "flowing": residence.MittagLeffler(0.5, 1.0), "start": "mobile"}, ValueError,
     r"^flowing must have a finite mean > 0 .*got .* with mean inf"),
    ({"t": [1.0, 0.5]}, ValueError, r"^t must be non-decreasing"),
    ({"t": [-0.1]}, ValueError, r"^t must be >= 0"),
    ({"L": 0.0}, ValueError, r"^L must"),
    ({"x0": 1.5}, ValueError, r"^x0 must lie in \[-L, L\]"),
    ({"start": "bed"}, ValueError, r"^start must be one of 'equilibrium', 'mobile', got 'bed'"),
    ({"bed": residence.MittagLeffler(0.6, 1.0)}, ValueError,
     r"^start='equilibrium' needs a bed law of finite mean, got .* with mean inf: .*use start='mobile'"),
    ({"seed": -1}, ValueError, r"^seed must"),
])
def test_bad_input_names_the_argument(bad, exc, match):
    kw = {"n_particles": 4, **GOOD, "bed": _good_bed(), **bad}
    n = kw.pop("n_particles")
    with pytest.raises(exc, match=match):
        particles.renewal(n, **kw)
    if set(bad) & {"D", "k", "bed", "flowing", "start"} and not set(bad) & {"n_particles", "seed"}:
        kw.pop("L", None), kw.pop("x0", None), kw.pop("seed", None)
        with pytest.raises(exc, match=match):  # the reference checks the same arguments alike
            renewal_modes([0.0, 1.0], kw.pop("t"), **kw)


def test_bad_modes_input():
    bed = _good_bed()
    with pytest.raises(ValueError, match=r"^mu must be >= 0"):
        renewal_modes([-1.0], [1.0], D=1.0, k=1.0, bed=bed)
    with pytest.raises(ValueError, match=r"^t must be >= 0"):
        renewal_modes([1.0], [-1.0], D=1.0, k=1.0, bed=bed)


def test_work_that_cannot_finish_is_refused_before_it_starts(monkeypatch):
    import time

    start = time.perf_counter()
    with pytest.raises(ValueError, match=r"^renewal: about 2e\+10 events \(1000 grains x \(2e\+07 expected stays \+ 1 "
                                         r"output times\)\).*the limit is 10 min\. With max\(t\) = 1e\+07 mean cycles .*"
                                         r"D_F = D tau_f/\(tau_f \+ tau_b\) = 0\.5"):
        particles.renewal(1000, D=1.0, k=1.0, bed=residence.Exponential(1.0), t=[2e7])
    with pytest.raises(ValueError, match=r"^renewal: about .* \(10 grains x \(at most 2e\+12 expected stays"):
        particles.renewal(10, D=1.0, k=1.0, bed=residence.MittagLeffler(0.5, 1.0), t=[1e12], start="mobile")
    with pytest.raises(ValueError, match=r"^renewal: the rms displacement over the longest output interval"):
        particles.renewal(10, D=1e20, k=1.0, bed=residence.Exponential(1.0), t=[1.0])
    assert time.perf_counter() - start < 2.0
    monkeypatch.setattr(_costs, "RENEWAL_WARN_SECONDS", 1e-3)
    with pytest.warns(RuntimeWarning, match=r"^renewal: about .* events") as rec:
        particles.renewal(1000, D=1.0, k=1.0, bed=residence.Exponential(1.0), t=[10.0], seed=0)
    assert rec[0].filename == __file__
