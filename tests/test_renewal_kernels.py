"""Kernels from bed residence times (memdiff.kernels.renewal) and their MSD / alpha2
(memdiff.analysis.renewal), against closed forms memdiff did not derive through the renewal code:
the Jeffreys kernel and the two-state closed forms of memdiff.analysis.nongaussian."""

from __future__ import annotations

import math

import numpy as np
import pytest

import memdiff
from memdiff import analysis, fit, kernels, residence
from memdiff.params import TumblerParameters

D, K, BETA = 1.0, 20.0, 1.0 / 9.0


def jeffreys_pair(D=D, k=K, beta=BETA):
    return kernels.MobileImmobile(D, k, residence.Exponential(1.0 / (k * beta))), kernels.Jeffreys(D, k, beta)


def test_exponential_bed_is_jeffreys_in_laplace_space():
    m, j = jeffreys_pair()
    s = np.array([1e-8, 1e-3, 1.0, 10 + 5j, 1e4j, -3 + 40j, -1e3 + 1e-3j, 1e8, 1e12 + 1e12j])
    assert np.max(np.abs(m.laplace(s) - j.laplace(s)) / np.abs(j.laplace(s))) < 1e-14
    assert m.D_F == pytest.approx(j.D_F, rel=1e-14) and m.beta == pytest.approx(BETA, rel=1e-14)


def test_exponential_bed_is_jeffreys_in_time():
    """The regular part by numerical inversion against -Dk e^{-k(1+beta)t}, from 0 to 20 decay times."""
    m, j = jeffreys_pair()
    t = np.r_[0.0, np.logspace(-5, math.log10(20 / (K * (1 + BETA))), 40)]
    assert np.max(np.abs(m.regular(t) - j.regular(t))) < 1e-10 * D * K


def test_exponential_bed_solution_is_jeffreys_solution():
    m, j = jeffreys_pair()
    g = memdiff.Grid(80)
    c0 = np.where(np.abs(g.z) < 0.2, 2.5, 0.0)
    a = memdiff.solve(m, g, c0, t_final=0.05, dt=1e-3, save_at=[0.01, 0.05], scheme="product")
    b = memdiff.solve(j, g, c0, t_final=0.05, dt=1e-3, save_at=[0.01, 0.05], scheme="product")
    assert np.max(np.abs(a.c - b.c)) < 1e-12 * np.max(np.abs(b.c))


def test_msd_kernel_of_exponential_bed_is_the_jeffreys_closed_form():
    m, _ = jeffreys_pair()
    t = np.logspace(-4, 2, 25)
    ref = analysis.msd_jeffreys(t, D=D, k=K, beta=BETA)
    assert np.max(np.abs(analysis.msd_kernel(m, t) / ref - 1.0)) < 1e-9


@pytest.mark.parametrize("observer", ["mobile", "all"])
def test_renewal_moments_of_exponential_bed_are_the_two_state_closed_forms(observer):
    """msd_two_state / alpha2_two_state come from occupation-time moments, not from Laplace transforms."""
    bed = residence.Exponential(1.0 / (K * BETA))
    t = np.logspace(-3, 1, 13)
    msd = analysis.msd_renewal(t, D=D, k=K, bed=bed, observer=observer)
    a2 = analysis.alpha2_renewal(t, D=D, k=K, bed=bed, observer=observer)
    assert np.max(np.abs(msd / analysis.msd_two_state(t, D=D, k=K, beta=BETA, species=observer) - 1)) < 1e-9
    ref = analysis.alpha2_two_state(t, k=K, beta=BETA, species=observer)
    assert np.max(np.abs(a2 - ref)) < 1e-8 * max(1.0, np.max(np.abs(ref)))


def finite_mean_laws():
    rng = np.random.default_rng(3)
    return [
        residence.Gamma(2.5, 0.3),
        residence.Gamma(0.5, 0.3),
        residence.Deterministic(0.3),
        residence.TemperedPowerLaw(0.6, 1e-3, 2.0),
        residence.Empirical(rng.gamma(2.0, 0.15, size=12)),
        residence.TumblerBed.from_parameters(TumblerParameters.khan_morris_2005()),
    ]


@pytest.mark.filterwarnings("ignore:the Fourier-series:RuntimeWarning")  # kinks of atomic laws: the bounds below hold
@pytest.mark.parametrize("bed", finite_mean_laws(), ids=lambda b: type(b).__name__)
def test_all_grains_spread_as_2_DF_t_at_equilibrium(bed):
    """DESIGN §6: at equilibrium the mobile fraction is constant, so all grains' MSD is 2 D_F t exactly."""
    t = np.logspace(-2, 1.5, 5 if bed.completely_monotone else 3) * bed.mean
    msd = analysis.msd_renewal(t, D=D, k=K, bed=bed, observer="all")
    D_F = D / (1.0 + K * bed.mean)
    assert np.max(np.abs(msd / (2 * D_F * t) - 1.0)) < 1e-8
    kern = kernels.MobileImmobile(D, K, bed)
    assert kern.D_F == pytest.approx(D_F, rel=1e-14)
    # the mobile grains at equilibrium obey the memory-flux equation: their MSD is msd_kernel's
    mob = analysis.msd_renewal(t, D=D, k=K, bed=bed, observer="mobile")
    assert np.max(np.abs(mob / analysis.msd_kernel(kern, t) - 1.0)) < 1e-8
    # alpha2 of all grains starts at k mean = 1/beta (the resting fraction did not move)
    a0 = analysis.alpha2_renewal(np.array([1e-7 * bed.mean]), D=D, k=K, bed=bed, observer="all")[0]
    assert a0 == pytest.approx(K * bed.mean, rel=1e-4)


def test_heavy_tailed_kernel_tends_to_the_power_law():
    """K^ -> (D/(k tau^gamma)) s^(1-gamma) as s -> 0, and the MSD's local exponent -> gamma."""
    h = kernels.HeavyTailed(D=1.0, k=50.0, gamma=0.6, tau=1e-2)
    s = np.array([1e-6, 1e-8, 1e-10])
    p = kernels.PowerLaw(h.D_alpha, 0.6)
    rel = np.abs(h.laplace(s) / p.laplace(s) - 1.0)
    assert rel[-1] < 1e-3 and np.all(np.diff(rel) < 0)
    t = np.logspace(4, 8, 9)
    exponent = analysis.local_exponent(t, analysis.msd_kernel(h, t))
    assert abs(exponent[-2] - 0.6) < 0.01
    # the memory-flux equation of this kernel is what all grains obey from a mobile start
    allg = analysis.msd_renewal(t[:3], D=1.0, k=50.0, bed=h.bed, observer="all", start="mobile")
    assert np.max(np.abs(allg / analysis.msd_kernel(h, t[:3]) - 1.0)) < 1e-8


def test_tempered_kernel_is_fickian_with_DF_after_the_cutoff():
    tk = kernels.Tempered(D=1.0, k=50.0, gamma=0.6, tau=1e-3, cutoff=1.0)
    t = np.array([1e3, 1e4, 1e5])
    msd = analysis.msd_kernel(tk, t)
    D_F = tk.D_F
    assert D_F == pytest.approx(1.0 / (1.0 + 50.0 * tk.bed.mean), rel=1e-14)
    # MSD = 2 D_F t + const + o(1): the local exponent -> 1 and the slope -> 2 D_F
    slope = np.diff(msd) / np.diff(t)
    assert abs(slope[-1] / (2 * D_F) - 1.0) < 1e-4
    # at times beyond the layer time 1/k and tau, below the cutoff, the spreading is fractional:
    # exponent near gamma (here with k = 1000: 0.66-0.69 over 0.1-1 s)
    tk = kernels.Tempered(D=1.0, k=1e3, gamma=0.6, tau=1e-3, cutoff=10.0)
    mid = np.logspace(-1, 0, 5)
    exponent = analysis.local_exponent(mid, analysis.msd_kernel(tk, mid))
    assert np.all((exponent > 0.6) & (exponent < 0.72))


def test_renewal_kernels_by_registry_name():
    tk = kernels.get("tempered", D=1.0, k=50.0, gamma=0.6, tau=1e-3, cutoff=1.0)
    assert isinstance(tk, kernels.Tempered) and kernels.name_of(tk) == "tempered"
    h = kernels.get("heavy_tailed", D=1.0, k=50.0, gamma=0.5, tau=1e-2)
    assert kernels.name_of(h) == "heavy_tailed"
    m = kernels.get("mobile_immobile", D=1.0, k=2.0, bed=residence.Deterministic(1.5))
    assert m.laplace_delayed and not h.laplace_delayed


def test_fit_msd_recovers_a_heavy_tailed_kernel_by_name():
    """No special case: fit_msd by registry name, data from the kernel's own MSD with 0.5% noise."""
    true = kernels.HeavyTailed(D=1.0, k=50.0, gamma=0.6, tau=1e-2)
    t = np.logspace(-3, 3, 30)
    rng = np.random.default_rng(0)
    y = analysis.msd_kernel(true, t) * (1 + 0.005 * rng.standard_normal(t.size))
    res = fit.fit_msd(t, y, model="heavy_tailed", p0=dict(D=0.8, k=30.0, gamma=0.5, tau=2e-2))
    assert res.params["gamma"] == pytest.approx(0.6, abs=5 * res.stderr["gamma"] + 1e-3)
    assert res.params["D"] == pytest.approx(1.0, abs=5 * res.stderr["D"] + 1e-3)


def test_fit_holds_the_bed_law_of_a_mobile_immobile_instance():
    bed = residence.Gamma(2.0, 0.05)
    true = kernels.MobileImmobile(1.0, 20.0, bed)
    t = np.logspace(-3, 1, 25)
    y = analysis.msd_kernel(true, t)
    res = fit.fit_msd(t, y, model=kernels.MobileImmobile(0.5, 10.0, bed))
    assert res.params["D"] == pytest.approx(1.0, rel=1e-5) and res.params["k"] == pytest.approx(20.0, rel=1e-5)
    assert res.kernel().bed is bed
    with pytest.raises(ValueError, match="bed"):
        fit.fit_msd(t, y, model="mobile_immobile", p0=dict(D=1.0, k=20.0))


def test_bad_renewal_kernel_arguments():
    with pytest.raises(TypeError, match="bed"):
        kernels.MobileImmobile(1.0, 2.0, 0.5)
    with pytest.raises(ValueError, match="gamma"):
        kernels.HeavyTailed(1.0, 2.0, 1.5, 1.0)
    with pytest.raises(ValueError, match="cutoff"):
        kernels.Tempered(1.0, 2.0, 0.5, 1.0, -1.0)
    with pytest.raises(ValueError, match="k"):
        kernels.MobileImmobile(1.0, 0.0, residence.Exponential(1.0))
    with pytest.raises(ValueError, match="start='mobile'"):
        analysis.msd_renewal([1.0], D=1.0, k=1.0, bed=residence.MittagLeffler(0.5, 1.0))
    with pytest.raises(ValueError, match="observer"):
        analysis.msd_renewal([1.0], D=1.0, k=1.0, bed=residence.Exponential(1.0), observer="frozen")


def test_a_fitted_exponential_run_saves_and_loads(tmp_path):
    """The file of a run with a fitted sum records its tol, and load() accepts it (it refused it)."""
    tk = kernels.Tempered(D=1.0, k=200.0, gamma=0.6, tau=1e-3, cutoff=1.0)
    g = memdiff.Grid(40)
    sol = memdiff.solve(tk, g, np.where(np.abs(g.z) < 0.2, 2.5, 0.0), t_final=0.01, dt=1e-4, save_at=[0.0, 0.01])
    assert sol.scheme == "exponential"
    sol.save(tmp_path / "run.nc")
    again = memdiff.load(tmp_path / "run.nc")
    np.testing.assert_array_equal(again.c, sol.c)
    assert again.scheme == "exponential"
