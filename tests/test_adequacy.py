"""Joint moments, fits of MSD and alpha2 together, and the adequacy verdicts (memdiff.fit.fit_moments,
memdiff.fit.compare with DisplacementMoments, Comparison.adequate / .verdict)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import stats

from memdiff import particles
from memdiff.analysis import displacement_moments
from memdiff.fit import CANDIDATES, MODELS, Caveats, compare, fit_moments, fit_msd

T = np.geomspace(0.1, 10.0, 8)


def brownian(n, t, rng, D=1.0):
    steps = rng.standard_normal((t.size, n)) * np.sqrt(2.0 * D * np.diff(t, prepend=0.0))[:, None]
    return np.cumsum(steps, axis=0)


def mixture(n, t, rng):
    """Brownian grains each with its own diffusivity (exponential): non-Gaussian, alpha2 = 1."""
    return brownian(n, t, rng) * np.sqrt(rng.exponential(size=n))[None, :]


# --- the joint covariance -------------------------------------------------------------------

def test_joint_covariance_layout_and_blocks():
    m = displacement_moments(mixture(3000, T[:5], np.random.default_rng(1)), covariance=True)
    n_t = 5
    assert m.cov.shape == (2 * n_t, 2 * n_t)
    assert np.array_equal(m.cov[:n_t, :n_t], m.msd_cov)
    assert np.allclose(np.diag(m.cov)[n_t:], m.alpha2_stderr**2, rtol=1e-12)
    assert np.allclose(m.cov, m.cov.T, rtol=1e-12, atol=0)
    assert np.linalg.eigvalsh(m.cov).min() > 0
    assert m.displacements.shape == (n_t, 3000) and not m.displacements.flags.writeable


def test_joint_covariance_matches_the_spread_over_replicates():
    """The estimated covariance of (MSD, alpha2) across times is the covariance of the estimates over
    independent replicates (each element within 5 of its sampling errors)."""
    rng = np.random.default_rng(7)
    t = np.array([0.2, 1.0, 5.0])
    R, n = 400, 500
    values, estimates = [], []
    for _ in range(R):
        m = displacement_moments(mixture(n, t, rng), covariance=True)
        values.append(np.concatenate([m.msd, m.alpha2]))
        estimates.append(m.cov)
    empirical = np.cov(np.array(values), rowvar=False)
    est = np.mean(estimates, axis=0)
    d = np.sqrt(np.diag(empirical))
    se = np.sqrt((np.outer(d, d) ** 2 + empirical**2) / R)
    z = (est - empirical) / se
    assert np.max(np.abs(z)) < 5.0, np.round(z, 1)
    # and a covariance that ignores the MSD-alpha2 cross terms would not pass
    wrong = est.copy()
    wrong[:3, 3:] = wrong[3:, :3] = 0.0
    assert np.max(np.abs((wrong - empirical) / se)) > 5.0


# --- adequacy: chi2, dof, p_value ------------------------------------------------------------

def test_fit_msd_reports_chi2_test_with_sigma_and_none_without():
    rng = np.random.default_rng(3)
    m = displacement_moments(brownian(2000, T, rng), covariance=True)
    r = fit_msd(T, m.msd, model="fickian", sigma=m.msd_cov)
    assert r.p_method == "chi2" and r.dof == T.size - 1
    assert r.p_value == pytest.approx(stats.chi2.sf(r.chi2, r.dof), rel=1e-12)
    label, z = r.worst()
    assert label.startswith("msd at t = ") or label.startswith("point")
    bare = fit_msd(T, m.msd, model="fickian")
    assert bare.p_method == "none" and math.isnan(bare.p_value) and not bare.tested
    c = compare(T, m.msd)
    assert c.adequate == () and c.verdict.startswith("Adequacy not tested")


def test_p_values_are_uniform_under_the_true_model():
    """Calibration: over replicates of Brownian grains the Fickian fit's p-values are U(0, 1)."""
    rng = np.random.default_rng(11)
    ps = []
    for rep in range(60):
        m = displacement_moments(brownian(600, T, rng), covariance=True)
        ps.append(fit_moments(T, m, model="fickian", n_bootstrap=199, seed=rep).p_value)
    ps = np.array(ps)
    assert stats.kstest(ps, "uniform").pvalue > 0.01
    assert np.mean(ps < 0.01) <= 0.05


def test_p_values_are_uniform_for_fbm_under_gaussian_anomalous():
    ps = []
    for rep in range(40):
        m = particles.fbm(800, alpha=0.5, K=1.0, t=T, L=math.inf, seed=100 + rep).moments(covariance=True)
        ps.append(fit_moments(T, m, model="gaussian_anomalous", n_bootstrap=199, seed=rep).p_value)
    assert stats.kstest(np.array(ps), "uniform").pvalue > 0.01


@pytest.mark.parametrize("process", ["fbm", "sbm"])
def test_gaussian_anomalous_data_none_adequate_without_its_model(process):
    """The issue's case: Gaussian anomalous tracks. Without "gaussian_anomalous" the verdict is that no
    candidate is adequate (fractional predicts alpha2 = 0.57, the data have 0); with it, it is the one."""
    gen = getattr(particles, process)
    m = gen(2000, alpha=0.5, K=1.0, t=T, L=math.inf, seed=5).moments(covariance=True)
    without = compare(T, m, models=MODELS, seed=1)
    assert without.adequate == ()
    assert without.verdict.startswith("No candidate model is adequate")
    assert "σ" in without.verdict and ("p = " in without.verdict or "p ≤ " in without.verdict)
    full = compare(T, m, seed=1)
    assert full.ranking[0] == "gaussian_anomalous" and "gaussian_anomalous" in full.adequate
    assert full.verdict.startswith("gaussian_anomalous is adequate")
    assert full["gaussian_anomalous"].params["alpha"] == pytest.approx(0.5, abs=5 * full.best.stderr["alpha"])
    # the MSD alone cannot tell them apart, and the verdict says so
    msd_only = compare(T, m.msd, sigma=m.msd_cov, models=("fractional",))
    assert msd_only.adequate == ("fractional",) and "cannot be told apart" in msd_only.verdict


FICKIAN_CLAUSE = "is within 2σ of 1, where"


def _edited(c, model, **values):
    """``c`` with ``model`` first and the given parameters' ``(value, standard error)`` replaced: the
    verdict's rules on chosen numbers, not on a fit."""
    import dataclasses

    from memdiff.fit import Comparison

    r = c[model]
    r = dataclasses.replace(r, params={**r.params, **{n: v for n, (v, _) in values.items()}},
                            stderr={**r.stderr, **{n: se for n, (_, se) in values.items()}})
    rest = tuple(x for x in c.results if x.model != model)
    return Comparison(results=(r, *rest), criterion=c.criterion, delta=c.delta, weights=c.weights, alpha=c.alpha)


def _with_alpha(c, model, alpha, se):
    return _edited(c, model, alpha=(alpha, se))


def test_a_power_law_within_2_sigma_of_fickian_is_said_to_be_fickian():
    """Brownian grains: a power law in time (fractional, Gaussian anomalous) can win BIC with its
    alpha at 1 within its error (docs/model-adequacy.md: 26 % of replicates). The verdict then says
    that the data do not tell the spreading from Fickian, exactly when alpha is within 2 standard
    errors of 1 and Fickian is adequate; never otherwise."""
    t = np.geomspace(0.01, 1.0, 10)
    base = None
    samples = [(seed, displacement_moments(brownian(1000, t, np.random.default_rng(seed)), covariance=True))
               for seed in range(8)]
    # grains that never leave the layer (k -> 0): Brownian too; seeds 4 and 7 are won by a power law at alpha ~ 1
    samples += [(seed, particles.two_state(1000, D=1.0, k=1e-9, beta=1.0, t=t, L=math.inf, seed=seed,
                                           mobile0=True).moments("all", covariance=True)) for seed in (4, 7)]
    for seed, m in samples:
        c = compare(t, m, observer="all", seed=seed)
        if not c.adequate:  # a true model fails its 1 % test once in a hundred (seed 0 here: p = 0.007)
            continue
        chosen = c[c.adequate[0]]
        expected = ("fickian" in c.adequate and chosen.model in ("fractional", "gaussian_anomalous")
                    and abs(chosen.params["alpha"] - 1.0) <= max(2.0 * chosen.stderr["alpha"], 1e-6))
        assert (FICKIAN_CLAUSE in c.verdict) == expected, (seed, c.verdict)
        if base is None and c.adequate[0] == "fickian":
            base = c
    assert base is not None
    for model in ("gaussian_anomalous", "fractional"):
        near = _with_alpha(base, model, 1.01, 0.02)
        assert near.verdict.startswith(f"{model} is adequate") and FICKIAN_CLAUSE in near.verdict, near.verdict
        assert "alpha = 1.01 ± 0.02" in near.verdict and near.caveats == Caveats(model, True, ())
        assert FICKIAN_CLAUSE not in _with_alpha(base, model, 0.9, 0.02).verdict  # 5σ from 1
        assert FICKIAN_CLAUSE in _with_alpha(base, model, 1.0, 0.0).verdict  # pinned at the bound alpha -> 1
    # subdiffusive CTRW grains: fractional wins far from alpha = 1, and Fickian is not adequate
    s = particles.ctrw(2000, alpha=0.5, D_alpha=1.0, t=T, L=math.inf, seed=4)
    c = compare(T, s.moments(covariance=True), observer="all", seed=4)
    assert "fickian" not in c.adequate and FICKIAN_CLAUSE not in c.verdict


UNDETERMINED = "these data do not determine its"


def test_parameters_the_data_do_not_determine_are_named_in_the_verdict():
    """A chosen model whose standard error exceeds a parameter's value (Jeffreys on Brownian grains:
    any exchange rate fits an MSD without a bend; in the adequacy study k = 2.64 ± 3.8) is adequate,
    but the verdict says which parameters the data leave open; well-determined ones are not named."""
    x = brownian(1000, T, np.random.default_rng(2))
    c = compare(T, displacement_moments(x, covariance=True), observer="all", seed=2)
    assert "jeffreys" in c.adequate
    loose = _edited(c, "jeffreys", D=(1.1, 0.1), k=(2.64, 3.83), beta=(4.85, 2.74))
    assert loose.verdict.startswith("jeffreys is adequate")
    assert loose.verdict.endswith(f"; but {UNDETERMINED} k (2.64 ± 3.8).")
    assert loose.caveats == Caveats("jeffreys", False, ("k",))
    both = _edited(c, "jeffreys", D=(1.1, 0.1), k=(2.64, math.nan), beta=(0.0, 9.9)).verdict
    assert f"{UNDETERMINED} k (2.64 ± nan), beta (0 ± 9.9)." in both
    assert UNDETERMINED not in _edited(c, "jeffreys", D=(1.1, 0.1), k=(2.64, 0.5), beta=(4.85, 2.74)).verdict
    assert c.caveats.model == c.adequate[0]
    edited = _edited(c, "jeffreys", D=(1.1, 0.1), k=(2.64, 3.83), beta=(4.85, math.inf))
    assert edited["jeffreys"].undetermined == ("k", "beta")
    printed = str(edited["jeffreys"]).splitlines()
    assert [line.split("=")[0].strip() for line in printed if "(not determined by the data)" in line] == ["k", "beta"]


def test_two_state_grains_all_observed_joint_fit_recovers_jeffreys():
    """Every grain tracked: the MSD is 2 D_F t (Fickian's form), only alpha2 reveals the memory."""
    s = particles.two_state(4000, D=1.0, k=0.9, beta=1 / 3, t=T, L=math.inf, seed=2)
    m = s.moments("all", covariance=True)
    c = compare(T, m, observer="all", seed=3)
    assert c.ranking[0] == "jeffreys" and c.adequate[0] == "jeffreys"
    assert "fickian" not in c.adequate
    assert UNDETERMINED not in c.verdict  # D, k, beta within 4 s.e. below: determined
    r = c["jeffreys"]
    for name, true in (("D", 1.0), ("k", 0.9), ("beta", 1 / 3)):
        assert abs(r.params[name] - true) < 4 * r.stderr[name], (name, r.params[name], r.stderr[name])
    text = str(c)
    for column in ("chi2", "dof", "p", "adequate", "weight"):
        assert column in text.splitlines()[0]
    assert text.splitlines()[-1] == c.verdict


def test_bootstrap_is_shared_between_models_and_reproducible():
    m = displacement_moments(brownian(500, T, np.random.default_rng(4)), covariance=True)
    a = fit_moments(T, m, model="fickian", seed=9, n_bootstrap=199)
    b = fit_moments(T, m, model="fickian", seed=9, n_bootstrap=199)
    assert a.p_value == b.p_value and a.p_method == "bootstrap"
    # the resolution of the bootstrap: data far from a model get p = 1/(B + 1)
    far = fit_moments(T, m, model="fractional", fixed={"alpha": 0.5}, seed=9, n_bootstrap=199)
    assert far.p_value == pytest.approx(1 / 200)


def test_the_shared_resamples_are_keyed_by_the_data_not_by_the_array():
    """The resamples every model of a comparison shares are looked up by the displacements' bytes: one
    grain edited gives another key (the key was the array's id, its shape and a sum over every ~97th
    grain, which an edited grain between those misses, and an id a new array can reuse); the same
    bytes in a new array give the same key, so a comparison's models share them."""
    from memdiff.fit.moments import _data_key as data_key

    d = brownian(1000, T, np.random.default_rng(3))
    edited = d.copy()
    edited[:, 3] *= 10.0  # a grain the old sampled sum skipped
    assert data_key(edited) != data_key(d)
    assert data_key(d.copy()) == data_key(d)
    assert data_key(d.astype(np.float32)) != data_key(d)
    step = max(1, d.shape[1] // 97)  # the old key's sample of grains: blind to the edit
    assert np.nansum(edited[:, ::step]) == np.nansum(d[:, ::step])


def test_linearised_bootstrap_refit_matches_a_real_refit():
    """The bootstrap linearises each refit at the fit: check against the nonlinear refit of a few
    recentred resamples (Jeffreys, mobile grains)."""
    from memdiff.analysis import kernel_moments
    from memdiff.fit import _engine, _models
    from memdiff.fit.moments import _bootstrap, _jacobian, _resamples

    s = particles.two_state(20000, D=1.0, k=0.9, beta=1 / 9, t=T, L=math.inf, seed=8)
    m = s.moments("mobile", covariance=True)
    fit = fit_moments(T, m, model="jeffreys", seed=1, n_bootstrap=50)
    mod = _models.resolve("jeffreys")
    y = np.concatenate([m.msd, m.alpha2])
    sel = np.arange(y.size)

    def forward(theta):
        return np.concatenate(kernel_moments(mod.cls(**theta), T, observer="mobile"))

    deltas, scales, _ = _resamples(m, sel, y, False, 50, 1)
    J, _ = _jacobian(mod, forward, fit)
    base = np.asarray(fit.fitted)
    for b in range(5):
        e, A = deltas[b] / scales[b], J / scales[b][:, None]
        q, _ = np.linalg.qr(A)
        linear = e @ e - (q.T @ e) @ (q.T @ e)
        refit = _engine.least_squares_fit(mod, forward, y + deltas[b] - y + base, kind="moments", sigma=scales[b],
                                          scale="linear", fixed=None, starts=[dict(fit.params)])
        assert refit.chi2 == pytest.approx(linear, rel=0.1, abs=0.5)
    assert _bootstrap(fit, mod, forward, m, sel, y, True, 50, 1).p_value == fit.p_value


# --- degenerate data and few grains ----------------------------------------------------------

def test_units_do_not_change_a_fit():
    m1 = displacement_moments(mixture(3000, T, np.random.default_rng(2)), covariance=True)
    m2 = displacement_moments(1e-3 * mixture(3000, T, np.random.default_rng(2)), covariance=True)
    for w in ("diagonal", "full"):
        a = fit_moments(T, m1, model="fractional", weighting=w, seed=1, n_bootstrap=99)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no "singular" warning for a covariance in m^4
            b = fit_moments(T, m2, model="fractional", weighting=w, seed=1, n_bootstrap=99)
        assert b.chi2 == pytest.approx(a.chi2, rel=1e-6) and b.p_value == a.p_value
        assert b.params["D_alpha"] == pytest.approx(1e-6 * a.params["D_alpha"], rel=1e-6)
        assert b.params["alpha"] == pytest.approx(a.params["alpha"], rel=1e-6)


def test_singular_covariance_is_regularised_with_a_warning_naming_the_times():
    x = brownian(3000, T, np.random.default_rng(6))
    x[3] = x[2]  # nobody moves between the third and fourth times: identical rows, a singular covariance
    m = displacement_moments(x, covariance=True)
    with pytest.warns(RuntimeWarning, match=r"singular .* at .*t = 0\.3728.*t = 0\.7197"):
        r = fit_moments(T, m, model="fickian", weighting="full", p_method="hotelling")
    assert r.tested


def test_few_grains_fall_back_to_the_bootstrap_and_say_so():
    m = displacement_moments(brownian(30, T, np.random.default_rng(1)), covariance=True)
    with pytest.warns(RuntimeWarning, match="30 grains for 16 observables.*bootstrap"):
        r = fit_moments(T, m, model="fickian", weighting="full", seed=1, n_bootstrap=99)
    assert r.p_method == "bootstrap"
    few = displacement_moments(brownian(12, T, np.random.default_rng(1)), covariance=True)
    with pytest.warns(RuntimeWarning, match="12 grains for 16 observables: too few"):
        r = fit_moments(T, few, model="fickian", seed=1, n_bootstrap=99)
    assert r.p_method == "bootstrap" and np.isfinite(r.stderr["D"]) and r.stderr["D"] > 0


@pytest.mark.parametrize("call, match", [
    (lambda m: fit_moments(T, displacement_moments(np.ones((8, 5)) * T[:, None] * np.arange(1, 6)), model="fickian"),
     "covariance=True"),
    (lambda m: fit_moments(T[:-1], m, model="fickian"), "moments must be at the times t"),
    (lambda m: fit_moments(np.r_[0.0, T[1:]], m, model="fickian"), "t must be > 0"),
    (lambda m: fit_moments(T, m, model="fickian", observer="bed"), "observer must be one of"),
    (lambda m: fit_moments(T, m, model="fickian", observables=("msd", "msd")), "observables must be distinct"),
    (lambda m: fit_moments(T, m, model="fickian", weighting="gls"), "weighting must be one of"),
    (lambda m: fit_moments(T, m, model="fickian", p_method="hotelling"), "use weighting='full'"),
    (lambda m: fit_moments(T, m, model="fickian", p_method="exact"), "p_method must be one of"),
    (lambda m: fit_moments(T, m, model="fickian", alpha2_times=0), "alpha2_times must be a count"),
    (lambda m: fit_moments(T, m, model="fickian", alpha2_times=[0.5]), "alpha2_times must be times of t"),
    (lambda m: fit_moments(T, m, model="fickian", n_bootstrap=0), "n_bootstrap"),
    (lambda m: compare(T, m, alpha=1.5), "alpha"),
])
def test_bad_input_is_named(call, match):
    m = displacement_moments(brownian(200, T, np.random.default_rng(0)), covariance=True)
    with pytest.raises(ValueError, match=match):
        call(m)


def test_candidates_are_the_paper_models_and_gaussian_anomalous():
    assert CANDIDATES == MODELS + ("gaussian_anomalous",)
    m = displacement_moments(brownian(500, T, np.random.default_rng(0)), covariance=True)
    c = compare(T, m, seed=0, n_bootstrap=99)
    assert set(c.ranking) == set(CANDIDATES)
    assert "fickian" in c.adequate
    for alias in ("sbm", "fbm"):
        assert fit_moments(T, m, model=alias, seed=0, n_bootstrap=99).kernel_class.name == "gaussian_anomalous"


def test_profile_fits_can_use_gaussian_anomalous_and_need_the_initial_profile():
    import memdiff
    from memdiff.fit import fit_profiles

    grid = memdiff.Grid(30, 1.0)

    def c0(z):
        return np.where(np.abs(z) < 0.15, 1.0 / 0.3, 0.0)

    t = np.array([1.0, 2.0, 4.0])
    sol = memdiff.solve(memdiff.kernels.GaussianAnomalous(K=0.02, alpha=0.6), grid, c0,
                        time_grid=memdiff.TimeGrid.graded(4.0, 400, 2.0), save_at=t)
    noisy = sol.c + 0.005 * np.random.default_rng(1).standard_normal(sol.c.shape)
    r = fit_profiles(grid.z, sol.t, noisy, model="sbm", c0=c0, sigma=0.005)
    assert abs(r.params["alpha"] - 0.6) < 4 * r.stderr["alpha"] and abs(r.params["K"] - 0.02) < 4 * r.stderr["K"]
    assert r.p_method == "chi2" and r.p_value > 1e-3
    with pytest.raises(ValueError, match="give c0"):
        fit_profiles(grid.z, sol.t, noisy, model="gaussian_anomalous")
