"""Laplace-exact references (memdiff.exact.laplace_modes, pulse, invert_laplace) against references
computed without them: the two-species closed form, the Mittag-Leffler modes, e^{-mu D t}, mpmath's
30-digit Talbot inversion, and the exact finite series of a deterministic bed time."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import mpmath as mp
import numpy as np
import pytest
from scipy.special import erfc, gammainc, gammaln

from memdiff import Grid, exact
from memdiff.kernels import Fickian, Jeffreys, MemoryKernel, PowerLaw

TIMES = np.logspace(-4, 2, 61)
TOL = 1e-10


# --- kernels defined here: mobile-immobile renewal K^ = D/(1 + k Phi_b^) (DESIGN.md §6) -----------


class _Renewal(MemoryKernel):
    """K^(s) = D/(1 + k Phi^(s)) for a bed survival transform Phi^ given by the subclass."""

    @property
    def local_diffusivity(self) -> float:
        return self.D

    def regular(self, t):  # not needed here: only the transform is used
        raise NotImplementedError

    def laplace(self, s):
        s = np.asarray(s, dtype=complex)
        return self.D / (1.0 + self.k * self.phi(s))

    def laplace_mp(self, s):
        return self.D / (1 + self.k * self.phi_mp(s))


@dataclass(frozen=True, repr=False)
class GammaBed(_Renewal):
    """Gamma law of shape a <= 1 (completely monotone survival), scale theta."""

    D: float
    k: float
    a: float
    theta: float

    def phi(self, s):
        return -np.expm1(-self.a * np.log1p(s * self.theta)) / s

    def phi_mp(self, s):
        return (1 - (1 + s * self.theta) ** (-self.a)) / s


@dataclass(frozen=True, repr=False)
class MittagLefflerBed(_Renewal):
    """Survival E_gamma(-(t/tau)^gamma): Phi^ = s^(gamma-1)/(s^gamma + tau^-gamma) (infinite mean)."""

    D: float
    k: float
    gamma: float
    tau: float

    def phi(self, s):
        return s ** (self.gamma - 1.0) / (s**self.gamma + self.tau ** (-self.gamma))

    def phi_mp(self, s):
        return s ** (self.gamma - 1) / (s**self.gamma + mp.mpf(self.tau) ** (-self.gamma))


@dataclass(frozen=True, repr=False)
class DeterministicBed(_Renewal):
    """Every bed stay lasts tau: Phi^ = (1 - e^(-s tau))/s, which grows in the left half-plane."""

    D: float
    k: float
    tau: float
    laplace_delayed = True

    def phi(self, s):
        return -np.expm1(-s * self.tau) / s


class NoTransform(MemoryKernel):
    def regular(self, t):
        return np.zeros_like(np.asarray(t, dtype=float))


def deterministic_bed_mode(mu, t, *, D, k, tau):
    r"""The mobile mode of a band tagged in equilibrium, bed time exactly tau: with c = mu D + k,
    m^ = (1 + k Phi^)/(s + c - k e^{-s tau}) = (1 + k Phi^) sum_n k^n e^{-n s tau}/(s + c)^(n+1), i.e.

    m(t) = sum_{n tau < t} k^n [g_n(t - n tau) + k (G_n(t - n tau) - G_n(t - (n+1) tau))],
    g_n(u) = u^n e^{-cu}/n!, G_n(u) = P(n+1, cu)/c^(n+1) (0 for u <= 0): positive terms only."""
    c = mu * D + k
    out, n = 0.0, 0
    while n * tau < t:
        u = t - n * tau
        out += math.exp(n * math.log(k) + (n * math.log(u) if n else 0.0) - c * u - gammaln(n + 1))
        lower = gammainc(n + 1, c * (u - tau)) if u > tau else 0.0
        window = gammainc(n + 1, c * u) - lower
        if window > 0:
            out += math.exp((n + 1) * math.log(k) + math.log(window) - (n + 1) * math.log(c))
        n += 1
    return out


def deterministic_bed_mode_mp(mu, t, *, D, k, tau):
    """The same series in mpmath (30 digits)."""
    with mp.workdps(30):
        mu, t, D, k, tau = (mp.mpf(v) for v in (mu, t, D, k, tau))
        c = mu * D + k
        out, n = mp.mpf(0), 0
        while n * tau < t:
            u = t - n * tau
            G = [mp.gammainc(n + 1, 0, c * v, regularized=True) / c ** (n + 1) if v > 0 else 0 for v in (u, u - tau)]
            out += k**n * (u**n * mp.exp(-c * u) / mp.factorial(n) + k * (G[0] - G[1]))
            n += 1
        return out


# --- Jeffreys: the c_d mode of the equilibrium band is the memory-flux mode ------------------------

MU_JEFFREYS = np.concatenate([[0.0], np.logspace(-3, 6, 46), Grid(40).laplacian_eigenvalues()[1:]])


@pytest.mark.parametrize("beta, Da", [(0.1, 0.05), (1.0 / 9.0, 5e-3), (1.0, 1.0), (9.0, 0.5), (0.5, 20.0)])
def test_jeffreys_modes_match_the_two_species_closed_form(beta, Da):
    # D = 1, k = 1/Da: a band tagged in equilibrium, a0 = beta/(1+beta), b0 = 1/(1+beta); m = a/a0
    got = exact.laplace_modes(Jeffreys(1.0, 1.0 / Da, beta), MU_JEFFREYS, TIMES)
    a, _ = exact.two_species_modes(MU_JEFFREYS[None, :], TIMES[:, None], beta / (1 + beta), 1 / (1 + beta),
                                   beta=beta, Da=Da)
    assert np.max(np.abs(got - a * (1 + beta) / beta)) <= TOL


def test_jeffreys_modes_with_dimensions():
    # dm/dt = -mu D m - k m + k beta b: in units of 1/k it is the two-species system with Da = 1,
    # x = mu D/k, T = k t
    D, k, beta = 2.5, 3.0, 0.4
    mu = np.logspace(-2, 4, 25)
    got = exact.laplace_modes(Jeffreys(D, k, beta), mu, TIMES)
    a, _ = exact.two_species_modes(mu[None, :] * D / k, k * TIMES[:, None], beta / (1 + beta), 1 / (1 + beta),
                                   beta=beta, Da=1.0)
    assert np.max(np.abs(got - a * (1 + beta) / beta)) <= TOL


@pytest.mark.parametrize("L", [1.0, 2.5])
def test_pulse_of_jeffreys_is_the_two_species_cd(L):
    beta, ell = 0.25, 0.3
    D, k = 1.3, 7.0  # two_species_pulse is dimensionless: Z = z/L, T = D t/L^2, Da = D/(k L^2)
    z = np.linspace(-L, L, 57)
    t = np.array([0.0, 1e-4, 3e-3, 0.05, 0.4, 3.0])
    got = exact.pulse(Jeffreys(D, k, beta), z, t, ell=ell * L, L=L)
    ref = exact.two_species_pulse(z / L, D * t / L**2, beta=beta, Da=D / (k * L**2), ell=ell).cd
    assert got.shape == (t.size, z.size)
    assert np.max(np.abs(beta / (1 + beta) * got / (1 / L) - ref)) <= TOL


def test_pulse_shapes_follow_t_and_z():
    kernel = Jeffreys(1.0, 20.0, 0.1)
    assert exact.pulse(kernel, 0.2, 0.1, ell=0.5).shape == ()
    assert exact.pulse(kernel, np.zeros((2, 3)), [0.1, 0.2], ell=0.5).shape == (2, 2, 3)
    sigma = exact.pulse(kernel, [0.0, 0.9], [0.0], ell=0.5, sigma=True)
    raw = exact.pulse(kernel, [0.0, 0.9], [0.0], ell=0.5)
    assert np.all(np.abs(sigma - raw) > 1e-6)  # the sigma factors change the partial sum of the band


# --- power law: Mittag-Leffler ----------------------------------------------------------------------


@pytest.mark.parametrize("alpha", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("D_alpha", [1.0, 0.3])
def test_power_law_modes_match_mittag_leffler(alpha, D_alpha):
    mu = np.concatenate([[0.0], np.logspace(-3, 6, 40)])
    got = exact.laplace_modes(PowerLaw(D_alpha, alpha), mu, TIMES)
    ref = exact.fractional_modes(mu[None, :], TIMES[:, None], alpha=alpha, D_alpha=D_alpha)
    assert np.max(np.abs(got - ref)) <= TOL


def test_power_law_modes_keep_their_relative_accuracy_for_large_mu():
    # m ~ t^-alpha/(mu D_alpha Gamma(1-alpha)): algebraically small, still resolved
    mu = np.array([1e8, 1e12, 1e16])
    got = exact.laplace_modes(PowerLaw(1.0, 0.5), mu, TIMES)
    ref = exact.fractional_modes(mu[None, :], TIMES[:, None], alpha=0.5)
    assert np.max(np.abs(got - ref) / ref) <= 1e-12


@pytest.mark.parametrize("alpha", [0.1, 0.5, 0.9])
def test_pulse_of_power_law_is_the_fractional_pulse(alpha):
    z = np.linspace(-1, 1, 41)
    t = np.array([1e-4, 0.01, 1.0, 50.0])
    got = exact.pulse(PowerLaw(0.7, alpha), z, t, ell=0.4)
    ref = exact.fractional_pulse(z, t, alpha=alpha, D_alpha=0.7, ell=0.4)
    assert np.max(np.abs(got - ref)) <= TOL


# --- Fickian, and modes far below what a sum can resolve ---------------------------------------------


def test_fickian_modes_are_exponentials_down_to_zero():
    D = 0.8
    mu = np.concatenate([[0.0], np.logspace(-3, 300, 80), [np.finfo(float).max]])
    got = exact.laplace_modes(Fickian(D), mu, TIMES)
    with np.errstate(over="ignore", under="ignore"):
        ref = np.exp(-np.outer(TIMES, mu * D))
    assert np.all(np.isfinite(got))
    assert np.all((got >= 0) & (got <= 1))
    assert np.max(np.abs(got - ref)) <= 1e-14
    # entries the sums cannot resolve are returned as 0, not as rounding noise of either sign
    assert np.all(got[ref < 1e-300] == 0.0)


def test_t_zero_and_mu_zero_are_exactly_one():
    for kernel in (Jeffreys(1.0, 3.0, 0.2), PowerLaw(1.0, 0.3), DeterministicBed(1.0, 2.0, 1.5)):
        m = exact.laplace_modes(kernel, [0.0, 1.0, 1e4], [0.0, 0.5])
        assert np.all(m[0] == 1.0) and np.all(m[:, 0] == 1.0)
        assert np.all(m[1, 1:] < 1.0)


def test_jeffreys_modes_are_positive_and_decreasing():
    # the Jeffreys mode is a positive combination of decaying exponentials
    t = np.logspace(-4, 2, 200)
    mu = np.logspace(-2, 5, 30)
    m = exact.laplace_modes(Jeffreys(1.0, 20.0, 0.1), mu, t)
    assert np.all(m >= 0.0)
    assert np.all(m[m != 0] > 0.0)
    assert np.all(m[m > 1e-13] > 0)
    assert np.all(np.diff(m, axis=0) <= 1e-15)
    assert np.all(np.diff(m, axis=1) <= 1e-15)  # and decreasing in mu


# --- renewal kernels against mpmath ---------------------------------------------------------------


def _talbot(kernel, mu, t):
    with mp.workdps(30):
        return float(mp.invertlaplace(lambda s: 1 / (s + mu * kernel.laplace_mp(s)), t, method="talbot"))


@pytest.mark.parametrize("kernel", [GammaBed(1.0, 2.0, 0.5, 0.7), MittagLefflerBed(1.0, 1.5, 0.6, 1.3)])
def test_renewal_kernels_match_mpmath_talbot(kernel):
    mu = [0.7, 25.0]
    t = [1e-3, 0.05, 1.0, 20.0]
    got = exact.laplace_modes(kernel, mu, t)
    ref = np.array([[_talbot(kernel, m, tt) for m in mu] for tt in t])
    assert np.max(np.abs(got - ref)) <= TOL


def test_the_deterministic_bed_series_is_right():
    # two independent references for the delayed kernel: the series in doubles and in mpmath, and
    # mpmath's de Hoog inversion where the mode is smooth (t away from n tau)
    D, k, tau = 1.0, 2.0, 1.5
    kernel = DeterministicBed(D, k, tau)
    for mu, t in [(1.69, 0.5), (0.3, 2.2), (10.0, 4.0)]:
        series = deterministic_bed_mode_mp(mu, t, D=D, k=k, tau=tau)
        with mp.workdps(30):
            dehoog = mp.invertlaplace(lambda s, mu=mu: 1 / (s + mu * D / (1 + k * (1 - mp.exp(-s * tau)) / s)), t,
                                      method="dehoog")
        assert abs(series - dehoog) < 1e-8
        assert abs(deterministic_bed_mode(mu, t, D=D, k=k, tau=tau) - float(series)) < 1e-14
    assert kernel.laplace_delayed


def test_the_design_notes_value_is_talbots_artefact():
    # DESIGN.md §6: D = 1, k = 2, tau = 1.5, q = 1.3, t = 3: "0.07511 from 30-digit Talbot" is the
    # mobile amplitude m0 m(t), m0 = 1/(1 + k tau) = 1/4 (equilibrium start). Talbot's contour
    # misses the poles of the delayed transform off the real axis: the exact value is 0.0750447
    D, k, tau, q, t = 1.0, 2.0, 1.5, 1.3, 3.0
    m0 = 1.0 / (1.0 + k * tau)
    with mp.workdps(30):
        F = lambda s: 1 / (s + q**2 * D / (1 + k * (1 - mp.exp(-s * tau)) / s))  # noqa: E731
        talbot = float(mp.invertlaplace(F, t, method="talbot"))
    series = float(deterministic_bed_mode_mp(q**2, t, D=D, k=k, tau=tau))
    assert round(m0 * talbot, 5) == 0.07511
    assert round(m0 * series, 7) == 0.0750447
    with pytest.warns(RuntimeWarning, match="did not settle"):  # t = 2 tau: m''' jumps there
        got = exact.laplace_modes(DeterministicBed(D, k, tau), q**2, t)
    assert abs(m0 * got[0, 0] - m0 * series) <= 1e-8
    with pytest.raises(ValueError, match="delayed"):
        exact.laplace_modes(DeterministicBed(D, k, tau), q**2, t, method="contour")


MU_DELAYED = np.array([1e-3, 0.3, 1.69, 10.0, 300.0, 1e4])
SMOOTH_TIMES = np.concatenate([np.logspace(-4, 0, 9), [2.2, 3.7, 7.0, 20.3, 55.1, 100.0]])  # >= 0.2 from n tau


def test_deterministic_bed_modes_match_the_series_away_from_n_tau():
    D, k, tau = 1.0, 2.0, 1.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the sums settle there
        got = exact.laplace_modes(DeterministicBed(D, k, tau), MU_DELAYED, SMOOTH_TIMES)
    ref = np.array([[deterministic_bed_mode(mu, t, D=D, k=k, tau=tau) for mu in MU_DELAYED] for t in SMOOTH_TIMES])
    assert np.max(np.abs(got - ref)) <= 1e-12


@pytest.mark.parametrize("n, bound", [(1, 1e-4), (2, 1e-7), (3, 1e-10)])
def test_deterministic_bed_modes_at_n_tau_are_flagged(n, bound):
    # at t = n tau the mode's n-th derivative (of the equilibrium start: (n+1)-th) jumps: the
    # series converges slowly there, and says so
    D, k, tau = 1.0, 2.0, 1.5
    t = n * tau
    with pytest.warns(RuntimeWarning, match="did not settle"):
        got = exact.laplace_modes(DeterministicBed(D, k, tau), MU_DELAYED, t)
    ref = np.array([deterministic_bed_mode(mu, t, D=D, k=k, tau=tau) for mu in MU_DELAYED])
    assert np.max(np.abs(got[0] - ref)) <= bound


def test_bromwich_method_on_a_smooth_kernel():
    beta, Da = 0.1, 0.05
    mu = np.array([0.0, 1e-2, 1.0, 30.0, 1e3, 1e5])
    t = np.logspace(-4, 2, 13)
    got = exact.laplace_modes(Jeffreys(1.0, 1.0 / Da, beta), mu, t, method="bromwich")
    a, _ = exact.two_species_modes(mu[None, :], t[:, None], beta / (1 + beta), 1 / (1 + beta), beta=beta, Da=Da)
    assert np.max(np.abs(got - a * (1 + beta) / beta)) <= 1e-12


# --- invert_laplace -----------------------------------------------------------------------------


@pytest.mark.parametrize("delayed", [False, True])
def test_invert_laplace_of_known_pairs(delayed):
    t = np.logspace(-4, 2, 25)

    def F(s):  # e^{-t}, erfc(1/(2 sqrt t)), t, with a trailing shape (3,)
        return np.stack([1 / (s + 1), np.exp(-np.sqrt(s)) / s, 1 / s**2], axis=-1)

    got = exact.invert_laplace(F, t, delayed=delayed)
    assert got.shape == (t.size, 3)
    assert np.max(np.abs(got[:, 0] - np.exp(-t))) <= 1e-13
    assert np.max(np.abs(got[:, 1] - erfc(0.5 / np.sqrt(t)))) <= 1e-13
    assert np.max(np.abs(got[:, 2] / t - 1)) <= 1e-12
    assert exact.invert_laplace(lambda s: 1 / (s + 1), 0.5, delayed=delayed).shape == ()
    assert exact.invert_laplace(lambda s: np.ones(s.shape + (2, 2)) / s[:, None, None], [1.0], delayed=delayed).shape \
        == (1, 2, 2)


def test_invert_laplace_of_a_delay():
    # f = e^{-(t-1)} for t > 1, 0 before: a jump at t = 1, resolved away from it
    t = np.array([0.3, 0.6, 1.7, 2.5, 10.0])
    got = exact.invert_laplace(lambda s: np.exp(-s) / (s + 1), t, delayed=True)
    assert np.max(np.abs(got - np.where(t > 1, np.exp(-(t - 1)), 0.0))) <= 1e-10


# --- arguments ----------------------------------------------------------------------------------


def test_arguments_are_checked():
    kernel = Jeffreys(1.0, 2.0, 0.5)
    with pytest.raises(ValueError, match="mu must be >= 0, got -1.0"):
        exact.laplace_modes(kernel, [-1.0, 2.0], 1.0)
    with pytest.raises(ValueError, match="mu must be a scalar or 1-D"):
        exact.laplace_modes(kernel, np.ones((2, 2)), 1.0)
    with pytest.raises(ValueError, match="t must be >= 0, got -0.5"):
        exact.laplace_modes(kernel, 1.0, -0.5)
    with pytest.raises(ValueError, match=r"t must be 0 or in \[1e-100, 1e\+100\]"):
        exact.laplace_modes(kernel, 1.0, 1e-200)
    with pytest.raises(ValueError, match="has no Laplace transform"):
        exact.laplace_modes(NoTransform(), 1.0, 1.0)
    with pytest.raises(TypeError, match="MemoryKernel"):
        exact.laplace_modes("jeffreys", 1.0, 1.0)
    with pytest.raises(ValueError, match="method must be None or one of"):
        exact.laplace_modes(kernel, 1.0, 1.0, method="talbot")
    with pytest.raises(ValueError, match=r"z must lie in \[-L, L\] = \[-2, 2\], got 2.5"):
        exact.pulse(kernel, [0.0, 2.5], 1.0, ell=0.5, L=2.0)
    with pytest.raises(ValueError, match=r"ell must be a finite number in \(0, 2\]"):
        exact.pulse(kernel, 0.0, 1.0, ell=2.5, L=2.0)
    with pytest.raises(ValueError, match="L must be a finite number > 0"):
        exact.pulse(kernel, 0.0, 1.0, ell=0.5, L=0.0)
    with pytest.raises(ValueError, match="t must be > 0"):
        exact.invert_laplace(lambda s: 1 / s, [0.0, 1.0])
    with pytest.raises(TypeError, match="F must be a callable"):
        exact.invert_laplace(3.0, 1.0)
    with pytest.raises(FloatingPointError, match="not finite"):
        exact.invert_laplace(lambda s: np.full(s.shape, np.nan + 0j), 1.0)


# --- the library's own residence-time kernels against 30-digit mpmath -------------------------------


def test_tempered_kernel_modes_match_mpmath_talbot():
    """kernels.Tempered (memdiff.residence.TemperedPowerLaw) against the tempered Mittag-Leffler
    transform written out in mpmath: psi^(s) = psi_ML(s + lam)/psi_ML(lam), psi_ML = 1/(1 + (tau s)^g)."""
    from memdiff import kernels

    D, k, g, tau, cutoff = 1.0, 3.0, 0.6, 0.2, 5.0
    kern = kernels.Tempered(D, k, g, tau, cutoff)
    lam = 1 / mp.mpf(cutoff)

    def K_mp(s):
        psi_ml = lambda x: 1 / (1 + (tau * x) ** g)
        phi = (1 - psi_ml(s + lam) / psi_ml(lam)) / s
        return D / (1 + k * phi)

    mu, t = [0.7, 25.0], [1e-3, 0.05, 1.0, 20.0]
    got = exact.laplace_modes(kern, mu, t)
    with mp.workdps(30):
        ref = np.array([[float(mp.invertlaplace(lambda s, m=m: 1 / (s + m * K_mp(s)), tt, method="talbot")) for m in mu]
                        for tt in t])
    assert np.max(np.abs(got - ref)) <= TOL


@pytest.mark.filterwarnings("ignore:the Fourier-series:RuntimeWarning")
def test_empirical_kernel_modes_match_mpmath_dehoog():
    """kernels.MobileImmobile with an Empirical bed (atoms: the Bromwich line) against mpmath's de Hoog
    inversion at 30 digits of Phi^ = mean_i (1 - e^{-s tau_i})/s, at times away from sums of the atoms."""
    from memdiff import kernels, residence

    taus = [0.3, 0.5, 0.9]
    D, k = 1.0, 2.0
    kern = kernels.MobileImmobile(D, k, residence.Empirical(taus))

    def K_mp(s):
        phi = sum((1 - mp.exp(-s * tt)) / s for tt in taus) / len(taus)
        return D / (1 + k * phi)

    mu, t = [0.7, 5.0], [0.13, 0.42, 0.7]  # sums of atoms: 0.3, 0.5, 0.6, 0.8, 0.9, ...; 0.1 or more away
    got = exact.laplace_modes(kern, mu, t)
    with mp.workdps(30):
        ref = np.array([[float(mp.invertlaplace(lambda s, m=m: 1 / (s + m * K_mp(s)), tt, method="dehoog")) for m in mu]
                        for tt in t])
    assert np.max(np.abs(got - ref)) <= 1e-8  # de Hoog's own accuracy at 30 digits (test above: 1e-8)
