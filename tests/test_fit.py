"""memdiff.fit: recovery of known parameters, calibrated standard errors, likelihoods
against scipy.stats, agreement with curve_fit, and model selection on clear-cut cases."""

from __future__ import annotations

import math
from dataclasses import FrozenInstanceError, dataclass

import numpy as np
import pytest
from scipy import stats
from scipy.optimize import curve_fit

import memdiff
from memdiff import analysis as A
from memdiff import kernels
from memdiff.fit import FitResult, compare, fit_msd, fit_profiles
from references import memory_mode_factor, semi_discrete

T = np.geomspace(1e-2, 1e2, 30)
TRUTH = {
    "fickian": {"D": 0.7},
    "jeffreys": {"D": 1.0, "k": 0.9, "beta": 1 / 9},
    "fractional": {"D_alpha": 1.0, "alpha": 2 / 3},
}


def closed_form(model, t, p):
    return {"fickian": lambda: A.msd_fickian(t, **p), "jeffreys": lambda: A.msd_jeffreys(t, **p),
            "fractional": lambda: A.msd_fractional(t, **p)}[model]()


@pytest.mark.parametrize("model", list(TRUTH))
@pytest.mark.parametrize("scale", ["log", "linear"])
def test_noise_free_recovery_from_default_starts(model, scale):
    r = fit_msd(T, closed_form(model, T, TRUTH[model]), model=model, scale=scale)
    for name, v in TRUTH[model].items():
        assert r.params[name] == pytest.approx(v, rel=1e-6)
    assert r.success


@pytest.mark.parametrize("model", list(TRUTH))
def test_standard_errors_cover_at_the_stated_rate(model):
    """2% multiplicative noise, sigma given: |theta_hat - theta| <= 1.96 stderr in 95% of 200 seeds
    (binomial 3-sigma band 90.4 .. 99.6%), for every parameter. Each fit starts at the truth (one
    start instead of seven): coverage is a property of the optimum and its curvature, and the
    multi-start search is tested by the recovery tests above."""
    rng = np.random.default_rng(11)
    truth = TRUTH[model]
    y = closed_form(model, T, truth)
    hits = {n: 0 for n in truth}
    R = 200
    for _ in range(R):
        r = fit_msd(T, y * np.exp(0.02 * rng.standard_normal(T.size)), model=model, sigma=0.02 * y, p0=truth)
        for n, v in truth.items():
            hits[n] += abs(r.params[n] - v) <= 1.96 * r.stderr[n]
    for n in truth:
        assert 0.904 <= hits[n] / R <= 0.996, (n, hits[n])


def test_estimated_noise_level_and_coverage_without_sigma():
    rng = np.random.default_rng(5)
    truth = TRUTH["jeffreys"]
    y = closed_form("jeffreys", T, truth)
    hits, levels = 0, []
    for _ in range(200):
        r = fit_msd(T, y * np.exp(0.03 * rng.standard_normal(T.size)), model="jeffreys", p0=truth)  # as above
        hits += abs(r.params["k"] - truth["k"]) <= 1.96 * r.stderr["k"]
        levels.append(r.sigma_hat)
    # with 27 residual degrees of freedom the t-quantile is 2.05, so 1.96 covers ~94%
    assert 0.88 <= hits / 200 <= 0.99
    assert np.mean(levels) == pytest.approx(0.03 * math.sqrt((30 - 3) / 30), rel=0.05)


def test_linear_fit_matches_curve_fit_and_loglike_matches_scipy_stats():
    rng = np.random.default_rng(2)
    y = A.msd_jeffreys(T, D=1.0, k=0.9, beta=1 / 9)
    sig = 0.01 * y + 1e-3
    data = y + sig * rng.standard_normal(T.size)
    r = fit_msd(T, data, model="jeffreys", sigma=sig, scale="linear")
    popt, pcov = curve_fit(lambda t, D, k, b: A.msd_jeffreys(t, D=D, k=k, beta=b), T, data, p0=[1.1, 1.0, 0.1],
                           sigma=sig, absolute_sigma=True)
    assert [r.params[n] for n in ("D", "k", "beta")] == pytest.approx(popt, rel=1e-5)
    assert r.cov == pytest.approx(pcov, rel=1e-3)
    assert r.loglike == pytest.approx(stats.norm.logpdf(data, loc=r.fitted, scale=sig).sum(), rel=1e-10)
    assert r.aic == pytest.approx(2 * 3 - 2 * r.loglike)
    assert r.bic == pytest.approx(3 * math.log(30) - 2 * r.loglike)
    # log scale: the likelihood is that of the data themselves (lognormal)
    s = fit_msd(T, data, model="jeffreys", sigma=sig, scale="log")
    ref = stats.lognorm.logpdf(data, s=sig / data, scale=s.fitted).sum()
    assert s.loglike == pytest.approx(ref, rel=1e-10)
    # without sigma, the Gaussian likelihood at the maximum-likelihood noise level, which counts
    u = fit_msd(T, data, model="jeffreys", scale="linear")
    assert u.n_params == 4
    assert u.loglike == pytest.approx(stats.norm.logpdf(u.residuals, scale=u.sigma_hat).sum(), rel=1e-10)


def test_generalised_least_squares_with_a_covariance():
    """A full covariance equals fitting the whitened problem; a diagonal one equals sigma."""
    y = A.msd_fractional(T, D_alpha=1.0, alpha=0.5)
    rng = np.random.default_rng(4)
    data = y * (1 + 0.02 * rng.standard_normal(T.size))
    diag = fit_msd(T, data, model="fractional", sigma=0.02 * y)
    full = fit_msd(T, data, model="fractional", sigma=np.diag((0.02 * y) ** 2))
    assert full.params["alpha"] == pytest.approx(diag.params["alpha"], rel=1e-8)
    assert full.cov == pytest.approx(diag.cov, rel=1e-6)
    assert full.loglike == pytest.approx(diag.loglike, rel=1e-10)


def test_fixed_parameters_and_tumbler_start():
    p = memdiff.TumblerParameters.khan_morris_2005()
    t = np.geomspace(0.01, 100.0, 40) / p.k
    y = A.msd_jeffreys(t, D=p.D, k=p.k, beta=p.beta)
    r = fit_msd(t, y, model="jeffreys", p0=p, fixed={"beta": p.beta})
    assert r.free == ("D", "k") and r.fixed == ("beta",) and r.stderr["beta"] == 0.0
    assert r.params["k"] == pytest.approx(p.k, rel=1e-8) and r.params["D"] == pytest.approx(p.D, rel=1e-8)
    assert r.n_params == 3  # D, k and the noise level


def test_any_registered_kernel_with_declared_parameters():
    @kernels.register(name="two_exp_test", replace=True)
    @dataclass(frozen=True, repr=False)
    class TwoExp(kernels.MemoryKernel):
        D: float
        a: float
        parameter_bounds = {"D": (0.0, math.inf), "a": (0.0, math.inf)}

        @property
        def local_diffusivity(self):
            return self.D

        def regular(self, t):
            return -0.5 * self.D * self.a * np.exp(-self.a * np.asarray(t, dtype=float))

    y = A.msd_jeffreys(T, D=1.0, k=0.5 * 2.0, beta=1.0)  # the same kernel: k = a/2, beta = 1
    r = fit_msd(T, y, model="two_exp_test", p0={"D": 0.5, "a": 1.0})
    assert r.params["a"] == pytest.approx(2.0, rel=1e-6) and r.params["D"] == pytest.approx(1.0, rel=1e-6)
    assert isinstance(r.kernel(), TwoExp)


@pytest.mark.parametrize("truth", list(TRUTH))
def test_compare_picks_the_generating_model(truth):
    rng = np.random.default_rng(8)
    y = closed_form(truth, T, TRUTH[truth])
    for _ in range(5):
        c = compare(T, y * np.exp(0.03 * rng.standard_normal(T.size)))
        assert c.best.model == truth
        assert c.delta[0] == 0 and np.all(np.diff(c.delta) >= 0)
        # Fickian is nested in both others (alpha = 1, k -> 0): an extra parameter then costs only
        # ln(n) - chi2_1 in BIC, so the weight of the true Fickian model stays moderate (it is
        # shared with two nearly equivalent fits); the others are clear-cut
        assert c.weights[0] == c.weights.max()
        if truth != "fickian":
            assert c.weights[0] > 0.99


def test_compare_of_fit_results_and_result_is_frozen():
    y = closed_form("fractional", T, TRUTH["fractional"])
    fits = [fit_msd(T, y * (1 + 1e-3 * np.sin(T)), model=m) for m in ("fickian", "fractional")]
    c = compare(fits, criterion="aic")
    assert c.ranking == ("fractional", "fickian") and c["fickian"] is fits[0]
    assert compare(*fits).ranking == c.ranking
    assert isinstance(c.best, FitResult) and "fractional" in str(c)
    with pytest.raises(FrozenInstanceError):
        c.best.aic = 0.0
    with pytest.raises(TypeError):
        c.best.params["alpha"] = 0.5
    assert not c.best.fitted.flags.writeable
    lo, hi = c.best.interval("alpha")
    assert lo < 2 / 3 < hi


# --- profiles ------------------------------------------------------------------------

GRID = memdiff.Grid(64)
ELL = 0.25  # on a cell face, so that the cell values of the band are its exact cell averages
C0 = np.where(np.abs(GRID.z) < ELL, 0.5 / ELL, 0.0)
TP = np.array([0.005, 0.01, 0.02, 0.04, 0.08])


def jeffreys_semi_discrete(beta, Da, grid=GRID, c0=C0, times=TP):
    """The space-discrete Jeffreys problem solved exactly (DCT modes, a 2x2 expm per mode): data with
    no time error, from code independent of the solver."""
    factor = memory_mode_factor(1.0, [-1.0 / Da], [(1.0 + beta) / Da])
    return np.array([semi_discrete(c0, grid.n_cells, grid.L, t, factor) for t in times])


def test_fit_profiles_recovers_semi_discrete_jeffreys_at_second_order():
    """Noise-free: D, k, beta within 1e-3 at the default 24 substeps (measured: k off by 5.3e-4), and the
    bias falls by >= 3 from 12 to 24 substeps (second order: measured 4.2)."""
    beta, Da = 1 / 9, 0.05
    data = jeffreys_semi_discrete(beta, Da)
    errs = []
    for sub in (12, 24):
        r = fit_profiles(GRID.z, TP, data, model="jeffreys", c0=C0, substeps=sub)
        errs.append(max(abs(r.params["D"] - 1), abs(r.params["k"] * Da - 1), abs(r.params["beta"] / beta - 1)))
    assert errs[1] < 1e-3 and errs[0] > 3 * errs[1]


def test_fit_profiles_of_the_continuum_band_converge_in_space():
    """Data: cell averages of the exact continuum series. The parameters' bias is the spatial error,
    second order: it falls by >= 3 from 128 to 256 cells (measured 4.0) and is < 2% at 256."""
    beta, Da = 1 / 9, 0.05
    errs = []
    for n in (128, 256):
        g = memdiff.Grid(n)
        c0 = np.where(np.abs(g.z) < ELL, 0.5 / ELL, 0.0)
        off = (np.arange(16) + 0.5) / 16 - 0.5
        zz = (g.z[:, None] + off[None, :] * g.dz).ravel()
        exact = memdiff.exact.two_species_pulse(zz, TP, beta=beta, Da=Da, ell=ELL, n_terms=4000)
        data = exact.cd.reshape(TP.size, n, 16).mean(axis=-1) * (1 + beta) / beta  # unit-mass c_d
        r = fit_profiles(g.z, TP, data, model="jeffreys", c0=c0)
        errs.append(max(abs(r.params["D"] - 1), abs(r.params["k"] * Da - 1), abs(r.params["beta"] / beta - 1)))
    assert errs[1] < 0.02 and errs[0] > 3 * errs[1]


def test_fit_profiles_noisy_recovery_and_selection():
    """Noise 1% of the peak on the semi-discrete band: parameters within 3 stderr over 4 seeds, and
    compare picks Jeffreys over Fickian and fractional; a Fickian band's profiles pick Fickian."""
    beta, Da = 1 / 9, 0.05
    clean = jeffreys_semi_discrete(beta, Da)
    rng = np.random.default_rng(1)
    noise = 0.01 * clean.max()
    for _ in range(4):
        data = clean + noise * rng.standard_normal(clean.shape)
        c = compare(GRID.z, TP, data, c0=C0, sigma=noise)
        assert c.best.model == "jeffreys"
        r = c["jeffreys"]
        for n, v in {"D": 1.0, "k": 1 / Da, "beta": beta}.items():
            assert abs(r.params[n] - v) <= 3 * r.stderr[n], (n, r.params[n], r.stderr[n])
    fick = np.array([semi_discrete(C0, GRID.n_cells, GRID.L, t, lambda x, t: np.exp(-0.5 * x * t)) for t in TP])
    data = fick + noise * rng.standard_normal(fick.shape)
    assert compare(GRID.z, TP, data, c0=C0, sigma=noise).best.model == "fickian"


def test_fit_profiles_first_row_as_initial_state():
    sol = memdiff.solve(kernels.PowerLaw(0.3, 0.6), GRID, C0, t_final=0.1, dt=1e-4, scheme="l1",
                        save_at=[0.02, 0.04, 0.06, 0.1])
    r = fit_profiles(GRID.z, sol.t[1:], sol.c[1:], model="fractional")
    assert r.kind == "profiles" and r.fitted.shape == (2, GRID.n_cells)
    # starting from the t = 0.02 profile, the memory of [0, 0.02] is unknown to the model: alpha is
    # biased, but the first row is reproduced exactly as initial state and the fit is close
    assert np.abs(r.residuals).max() < 0.05 * sol.c.max()


# --- bad input -------------------------------------------------------------------------

class NoParams(kernels.MemoryKernel):
    def regular(self, t):
        return np.zeros_like(np.asarray(t, dtype=float))


@pytest.mark.parametrize(
    "call, pattern",
    [
        (lambda: fit_msd(T[::-1], T, model="fickian"), "t must be strictly increasing"),
        (lambda: fit_msd(T, T[:-1], model="fickian"), "msd must have the shape of t"),
        (lambda: fit_msd(T, T, model="lorentzian"), "model must be one of"),
        (lambda: fit_msd(T, T, model=NoParams), "declares no parameters"),
        (lambda: fit_msd(T, T, model=3), "model must be a model name"),
        (lambda: fit_msd(T, T, model="fickian", p0={"k": 1.0}), "p0 has unknown parameters"),
        (lambda: fit_msd(T, T, model="jeffreys", p0=[1.0, 2.0]), "p0 must have 3 values"),
        (lambda: fit_msd(T, T, model="jeffreys", fixed={"gamma": 1.0}), "fixed has unknown"),
        (lambda: fit_msd(T, T, model="fractional", fixed={"alpha": 1.5}), r"alpha = 1.5 is outside"),
        (lambda: fit_msd(T, T, model="fickian", sigma=np.ones(3)), "sigma must be a scalar"),
        (lambda: fit_msd(T, T, model="fickian", sigma=-1.0), "sigma must be > 0"),
        (lambda: fit_msd(T, T, model="fickian", scale="sqrt"), "scale must be one of"),
        (lambda: fit_msd(T, -T, model="fickian"), "msd must be > 0"),
        (lambda: fit_msd(T, T, model="fickian", fixed={"D": 1.0}), "nothing is left to fit"),
        (lambda: fit_msd([], [], model="fickian"), "t must not be empty"),
        (lambda: fit_msd(T, np.full(T.size, np.nan), model="fickian"), "msd must"),
        (lambda: fit_msd(T, T, model="fractional", p0=memdiff.TumblerParameters.khan_morris_2005()), "p0: a TumblerParameters"),
        (lambda: compare(T, T, criterion="dic"), "criterion must be one of"),
        (lambda: compare(T, T, models=()), "at least one model"),
        (lambda: fit_profiles(GRID.z, TP, np.zeros((5, 3)), model="fickian", c0=C0), r"c must have shape"),
        (lambda: fit_profiles(GRID.z[::2], TP, np.zeros((5, 32)), model="fickian", c0=C0), "z must be the 32 cell centres"),
        (lambda: fit_profiles(GRID.z, TP, np.zeros((5, 64)), model="fickian", c0=C0[:3]), "c0 must have"),
        (lambda: fit_profiles(GRID.z, TP, np.zeros((5, 64)), model="fickian", substeps=1), "substeps must be"),
    ],
)
def test_bad_input_names_the_argument(call, pattern):
    with pytest.raises((ValueError, TypeError), match=pattern):
        call()


# --- particle data ---------------------------------------------------------------------

def test_fit_msd_of_particle_data_covers_with_the_sample_covariance():
    """MSDs of tracked grains are correlated across times (the same grains); fitted by generalised
    least squares with the sample covariance, the 95% intervals cover the true parameters in
    >= 85% of 40 seeds (binomial 3-sigma lower limit at 40 replicates), for the flowing-layer grains
    of the two-state model (Jeffreys) and for the CTRW (fractional)."""
    t = np.geomspace(0.1, 10.0, 9)
    cases = [
        ("jeffreys", {"D": 1.0, "k": 0.9, "beta": 1 / 9},
         lambda seed: memdiff.particles.two_state(10_000, D=1.0, k=0.9, beta=1 / 9, t=t, L=math.inf,
                                                  seed=seed).moments("mobile", covariance=True)),
        ("fractional", {"D_alpha": 1.0, "alpha": 2 / 3},
         lambda seed: memdiff.particles.ctrw(3000, alpha=2 / 3, D_alpha=1.0, t=t, L=math.inf, seed=seed,
                                             tau=1e-2).moments(covariance=True)),
    ]
    for model, truth, sample in cases:
        hits = {n: 0 for n in truth}
        for seed in range(40):
            m = sample(seed)
            r = fit_msd(t, m.msd, model=model, sigma=m.msd_cov)
            for n, v in truth.items():
                hits[n] += abs(r.params[n] - v) <= 1.96 * r.stderr[n]
        assert min(hits.values()) >= 34, (model, hits)


def test_a_parameter_the_data_cannot_see_gets_an_infinite_stderr():
    """A kernel parameter that leaves the MSD unchanged is not determined: its standard error is
    inf, not the 0 a truncated pseudo-inverse would report."""

    @dataclass(frozen=True, repr=False)
    class Blind(kernels.MemoryKernel):
        D: float
        unused: float
        parameter_bounds = {"D": (0.0, math.inf), "unused": (0.0, math.inf)}

        @property
        def local_diffusivity(self):
            return self.D

        def regular(self, t):
            return 0.0 * np.asarray(t, dtype=float)

        def exponential_sum(self):
            return kernels.ExponentialSum(np.zeros(0), np.zeros(0))

    r = fit_msd(T, 2 * 0.7 * T * (1 + 0.01 * np.sin(T)), model=Blind, p0={"D": 1.0, "unused": 3.0})
    assert r.params["D"] == pytest.approx(0.7, rel=1e-2) and math.isfinite(r.stderr["D"])
    assert r.stderr["unused"] == math.inf


def test_fit_profiles_with_a_residence_time_kernel_recovers_its_rates():
    """A mobile-immobile kernel (Gamma(1/2) bed law, held fixed) fitted to noisy profiles at unequal
    times: D and k within 3 standard errors and an adequate chi-square. The data are the space-discrete
    problem solved exactly in time by Laplace inversion of each DCT mode (no time stepping, no fitted
    sum). Before, such a kernel was taken for a 'product' one (refused unequal times), and then the
    Jacobian differenced the fitted sum's 1e-8 jitter: D came out 13 standard errors off here."""
    from memdiff import residence
    from memdiff.exact import laplace_modes

    bed = residence.Gamma(0.5, 0.05)
    truth = kernels.MobileImmobile(D=1.0, k=20.0, bed=bed)
    c0 = np.where(np.abs(GRID.z) < 0.2, 2.5, 0.0)
    t = np.array([0.02, 0.05, 0.1, 0.2])
    clean = np.array([semi_discrete(c0, GRID.n_cells, GRID.L, tt, lambda x, tt: laplace_modes(truth, x, [tt])[0])
                      for tt in t])
    rng = np.random.default_rng(3)
    noise = 0.01 * clean.max()
    data = clean + noise * rng.standard_normal(clean.shape)
    r = fit_profiles(GRID.z, t, data, model=kernels.MobileImmobile(D=0.6, k=10.0, bed=bed), c0=c0, sigma=noise)
    assert r.kernel().bed is bed and r.free == ("D", "k")
    for name, value in {"D": 1.0, "k": 20.0}.items():
        assert abs(r.params[name] - value) <= 3 * r.stderr[name], (name, r.params[name], r.stderr[name])
    assert r.stderr["D"] < 0.05 and r.stderr["k"] < 2.0  # the rates are determined, not just covered
    assert r.p_value > 1e-3, r.p_value
