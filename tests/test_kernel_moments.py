"""Fourth moment and non-Gaussian parameter of every kernel's field (analysis.fourth_kernel,
alpha2_kernel) and the moments each observer sees (analysis.kernel_moments).

References: the closed forms against the generic numerical inversion of 24 K^2/s^3 (forced through
wrapper kernels), the Jeffreys fourth moment against the two-state occupation time from a block
matrix exponential, the renewal kernels against analysis.renewal_moments (the moments of the
renewal structure, not of the kernel), and the particle simulators on the free line: sample MSD
and alpha_2 within 4 standard errors (from displacement_moments; ~70 comparisons, ~0.004 expected
beyond 4 sigma by chance over the file), fixed seeds. A reference that is wrong by the difference
between two observers is rejected at the same seeds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.linalg import expm

from memdiff import analysis as A
from memdiff import kernels, particles, residence
from memdiff.kernels import MemoryKernel

#: (case) -> largest |z| of the particle comparisons, for the record
RESULTS: dict = {}
Z_MAX = 4.0


# -- kernels that force a route -------------------------------------------------------


class LaplaceOnly(MemoryKernel):
    """``inner`` seen only through its Laplace transform: the generic inversion route."""

    def __init__(self, inner):
        self.inner = inner

    def regular(self, t):
        return self.inner.regular(t)

    def laplace(self, s):
        return self.inner.laplace(s)

    @property
    def local_diffusivity(self):
        return self.inner.local_diffusivity

    @property
    def integrable(self):
        return self.inner.integrable

    def __repr__(self):
        return f"LaplaceOnly({self.inner!r})"


class JeffreysSum(kernels.Jeffreys):
    """Not of type Jeffreys: the exponential-sum route (K^ = D - Dk/(s + a) from the sum)."""


@dataclass(frozen=True, repr=False)
class Clock(MemoryKernel):
    """A kernel with a time change theta = c t^alpha: the heat equation of unit diffusivity in theta."""

    c: float
    alpha: float

    def regular(self, t):
        return np.zeros_like(np.asarray(t, dtype=float))

    @property
    def time_change(self):
        return lambda t: self.c * np.asarray(t, dtype=float) ** self.alpha


@dataclass(frozen=True, repr=False)
class Cattaneo(MemoryKernel):
    """K = (D/tau) e^{-t/tau}, no local part: the telegraph equation (fronts at +-sqrt(D/tau) t)."""

    D: float
    tau: float

    def regular(self, t):
        return self.D / self.tau * np.exp(-np.asarray(t, dtype=float) / self.tau)

    def exponential_sum(self):
        return kernels.ExponentialSum(np.array([self.D / self.tau]), np.array([1.0 / self.tau]))


@dataclass(frozen=True, repr=False)
class RegularOnly(MemoryKernel):
    """A kernel known only in time: no closed form, sum or transform."""

    D: float

    def regular(self, t):
        return -self.D * np.exp(-np.asarray(t, dtype=float))

    @property
    def local_diffusivity(self):
        return self.D


def occupation_moments(t, k, beta):
    """E tau, E tau^2 of the time spent mobile by a stationary two-state chain seen mobile at t
    (Van Loan's block exponential, as in test_nongaussian)."""
    Q = np.array([[-k, k], [k * beta, -k * beta]])
    V = np.diag([1.0, 0.0])
    Z = np.zeros((2, 2))
    E = expm(np.block([[Q, V, Z], [Z, Q, V], [Z, Z, Q]]) * t)
    pi0 = np.array([beta, 1.0]) / (1.0 + beta)
    p, m1, m2 = (pi0 @ E[:2, :2])[0], (pi0 @ E[:2, 2:4])[0], 2.0 * (pi0 @ E[:2, 4:])[0]
    return m1 / p, m2 / p


JEFFREYS = [(1.0, 1.0, 0.1), (0.7, 2.0, 1 / 9), (1.0, 10.0, 5.0), (2.0, 0.1, 0.01), (1.0, 1.0, 100.0)]
ALPHAS = [0.3, 0.5, 0.8]


def _times(rate):
    return np.geomspace(1e-3, 1e3, 37) / rate


# -- closed forms against the inversion -------------------------------------------------


@pytest.mark.parametrize("D, k, beta", JEFFREYS)
def test_jeffreys_closed_form_against_both_inversions(D, k, beta):
    """t over six decades of 1/a: <x^4> to 1e-9 relative, alpha_2 to 1e-8 absolute and within the
    documented 1e-10 (1 + alpha_2), by the Laplace route and by the exponential-sum route."""
    t = _times(k * (1 + beta))
    j = kernels.Jeffreys(D, k, beta)
    fourth, a2 = A.fourth_kernel(j, t), A.alpha2_kernel(j, t)
    assert np.allclose(a2, A.alpha2_two_state(t, k=k, beta=beta, species="mobile"), rtol=0, atol=0)
    for other in (LaplaceOnly(j), JeffreysSum(D, k, beta)):
        assert np.max(np.abs(A.fourth_kernel(other, t) / fourth - 1)) <= 1e-9
        err = np.abs(A.alpha2_kernel(other, t) - a2)
        assert np.max(err) <= 1e-8 and np.all(err <= 1e-10 * (1 + a2))


@pytest.mark.parametrize("D, k, beta", JEFFREYS[:3])
def test_jeffreys_fourth_is_the_two_state_occupation_moment(D, k, beta):
    """<x^4> = 12 D^2 E tau^2 of the mobile grains; the closed form's own alpha_2 is alpha2_two_state's."""
    t = _times(k * (1 + beta))[::4]
    ref = np.array([12 * D**2 * occupation_moments(ti, k, beta)[1] for ti in t])
    fourth = A.fourth_kernel(kernels.Jeffreys(D, k, beta), t)
    assert np.max(np.abs(fourth / ref - 1)) < 1e-9
    msd = A.msd_jeffreys(t, D=D, k=k, beta=beta)
    assert np.allclose(fourth / (3 * msd**2) - 1, A.alpha2_two_state(t, k=k, beta=beta, species="mobile"),
                       rtol=0, atol=1e-13)


@pytest.mark.parametrize("alpha", ALPHAS)
def test_power_law_closed_form_against_the_inversion(alpha):
    t = _times(1.0)
    p = kernels.PowerLaw(0.7, alpha)
    fourth = A.fourth_kernel(p, t)
    assert np.allclose(fourth, 24 * 0.7**2 * t ** (2 * alpha) / math.gamma(1 + 2 * alpha), rtol=1e-13, atol=0)
    assert np.max(np.abs(A.fourth_kernel(LaplaceOnly(p), t) / fourth - 1)) <= 1e-9
    a2 = A.alpha2_kernel(p, t)
    assert np.all(a2 == A.alpha2_fractional(alpha))
    assert np.max(np.abs(A.alpha2_kernel(LaplaceOnly(p), t) - a2)) <= 1e-8


def test_fickian_closed_form_against_the_inversion():
    t = _times(1.0)
    f = kernels.Fickian(0.3)
    fourth = A.fourth_kernel(f, t)
    assert np.allclose(fourth, 12 * 0.09 * t**2, rtol=1e-14, atol=0)
    assert np.all(A.alpha2_kernel(f, t) == 0)

    class FickianSum(kernels.Fickian):
        """Not of type Fickian: an empty exponential sum."""

    for other in (LaplaceOnly(f), FickianSum(0.3)):
        assert np.max(np.abs(A.fourth_kernel(other, t) / fourth - 1)) <= 1e-9
        assert np.max(np.abs(A.alpha2_kernel(other, t))) <= 1e-10


# -- renewal kernels against the renewal structure ----------------------------------------


D, K = 1.0, 5.0
GAMMA_BED = residence.Gamma(0.5, 0.3)
TEMPERED = kernels.Tempered(D, K, 0.6, 0.05, 5.0)


@pytest.mark.parametrize("kernel", [kernels.MobileImmobile(D, K, GAMMA_BED), TEMPERED], ids=["gamma", "tempered"])
def test_renewal_kernels_against_renewal_moments(kernel):
    """The field is the mobile grains at equilibrium; all grains spread as 2 D_F t."""
    t = np.geomspace(1e-3, 1e3, 19) * kernel.bed.mean
    ref = A.alpha2_renewal(t, D=D, k=K, bed=kernel.bed, observer="mobile", start="equilibrium")
    assert np.max(np.abs(A.alpha2_kernel(kernel, t) - ref)) <= 1e-10 * (1 + np.max(ref))
    mass, second, fourth = A.renewal_moments(t, D=D, k=K, bed=kernel.bed, observer="mobile")
    assert np.max(np.abs(A.fourth_kernel(kernel, t) / (fourth / mass) - 1)) <= 1e-10
    msd, a2 = A.kernel_moments(kernel, t, observer="all")
    assert np.max(np.abs(msd / (2 * kernel.D_F * t) - 1)) <= 1e-10
    ref_all = A.alpha2_renewal(t, D=D, k=K, bed=kernel.bed, observer="all", start="equilibrium")
    assert np.max(np.abs(a2 - ref_all)) <= 1e-10 * (1 + np.max(ref_all))
    assert np.max(np.abs(ref_all - ref)) > 0.5  # the two observers differ: the comparisons can tell them apart


def test_exponential_bed_is_jeffreys():
    beta = 0.25
    j = kernels.Jeffreys(D, K, beta)
    m = kernels.MobileImmobile(D, K, residence.Exponential(1 / (K * beta)))
    t = _times(K * (1 + beta))
    assert np.max(np.abs(A.fourth_kernel(m, t) / A.fourth_kernel(j, t) - 1)) <= 1e-9
    assert np.max(np.abs(A.alpha2_kernel(m, t) - A.alpha2_kernel(j, t))) <= 1e-9
    for observer in ("mobile", "all"):
        (m1, a1), (m2, a2) = A.kernel_moments(m, t, observer=observer), A.kernel_moments(j, t, observer=observer)
        assert np.max(np.abs(m1 / m2 - 1)) <= 1e-9 and np.max(np.abs(a1 - a2)) <= 1e-9
    msd, a2 = A.kernel_moments(j, t, observer="all")
    assert np.allclose(msd, 2 * j.D_F * t, rtol=1e-14) and np.allclose(a2, 2 / beta * ((K * (1 + beta) * t) - 1 + np.exp(
        -K * (1 + beta) * t)) / (K * (1 + beta) * t) ** 2, rtol=1e-8)


# -- time changes ---------------------------------------------------------------------------


def _check_clock(kernel, c, alpha):
    t = np.array([0.0, 1e-3, 0.5, 2.0, 1e3])
    theta = c * t**alpha
    assert np.allclose(A.msd_kernel(kernel, t), 2 * theta, rtol=1e-15, atol=0)
    assert np.allclose(A.fourth_kernel(kernel, t), 12 * theta**2, rtol=1e-15, atol=0)
    assert np.all(A.alpha2_kernel(kernel, t) == 0)
    for observer in ("mobile", "all"):
        msd, a2 = A.kernel_moments(kernel, t, observer=observer)
        assert np.allclose(msd, 2 * theta, rtol=1e-15, atol=0) and np.all(a2 == 0)


def test_time_change_is_gaussian_in_its_clock():
    _check_clock(Clock(0.4, 0.7), 0.4, 0.7)


def test_gaussian_anomalous_kernel():
    cls = getattr(kernels, "GaussianAnomalous", None)
    if cls is None:
        pytest.skip("memdiff.kernels.GaussianAnomalous is not there yet")
    _check_clock(cls(0.4, 1.3), 0.4, 1.3)


# -- t = 0 -------------------------------------------------------------------------------------


def test_limits_at_time_zero():
    t = np.array([0.0, 1e-7])
    j = kernels.Jeffreys(1.0, 2.0, 0.5)
    cases = [(j, 0.0), (kernels.PowerLaw(1.0, 0.5), A.alpha2_fractional(0.5)), (kernels.Fickian(1.0), 0.0),
             (JeffreysSum(1.0, 2.0, 0.5), 0.0), (LaplaceOnly(j), 0.0), (kernels.MobileImmobile(D, K, GAMMA_BED), 0.0),
             (TEMPERED, 0.0), (Cattaneo(1.0, 0.5), -2 / 3)]
    for kernel, limit in cases:
        assert A.fourth_kernel(kernel, t)[0] == 0 and A.msd_kernel(kernel, t)[0] == 0
        a2 = A.alpha2_kernel(kernel, t)
        assert a2[0] == limit and a2[1] == pytest.approx(limit, abs=1e-5), kernel
    # the power law seen only through its transform states no s -> inf behaviour: NaN, not a guess
    assert np.isnan(A.alpha2_kernel(LaplaceOnly(kernels.PowerLaw(1.0, 0.5)), t)[0])
    # all grains at equilibrium: the resting fraction has not moved, alpha_2 -> 1/beta = k mean
    assert A.kernel_moments(j, t, observer="all")[1][0] == pytest.approx(2.0, rel=1e-14)
    m = kernels.MobileImmobile(D, K, GAMMA_BED)
    msd, a2 = A.kernel_moments(m, t, observer="all")
    assert msd[0] == 0 and a2[0] == K * GAMMA_BED.mean and a2[1] == pytest.approx(K * GAMMA_BED.mean, rel=1e-5)
    h = kernels.HeavyTailed(1.0, 2.0, 0.6, 0.1)
    msd, a2 = A.kernel_moments(h, t, observer="mobile")
    assert msd[0] == 0 and a2[0] == 0 and abs(a2[1]) < 1e-5


# -- particle simulators (the point) ------------------------------------------------------------


def zscores(sample, species, msd, a2):
    m = sample.moments(species)
    return (m.msd - msd) / m.msd_stderr, (m.alpha2 - a2) / m.alpha2_stderr


def assert_within(case, z):
    worst = float(np.max(np.abs(np.concatenate(z))))
    RESULTS[case] = worst
    assert worst < Z_MAX, (case, z)


def test_two_state_grains_for_both_observers():
    """particles.two_state at equilibrium: the layer's grains are the Jeffreys field, all grains are
    2 D_F t with alpha_2 = (2/beta) F(at); the field's alpha_2 for all grains is rejected."""
    Dj, kj, beta = 1.0, 2.0, 0.5
    j = kernels.Jeffreys(Dj, kj, beta)
    t = np.array([0.05, 0.3, 1.0, 3.0]) / (kj * (1 + beta))
    sample = particles.two_state(60_000, D=Dj, k=kj, beta=beta, t=t, L=math.inf, seed=11)
    for observer in ("mobile", "all"):
        assert_within(f"two_state {observer}", zscores(sample, observer, *A.kernel_moments(j, t, observer=observer)))
    msd, _ = A.kernel_moments(j, t, observer="all")
    _, wrong = zscores(sample, "all", msd, A.alpha2_kernel(j, t))
    assert np.min(np.abs(wrong)) > 2 * Z_MAX


@pytest.mark.parametrize("kernel", [kernels.MobileImmobile(D, K, GAMMA_BED), TEMPERED], ids=["gamma", "tempered"])
def test_renewal_grains_for_both_observers(kernel):
    t = np.array([0.1, 0.5, 2.0, 8.0]) * kernel.bed.mean
    sample = particles.renewal(40_000, D=D, k=K, bed=kernel.bed, t=t, L=math.inf, start="equilibrium", seed=5)
    for observer in ("mobile", "all"):
        assert_within(f"renewal {kernel.name} {observer}",
                      zscores(sample, observer, *A.kernel_moments(kernel, t, observer=observer)))
    # the field (the layer's alpha_2) is not what all grains show
    _, wrong = zscores(sample, "all", *A.kernel_moments(kernel, t, observer="mobile"))
    assert np.max(np.abs(wrong)) > 2 * Z_MAX


def test_heavy_tailed_grains_from_a_mobile_start():
    """No equilibrium: all grains started in the layer are the field; the grains in the layer at t
    are not (renewal_moments from the mobile start)."""
    h = kernels.HeavyTailed(1.0, 2.0, 0.6, 0.1)
    t = np.array([0.2, 1.0, 5.0])
    sample = particles.renewal(40_000, D=h.D, k=h.k, bed=h.bed, t=t, L=math.inf, start="mobile", seed=8)
    field = (A.msd_kernel(h, t), A.alpha2_kernel(h, t))
    assert_within("heavy_tailed all", zscores(sample, "all", *A.kernel_moments(h, t, observer="all")))
    assert np.array_equal(A.kernel_moments(h, t, observer="all")[1], field[1])
    assert_within("heavy_tailed mobile", zscores(sample, "mobile", *A.kernel_moments(h, t, observer="mobile")))
    _, wrong = zscores(sample, "mobile", *field)
    assert np.max(np.abs(wrong)) > 2 * Z_MAX


def test_ctrw_tends_to_the_power_law_field():
    """alpha_2 of the CTRW is the field's alpha2_fractional + Gamma(1+alpha)(tau/t)^alpha: the sample
    agrees with alpha2_ctrw at every t, and with the field once the correction is below its errors."""
    alpha, tau = 0.5, 1e-4
    p = kernels.PowerLaw(1.0, alpha)
    t = np.array([1e-3, 0.03, 1.0])
    sample = particles.ctrw(40_000, alpha=alpha, D_alpha=1.0, t=t, L=math.inf, tau=tau, seed=3)
    msd, a2 = A.kernel_moments(p, t)
    ctrw = A.alpha2_ctrw(t, alpha=alpha, tau=tau)
    assert_within("ctrw", zscores(sample, "all", msd, ctrw))
    assert np.allclose(ctrw - a2, math.gamma(1 + alpha) * (tau / t) ** alpha, rtol=1e-12)
    m = sample.moments()
    z_field = (m.alpha2 - a2) / m.alpha2_stderr
    assert abs(z_field[-1]) < Z_MAX and abs(z_field[0]) > Z_MAX  # the field at t = 1e4 tau, not at 10 tau


# -- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call, exc, pattern",
    [
        (lambda: A.kernel_moments(kernels.Fickian(1.0), 1.0, observer="bed"), ValueError,
         r"observer must be one of 'mobile', 'all', got 'bed'"),
        (lambda: A.kernel_moments("jeffreys", 1.0), TypeError, "kernel must be a MemoryKernel, got 'jeffreys'"),
        (lambda: A.fourth_kernel(None, 1.0), TypeError, "kernel must be a MemoryKernel"),
        (lambda: A.alpha2_kernel(kernels.Fickian(1.0), -1.0), ValueError, "t must be >= 0, got -1.0"),
        (lambda: A.kernel_moments(Cattaneo(1.0, 1.0), 1.0, observer="all"), ValueError,
         "observer='all' needs a microscopic model behind the kernel"),
        (lambda: A.fourth_kernel(RegularOnly(1.0), 1.0), ValueError, "implement MemoryKernel.laplace"),
    ],
)
def test_bad_input(call, exc, pattern):
    with pytest.raises(exc, match=pattern):
        call()
