"""Every accepted range, scanned to its ends (issue 13, item 2): accurate there, or refused
with a message that names the parameter, its value, the supported range and why.

Each case asserts a relative error bound against an independent reference: mpmath at 700
digits with the naive formulas (no cancellation survives 700 digits; the references never
import memdiff), the exact semi-discrete solution (tests/references.py), a physical limit
that is exact in double precision at the end of the range (k -> inf is Fickian with
D_F = D beta/(1+beta); beta -> inf or k -> 0 is Fickian with D), or scale invariance (the
same dimensionless problem in other units must give the same numbers). Refusals are checked
by their messages. The fuller table is experiments/range_scan.py; docs/guarantees.md
("Supported ranges and what happens outside them") names each test.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass

import mpmath as mp
import numpy as np
import pytest
from references import exp_mp as _exp
from references import memory_mode_factor, ml_mode_factor, semi_discrete, two_species_eig_mp

import memdiff
from memdiff import analysis, exact, kernels
from memdiff.kernels import ExponentialSum, MemoryKernel
from memdiff.schemes import _checks as direct  # the work limits of direct histories

TINY, HUGE = 1e-300, 1e300
DPS = 700


@contextlib.contextmanager
def strict():
    """Warnings, overflow, invalid operations and division by zero are errors (underflow to 0
    is the right answer for a decayed mode and stays allowed)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            yield


def assert_rel(got, ref, rel, floor=1e-280):
    """``|got - ref| <= rel |ref|`` for a reference above ``floor``; below it (a value that
    underflows, or lies at the edge of the double range) ``|got|`` must be below 1e-250; a
    reference beyond the double range must come out as inf of the same sign."""
    ref = mp.mpf(ref)
    if abs(ref) > mp.mpf("1.7976931348623157e308"):
        assert got == math.copysign(math.inf, float(mp.sign(ref))), (got, ref)
        return
    assert math.isfinite(got), (got, ref)
    if abs(ref) < floor:
        assert abs(got) < 1e-250, (got, ref)
        return
    err = abs(mp.mpf(got) - ref) / abs(ref)
    assert err <= rel, (got, mp.nstr(ref, 17), float(err))


# --- references: mpmath at 700 digits, the naive formulas --------------------------------


def paper_modes_mp(x, T, beta, Da):
    """Eq. (15) (an_t) as printed (cosh and sinh), per unit band coefficient."""
    with mp.workdps(DPS):
        x, T, beta, Da = (mp.mpf(v) for v in (x, T, beta, Da))
        ups = (1 + beta + x * Da) / (2 * Da)
        sd = mp.sqrt((1 + beta + x * Da) ** 2 - 4 * x * beta * Da)
        arg = T * sd / (2 * Da)
        coef = ((1 + beta) + x * Da * (1 - 2 * Da)) / sd
        # e^{-ups T} (cosh + coef sinh), each exponential with its decay folded in
        return ((1 + coef) * _exp(arg - ups * T) + (1 - coef) * _exp(-arg - ups * T)) / 2


def occupation_mp(t, k, beta, species):
    """(E tau, E tau^2 / (E tau)^2 - 1) of the two-state grains, from the closed forms of
    memdiff.analysis.nongaussian as written there (F, H of x = k(1+beta)t). For small x, F and H
    are 1/2 - O(x) from O(1) terms whose x^3 part decides alpha2: 3 log10(1/x) + 100 digits."""
    with mp.workdps(30):
        x = mp.mpf(k) * (1 + mp.mpf(beta)) * mp.mpf(t)
        digits = int(-mp.log10(x)) if 0 < x < 1 else 0
    with mp.workdps(100 + 3 * digits + (DPS if x >= 1 else 0)):
        t, k, beta = mp.mpf(t), mp.mpf(k), mp.mpf(beta)
        p = beta / (1 + beta)
        q = 1 - p
        c = {"all": 0, "mobile": q, "frozen": -p}[species]
        x = k * (1 + beta) * t
        if x == 0:
            F = H = mp.mpf(1) / 2
        else:
            F = (x - 1 + _exp(-x)) / x**2
            H = (1 - (1 + x) * _exp(-x)) / x**2
        m1 = (p + c) - c * x * F
        m2 = 2 * (p * p / 2 + (q + c) * p * F + c * q * H)
        return t * m1, (m2 / (m1 * m1) - 1 if m1 != 0 else mp.inf)


def msd_jeffreys_mp(t, D, k, beta):
    with mp.workdps(DPS):
        t, D, k, beta = (mp.mpf(v) for v in (t, D, k, beta))
        a = k * (1 + beta)
        D_F = D * beta / (1 + beta)
        msd = 2 * D_F * t + 2 * (D - D_F) * (1 - _exp(-a * t)) / a
        slope = 2 * D_F + 2 * (D - D_F) * _exp(-a * t)
        return msd, (t * slope / msd if t > 0 else mp.mpf(1))


# --- 1. exact solutions -------------------------------------------------------------------

ENDS = (TINY, HUGE)


def _starts(beta):
    return ((beta / (1 + beta), 1 / (1 + beta)), (0.3, -0.7))


@pytest.mark.parametrize("beta", [TINY, 0.11, HUGE])
@pytest.mark.parametrize("Da", [TINY, 0.05, HUGE])
def test_two_species_modes_at_the_ends_of_beta_and_Da(beta, Da):
    """beta and Da in [1e-300, 1e300], every x with x Da <= 1e300 (x up to (pi 1e6)^2, the most
    modes a pulse takes), T from 0 to 1e300, both starts: <= 1e-12 relative against the
    700-digit eigen-decomposition (measured <= 1e-13). Before: NaN from beta ~ 1e154 (m² overflowed),
    c_nd with the wrong sign at beta = 1e100, Da = 1e-100 (sqrt(Delta) + m cancelled), 2e-11 at
    beta = 1e-300 (beta/(S + sqrt Delta) was subnormal)."""
    for x in (0.0, 9.87, 9.87e4, 9.87e12):
        if x * Da > 1e300:
            continue
        for T in (0.0, TINY, 1e-8, 0.1, 10.0, HUGE):
            for a0, b0 in _starts(beta):
                with strict():
                    a, b = exact.two_species_modes(x, T, a0, b0, beta=beta, Da=Da)
                ra, rb = two_species_eig_mp(x, T, a0, b0, beta, Da)
                assert_rel(float(a), ra, 1e-12)
                assert_rel(float(b), rb, 1e-12)


@pytest.mark.parametrize("beta,Da", [(TINY, 0.05), (HUGE, 0.05), (0.11, TINY), (0.11, 1e287)])
def test_two_species_pulse_at_the_ends(beta, Da):
    """The pulse at the ends of beta and Da (Da up to 1e287, where (pi n_terms)^2 Da = 1e300 at
    n_terms = 1e3): the 60-mode fields equal the series of 700-digit modes to 1e-13 absolute
    (fields of order 1) and c_nd relative to its own scale 1/(1+beta) (it was 0 for beta >> 1:
    1 - beta/(1+beta) lost every digit)."""
    Z = np.array([-1.0, -0.3, 0.0, 0.19, 0.5, 1.0])
    T = np.array([0.0, 1e-3, 0.1])
    N = 60
    with strict():
        sol = exact.two_species_pulse(Z, T, beta=beta, Da=Da, ell=0.2, n_terms=N)
    for i, Ti in enumerate(T):
        cd = np.zeros(Z.size)
        cnd = np.zeros(Z.size)
        for n in range(N + 1):
            band = 1.0 if n == 0 else math.sin(n * math.pi * 0.2) / (n * math.pi * 0.2)
            a, b = two_species_eig_mp((n * math.pi) ** 2, Ti, beta / (1 + beta) * band, band / (1 + beta), beta, Da)
            w = (0.5 if n == 0 else 1.0) * np.cos(n * np.pi * Z)
            cd += float(a) * w
            cnd += float(b) * w
        np.testing.assert_allclose(sol.cd[i], cd, rtol=0, atol=1e-13)
        np.testing.assert_allclose(sol.cnd[i], cnd, rtol=0, atol=1e-13 / (1 + beta))


def test_pulse_band_width_terms_and_times_at_their_ends():
    """ell in (0, 1], n_terms in [1, 1e6], T in [0, 1e300]: ell = 1e-300 is the point source (every
    band coefficient 1), ell = 1 the uniform field (c_d = beta/(1+beta)/2 at every T), T = 1e300 the
    equilibrium mean, and 1e6 terms stay finite with unit total mass (trapezoid on 11 nodes is exact
    for these modes, see test_extremes.py); n_terms = 1e6 + 1 is refused."""
    beta, Da = 0.11, 0.05
    Z = np.linspace(-1.0, 1.0, 11)
    with strict():
        point = exact.two_species_pulse(Z, [1e-3, 0.1], beta=beta, Da=Da, ell=TINY, n_terms=300)
        uniform = exact.two_species_pulse(Z, [0.0, 1e-3, 1e300], beta=beta, Da=Da, ell=1.0, n_terms=300)
        late = exact.two_species_pulse(Z, [1e300], beta=beta, Da=Da, ell=0.2, n_terms=300)
        many = exact.two_species_pulse(Z, [0.0, 1e-3], beta=beta, Da=Da, ell=0.2, n_terms=10**6)
    n = np.arange(301.0)
    a, b = exact.two_species_modes((np.pi * n) ** 2, np.array([[1e-3], [0.1]]), beta / (1 + beta), 1 / (1 + beta),
                                   beta=beta, Da=Da)
    w = np.cos(np.pi * np.outer(n, Z)) * np.where(n == 0, 0.5, 1.0)[:, None]
    np.testing.assert_allclose(point.cd, a @ w, rtol=0, atol=1e-13)
    np.testing.assert_allclose(point.cnd, b @ w, rtol=0, atol=1e-13)
    # At T <= 1e-3 the 300 band coefficients sin(n pi)/(n pi) each carry the rounding of sin(n pi); at
    # the walls cos(n pi Z) = (-1)^n puts them in phase: 2.5e-14 relative there (measured), 1e-16 inside.
    np.testing.assert_allclose(uniform.cd, beta / (1 + beta) / 2, rtol=300 * 2e-16)
    np.testing.assert_allclose(uniform.cnd, 1 / (1 + beta) / 2, rtol=300 * 2e-16)
    np.testing.assert_allclose(late.total, 0.5, rtol=1e-14)
    mass = (many.total[..., 1:] + many.total[..., :-1]).sum(axis=-1) * 0.5 * (Z[1] - Z[0])
    assert np.all(np.isfinite(many.cd)) and np.all(np.abs(mass - 1.0) < 1e-9), mass
    with pytest.raises(ValueError, match=r"^n_terms must be an integer in \[1, 1000000\], got 1000001"):
        exact.two_species_pulse(Z, 0.1, beta=beta, Da=Da, ell=0.2, n_terms=10**6 + 1)


@pytest.mark.parametrize("beta", [TINY, 0.11, HUGE])
@pytest.mark.parametrize("Da", [TINY, 0.05, 1.0, 1e6])
def test_paper_modes_at_the_ends(beta, Da):
    """Eq. (15) as printed, Da up to its limit 1e6, beta over [1e-300, 1e300]: <= 1e-12
    against the cosh/sinh formula at 700 digits (measured <= 4e-14)."""
    for x in (0.0, 9.87, 9.87e4, 9.87e12):
        for T in (0.0, TINY, 1e-8, 0.1, 10.0, HUGE):
            with strict():
                got = float(exact.paper_modes(x, T, beta=beta, Da=Da))
            assert_rel(got, paper_modes_mp(x, T, beta, Da), 1e-12)


@pytest.mark.parametrize("D", [TINY, 1.0, HUGE])
def test_heat_and_fickian_modes_at_the_ends(D):
    """e^(-D x T) with D over [1e-300, 1e300], x and T from 0 to 1e300: no inf*0 = NaN for the
    mean mode (x = 0) when D T overflows; the Fickian pulse at beta = 1e-300 and 1e300."""
    x = np.array([0.0, 1.0, 9.87e12, HUGE])
    for T in (0.0, TINY, 1.0, HUGE):
        with strict():
            got = exact.heat_modes(x, T, D=D)
        for g, xi in zip(got, x):
            with mp.workdps(DPS):
                assert_rel(float(g), mp.exp(-mp.mpf(D) * mp.mpf(xi) * mp.mpf(T)), 1e-15)
    for beta in ENDS:
        with strict():
            f = exact.fickian_pulse([0.0, 0.5], [0.0, 1e-3], beta=beta, ell=0.2, n_terms=200)
        D_F = beta / (1 + beta)
        # the band's centre at T = 0 (its 200-mode partial sum) and its mean D_F/2 scale with D_F
        assert abs(f[0, 0] / (2.5 * D_F) - 1) < 5e-3 and np.all(np.isfinite(f))


@pytest.mark.parametrize("alpha", [TINY, 1e-8, 0.5, 1.0])
def test_fractional_modes_at_the_ends(alpha):
    """E_alpha(-D_alpha x T^alpha) with D_alpha over [1e-300, 1e300], T and x from 0 to 1e300:
    exact 1 for the mean mode even when D_alpha T^alpha overflows (it was inf*0 = NaN and a
    ValueError from mittag_leffler). alpha -> 0 is 1/(1+z) (to O(alpha)), alpha = 1 is e^(-z)."""
    for D_alpha in (TINY, 1.0, HUGE):
        for T in (0.0, TINY, 1.0, HUGE):
            x = np.array([0.0, 1.0, 9.87e12])
            with strict():
                got = exact.fractional_modes(x, T, alpha=alpha, D_alpha=D_alpha)
            assert got[0] == 1.0
            with mp.workdps(50):
                z = [mp.mpf(D_alpha) * mp.mpf(xi) * mp.mpf(T) ** alpha for xi in x]
            for g, zi in zip(got, z):
                if alpha == 1.0:
                    assert_rel(float(g), mp.exp(-zi), 1e-12)
                elif alpha <= 1e-8:
                    assert_rel(float(g), 1 / (1 + zi), 1e-7)
                elif zi <= 1e6:
                    from references import mittag_leffler_mp

                    assert_rel(float(g), mittag_leffler_mp(float(zi), alpha), 1e-12)
                else:  # the algebraic tail, exact in doubles beyond 1e6: 1/(z Gamma(1 - alpha)) + ...
                    with mp.workdps(30):
                        ref = sum((-1) ** (k + 1) * zi ** (-k) * mp.rgamma(1 - alpha * k) for k in range(1, 7))
                    assert_rel(float(g), ref, 1e-12)


@pytest.mark.parametrize("call,match", [
    (lambda: exact.two_species_modes(1.0, 0.1, 1.0, 1.0, beta=1e301, Da=0.1),
     r"^beta must be a finite number in \[1e-300, 1e\+300\].*got 1e\+301"),
    (lambda: exact.two_species_pulse(0.0, 0.1, beta=0.1, Da=5e-301, ell=0.2), r"^Da must be a finite number in \[1e-300, 1e\+300\]"),
    (lambda: exact.two_species_modes(1e13, 0.1, 1.0, 1.0, beta=0.1, Da=1e290), r"x·Da = 1e\+303 .* is above 1e\+300"),
    (lambda: exact.two_species_pulse(0.0, 0.1, beta=0.1, Da=1e295, ell=0.2), r"\(pi n_terms\)\^2·Da = .* above 1e\+300"),
    (lambda: exact.paper_modes(1.0, 0.1, beta=0.1, Da=1e7), r"^Da must be <= 1e\+06 for Eq\. \(15\) \(an_t\) as printed, got 10000000\.0"),
    (lambda: exact.heat_modes(1.0, 0.1, D=1e301), r"^D must be a finite number in \[1e-300, 1e\+300\]"),
    (lambda: exact.fractional_modes(1.0, 0.1, alpha=0.5, D_alpha=1e-301), r"^D_alpha must be a finite number in \[1e-300"),
])
def test_exact_solutions_refuse_beyond_their_ranges(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# --- 2. closed forms of the analysis layer -----------------------------------------------


def _jeffreys_ok(D, k, beta):
    lo, hi = kernels.Jeffreys.PRODUCT_RANGE
    return lo <= D * k <= hi and lo <= k * (1 + beta) <= hi

TIMES = (0.0, TINY, 1e-10, 1.0, 1e10, HUGE)


@pytest.mark.parametrize("D,k,beta", [(1.0, 1.0, 0.5), (TINY, 1.0, 0.5), (HUGE, 1.0, 0.5), (1.0, TINY, 0.5),
                                      (1.0, HUGE, 0.5), (1.0, 1.0, TINY), (1.0, 1.0, HUGE), (1.0, HUGE, HUGE)])
def test_msd_and_local_exponent_of_jeffreys_at_the_ends(D, k, beta):
    """msd_jeffreys, msd_kernel(Jeffreys) and local_exponent_jeffreys over D, k, beta, t in
    [1e-300, 1e300] (k(1+beta) may overflow: the exchange limit): <= 1e-13 relative against
    700 digits, inf exactly where the MSD itself exceeds the double range. Before: NaN at
    t = 0 for the exponent, inf/inf = NaN at D t > 1e308, 0 instead of 1e-300 ... (cancellation)."""
    for t in TIMES:
        msd, expo = msd_jeffreys_mp(t, D, k, beta)
        with strict():
            got = float(analysis.msd_jeffreys(t, D=D, k=k, beta=beta))
            via_kernel = float(analysis.msd_kernel(kernels.Jeffreys(D, k, beta), t)) if _jeffreys_ok(D, k, beta) else got
            e = float(analysis.local_exponent_jeffreys(t, D=D, k=k, beta=beta))
        assert_rel(got, msd, 1e-13)
        assert_rel(via_kernel, msd, 1e-13)
        assert_rel(e, expo, 1e-13)




@dataclass(frozen=True)
class _TwoExponentials(MemoryKernel):
    """A user kernel: D_loc = D, K_reg = w1 e^{-a1 t} + w2 e^{-a2 t} (not registered)."""

    D: float
    w: tuple
    a: tuple

    def regular(self, t):
        return self.exponential_sum()(t)

    @property
    def local_diffusivity(self):
        return self.D

    def exponential_sum(self):
        return ExponentialSum(np.array(self.w), np.array(self.a))


@pytest.mark.parametrize("rates", [(1.0, 3.0), (TINY, 1.0), (1.0, HUGE), (1e308, 1.7e308)])
def test_msd_kernel_of_an_exponential_sum_at_the_ends(rates):
    """The generic exponential-sum branch, rates up to 1.7e308 (a t overflows: t^2 F(a t) is
    taken as t (1 - 1/x)/a) and t over [0, 1e300]: <= 1e-13 relative against 700 digits
    (before: 0 * inf = NaN once a t overflowed, t^2 overflowing from t = 1e154)."""
    w = (-0.3 * rates[0], -0.2 * min(rates[1], 1e300))
    kern = _TwoExponentials(1.0, w, rates)
    for t in TIMES:
        with strict():
            got = float(analysis.msd_kernel(kern, t))
        with mp.workdps(DPS):
            tt = mp.mpf(t)
            ref = 2 * tt
            for wi, ai in zip(w, rates):
                x = mp.mpf(ai) * tt
                ref += 2 * mp.mpf(wi) * (tt**2 / 2 if x == 0 else tt**2 * (x - 1 + _exp(-x)) / x**2)
        assert_rel(got, ref, 1e-13)


@pytest.mark.parametrize("species", ["all", "mobile", "frozen"])
@pytest.mark.parametrize("k,beta", [(1.0, 0.5), (TINY, 0.5), (HUGE, 0.5), (1.0, TINY), (1.0, HUGE), (HUGE, HUGE)])
def test_two_state_closed_forms_at_the_ends(species, k, beta):
    """msd_two_state and alpha2_two_state, each observer, k and beta over [1e-300, 1e300], t
    from 0 to 1e300: the MSD to 1e-13, alpha2 to 1e-11 relative against the closed forms at 700
    digits (measured <= 3e-15). alpha2 is written as Var/mean² with the variance in the
    cancellation-free combinations G = F - H and K = 2H - E1² (series below x = 1); before,
    m2/m1² - 1 gave 0, negative values or NaN (e.g. -2e-16 for frozen grains at beta = 1e10)."""
    for t in TIMES:
        e_tau, a2 = occupation_mp(t, k, beta, species)
        with strict():
            msd = float(analysis.msd_two_state(t, D=0.5, k=k, beta=beta, species=species))
            got = float(analysis.alpha2_two_state(t, k=k, beta=beta, species=species))
        assert_rel(msd, e_tau, 1e-13)  # 2 D E tau with D = 1/2
        if t == 0 or (species == "frozen" and mp.mpf(k) * (1 + mp.mpf(beta)) * mp.mpf(t) < mp.mpf("1e-300")):
            # the limits at x = 0: 1/beta, 0, +inf
            assert got == {"all": 1 / beta, "mobile": 0.0, "frozen": math.inf}[species]
        else:
            assert_rel(got, a2, 1e-11)


@pytest.mark.parametrize("alpha", [TINY, 1e-8, 0.5, 1 - 1e-8, 1 - 2**-52, 1.0])
def test_alpha2_fractional_and_ctrw_at_the_ends(alpha):
    """alpha2 = 2 Gamma(1+a)^2/Gamma(1+2a) - 1 to 1e-13 relative over (0, 1] (exactly 0 at
    alpha = 1: it was 4.4e-16, and 1e-8 relative off at 1 - 1e-8), and the CTRW's alpha2 with
    tau and t over [1e-300, 1e300] (tau/t overflowed to inf where the value is finite)."""
    with mp.workdps(60):
        a = mp.mpf(alpha)
        ref = 2 * mp.gamma(1 + a) ** 2 / mp.gamma(1 + 2 * a) - 1
    got = analysis.alpha2_fractional(alpha)
    if alpha == 1.0:
        assert got == 0.0
    else:
        assert_rel(got, ref, 1e-13 if alpha >= 0.5 else 1e-15)
    for tau in (TINY, 1.0, HUGE):
        for t in (TINY, 1.0, HUGE):
            with strict():
                g = float(analysis.alpha2_ctrw(t, alpha=alpha, tau=tau))
            with mp.workdps(60):
                r = ref + mp.gamma(1 + a) * (mp.mpf(tau) / mp.mpf(t)) ** a
            assert_rel(g, r, 1e-12)


# --- 3. kernels in the solver --------------------------------------------------------------

GRID = memdiff.Grid(20)
C0 = 1.0 + np.cos(np.pi * GRID.z) + 0.5 * np.cos(3.0 * np.pi * GRID.z)
T, N = 0.1, 20


def _solve(kern, scheme=None, c0=C0, grid=GRID, t_final=T, n=N):
    return memdiff.solve(kern, grid, c0, t_final=t_final, dt=t_final / n, save_at=[t_final], scheme=scheme).c[-1]


def _rel_error(got, factor, c0=C0, grid=GRID, t=T):
    ref = semi_discrete(c0, grid.n_cells, grid.L, t, factor)
    return np.abs(got - ref).max() / np.abs(ref).max()


def _heat(D):
    return lambda x, t: np.exp(-D * x * t)


BAND50 = memdiff.Grid(50)
BAND = np.where(np.abs(BAND50.z) < 0.2, 2.5, 0.0)


@pytest.mark.parametrize("scheme", ["exponential", "product"])
def test_jeffreys_huge_k_is_the_exchange_limit(scheme):
    """Issue 13 item 2: Jeffreys(D=1, k, beta=0.11) from k = 1e12 up to the largest accepted k,
    k(1+beta) = 1.5e308, converges to Fickian with D_F = D beta/(1+beta) (the exchange limit; the
    O(x/k) difference is below 1e-8 here): band data, 50 cells, T = 0.1, error against the
    semi-discrete heat solution with D_F equal to that of the Fickian(D_F) solver to 1%, at N = 20
    and 40 (order 2). Measured 3.844e-4 and 9.089e-5 for every k (Fickian: 3.841e-4, 9.087e-5).
    Before: plain diffusion with D from k ~ 1e160 on (error 1.25, 57% off D_F), because u² overflowed
    in exponential_phi and the memory term became 0; the product rule lost the memory from k ~ 1e8
    (its quadrature missed the spike at 0)."""
    beta = 0.11
    D_F = beta / (1 + beta)
    ref = semi_discrete(BAND, 50, 1.0, T, _heat(D_F))
    for k in (1e12, 1e16, 1e100, 1e160, 1e300, 1.5e308 / (1 + beta)):
        errs = []
        for n in (20, 40):
            fick = np.abs(_solve(kernels.Fickian(D_F), scheme, BAND, BAND50, n=n) - ref).max()
            with strict():
                got = _solve(kernels.Jeffreys(1.0, k, beta), scheme, BAND, BAND50, n=n)
            err = np.abs(got - ref).max()
            assert err <= 1.01 * fick + 1e-12, (k, n, err, fick)
            errs.append(err)
        assert 3.5 < errs[0] / errs[1] < 4.5, (k, errs)


SOLVER_ENDS = [  # id, kernel, scheme, mode factor of the reference, bound on the relative error
    ("fickian-D-1e-300", kernels.Fickian(TINY), None, _heat(TINY), 1e-15),
    ("fickian-r-1e20", kernels.Fickian(0.999e20 * GRID.dz**2 / (T / N)), None, _heat(0.999e20 * GRID.dz**2 / (T / N)), 1e-13),
    ("jeffreys-D-1e-300", kernels.Jeffreys(TINY, 10.0, 0.5), None, _heat(TINY), 1e-15),
    ("jeffreys-r-1e20", kernels.Jeffreys(1e20 * GRID.dz**2 / (T / N), 10.0, 0.5), None, _heat(1e20 * GRID.dz**2 / (T / N)), 1e-13),
    # k -> 0: the memory D k e^{-k(1+beta)t} vanishes: Fickian with D (measured 8.112e-5 = Fickian(1)'s own)
    ("jeffreys-k-1e-300", kernels.Jeffreys(1.0, TINY, 0.5), None, _heat(1.0), 8.2e-5),
    # beta -> 0 is a regular limit of the kernel D[2 delta - k e^{-k t}] (measured 1.36e-4; 2.2e-4 at beta = 0.5)
    ("jeffreys-beta-1e-300", kernels.Jeffreys(1.0, 10.0, TINY), None, memory_mode_factor(1.0, [-10.0], [10.0]), 1.5e-4),
    # beta -> inf: the memory's integral -D/(1+beta) vanishes: Fickian with D (measured 8.145e-5)
    ("jeffreys-beta-1e300", kernels.Jeffreys(1.0, 10.0, HUGE), None, _heat(1.0), 8.3e-5),
    ("power-l1-D-1e-300", kernels.PowerLaw(TINY, 0.5), "l1", ml_mode_factor(0.5, TINY), 1e-15),
    ("power-gl-D-1e-300", kernels.PowerLaw(TINY, 0.5), "gl", ml_mode_factor(0.5, TINY), 1e-15),
    ("power-soe-D-1e-300", kernels.PowerLaw(TINY, 0.5), "soe", ml_mode_factor(0.5, TINY), 1e-15),
    # alpha -> 0: the Caputo derivative of order alpha tends to c - c(0), so a mode is a0/(1 + D x) for t > 0
    ("power-l1-alpha-1e-300", kernels.PowerLaw(1.0, TINY), "l1", lambda x, t: 1.0 / (1.0 + x), 1e-14),
    ("power-gl-alpha-1e-300", kernels.PowerLaw(1.0, TINY), "gl", lambda x, t: 1.0 / (1.0 + x), 1e-14),
    # the smallest alpha soe accepts (measured 2.2e-6, as l1)
    ("power-soe-alpha-1e-5", kernels.PowerLaw(1.0, 1e-5), "soe", ml_mode_factor(1e-5, 1.0), 3e-6),
    # alpha -> 1 (first order at this dt; measured 6.59e-3 for all three, as at alpha = 0.999)
    ("power-l1-alpha-1-2^-52", kernels.PowerLaw(1.0, 1 - 2**-52), "l1", ml_mode_factor(1 - 2**-52, 1.0), 7e-3),
    ("power-gl-alpha-1-2^-52", kernels.PowerLaw(1.0, 1 - 2**-52), "gl", ml_mode_factor(1 - 2**-52, 1.0), 7e-3),
    ("power-soe-alpha-1-2^-52", kernels.PowerLaw(1.0, 1 - 2**-52), "soe", ml_mode_factor(1 - 2**-52, 1.0), 7e-3),
]


def _history_limit_D(alpha, scheme):
    """The D_alpha that puts a history scheme just inside its rounding limit eps r/n_cells <= 1e-8."""
    from memdiff import solver

    r = 0.999 * solver.MAX_HISTORY_ROUNDING / np.finfo(float).eps * GRID.n_cells
    w0 = (T / N) ** alpha * (1.0 if scheme == "gl" else math.gamma(2.0 - alpha))
    return r * GRID.dz**2 / w0


for _scheme in ("l1", "gl", "soe"):
    _D = _history_limit_D(0.5, _scheme)
    # l1: measured 6.6e-9 (every mode has relaxed to its algebraic tail; the rounding is ~ eps r/n_cells).
    # soe: 1.5e-8 since its loop sweeps the history once per step (the update of step n fused with the
    # history of step n+1: another rounding order of the same sums), 1.5 eps r/n_cells, inside the
    # 0.1 .. 2 eps r/n_cells that docs/guarantees.md states for history schemes.
    # gl: 1.09e-3, its first-order time error, which does not shrink with D: measured 1.1e-3 at N = 20 for
    # every D from 1e2 to 1e8 (3.8e-4 at N = 40, 1.3e-4 at N = 80), against l1's 2.4e-5 .. 9e-10
    SOLVER_ENDS.append((f"power-{_scheme}-at-the-rounding-limit", kernels.PowerLaw(_D, 0.5), _scheme, ml_mode_factor(0.5, _D),
                        {"gl": 1.2e-3, "l1": 1e-8, "soe": 2e-8}[_scheme]))


@pytest.mark.parametrize("name,kern,scheme,factor,bound", SOLVER_ENDS, ids=[c[0] for c in SOLVER_ENDS])
def test_kernel_parameters_in_the_solver_at_their_ends(name, kern, scheme, factor, bound):
    """Each kernel parameter at the ends of its accepted range in the solver, against the exact
    space-discrete solution (or the limit it tends to). The bounds are the measured errors (in
    the docstring of SOLVER_ENDS) with a small margin; at r = D dt/dz² up to 1e20 the exponential
    rule stays at round-off (the tridiagonal pivots, formed without cancellation, were lost from
    r ~ n/eps = 1e17 on, a ZeroDivisionError)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # gl's small-alpha advice
        got = _solve(kern, scheme)
    assert np.all(np.isfinite(got))
    assert _rel_error(got, factor) <= bound


def _gl(n_steps, n_cells=20):
    return lambda: memdiff.solve(kernels.PowerLaw(1.0, 0.5), memdiff.Grid(n_cells), np.ones(n_cells), t_final=1.0,
                                 dt=1.0 / n_steps, scheme="gl")


SOLVER_REFUSALS = [
    ("fickian-r-above-1e20", lambda: _solve(kernels.Fickian(2e20 * GRID.dz**2 / (T / N))),
     r"Fickian\(D=.*\) under scheme 'exponential': the implicit coefficient W0/dz² = 2e\+20 .* is above 1e\+20"),
    ("jeffreys-D-above", lambda: _solve(kernels.Jeffreys(1e30, 10.0, 0.5)), r"implicit coefficient .* is above 1e\+20"),
    ("l1-beyond-rounding", lambda: _solve(kernels.PowerLaw(2 * _history_limit_D(0.5, "l1"), 0.5), "l1"),
     r"under scheme 'l1': the implicit coefficient .* relative rounding error is about eps·r/n_cells = 2e-08, above 1e-08; "
     r"the supported range is r <= 9.01e\+08 here"),
    ("soe-beyond-rounding", lambda: _solve(kernels.PowerLaw(2 * _history_limit_D(0.5, "soe"), 0.5), "soe"), r"scheme 'soe'.*above 1e-08"),
    ("soe-alpha-below-1e-5", lambda: _solve(kernels.PowerLaw(1.0, 9e-6), "soe"),
     r"^scheme='soe' needs alpha >= 1e-05, got alpha=9e-06: .* use scheme='l1'"),
    ("jeffreys-k-overflow", lambda: kernels.Jeffreys(1.0, 1e308, 1.0),
     r"^Jeffreys\(D=1.0, k=1e\+308, beta=1.0\): k\*\(1\+beta\) = inf must lie in \[1e-300, 1.798e\+308\].*Fickian\(0.5\)"),
    ("jeffreys-Dk-subnormal", lambda: kernels.Jeffreys(1e-200, 1e-200, 1.0), r"D\*k = 1e-400|D\*k = 0 must lie in \[1e-300"),
    ("gl-1e7-steps", _gl(10**7), r"scheme 'gl' with 10000000 steps on 20 cells keeps a direct history: about 1e\+15 "
     r"multiply-adds .* above the limits 1e\+12 multiply-adds and 4 GiB; scheme='soe' gives the same L1 answer"),
    ("product-1e6-steps", lambda: memdiff.solve(kernels.Jeffreys(1.0, 1.0, 1.0), GRID, C0, t_final=1.0, dt=1e-6, scheme="product"),
     r"scheme 'product' with 1000000 steps .* scheme='exponential' is exact for this kernel's exponential sum"),
    ("l1-graded-memory", lambda: memdiff.solve(kernels.PowerLaw(1.0, 0.5), memdiff.Grid(10**6), np.ones(10**6),
                                               time_grid=memdiff.TimeGrid.graded(1.0, 600, 2.0), scheme="l1"),
     r"scheme 'l1' with 600 steps on 1000000 cells .* 4.48 GiB of stored gradients, above the limits"),
]


@pytest.mark.parametrize("name,call,match", SOLVER_REFUSALS, ids=[c[0] for c in SOLVER_REFUSALS])
def test_solver_refuses_beyond_its_ranges(name, call, match):
    """Refusals name the parameter or estimate, the limit and the way out. The direct-history
    refusals (issue 13 item 7) happen before any O(N²) weight or O(N n_cells) history is built:
    1e7 GL steps would have allocated 1.4 GiB and run ~1e15 multiply-adds (days)."""
    import time

    start = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        call()
    assert time.perf_counter() - start < 5.0


def test_direct_history_warns_in_the_middle_band(monkeypatch):
    """Between WARN_DIRECT_WORK and MAX_DIRECT_WORK a direct history runs, with a RuntimeWarning
    that gives the estimate and the faster scheme; pointed at the caller (levels lowered here to
    keep the run small: 400 steps x 20 cells = 1.6e6 multiply-adds)."""
    monkeypatch.setattr(direct, "WARN_DIRECT_WORK", 1e6)  # read at call time
    with pytest.warns(RuntimeWarning, match=r"scheme 'l1' with 400 steps on 20 cells .* about 1.6e\+06 multiply-adds.*scheme='soe'") as rec:
        memdiff.solve(kernels.PowerLaw(1.0, 0.5), GRID, C0, t_final=1.0, dt=1.0 / 400, scheme="l1")
    assert rec[0].filename == __file__


# --- 4. grid and time extremes: scale invariance ------------------------------------------


def _scaled_kernels(length, time, jeffreys=True):
    """The same dimensionless kernels in units where z -> z·length, t -> t·time."""
    d = length**2 / time
    out = [kernels.Fickian(0.7 * d), kernels.PowerLaw(d * time**0.5, 0.5)]
    return out + [kernels.Jeffreys(d, 10.0 / time, 0.5)] if jeffreys else out


@pytest.mark.parametrize("L", [1e-100, 1e100])
def test_grid_half_length_at_its_ends_is_scale_invariant(L):
    """L = 1e-100 and 1e100 with D scaled by L² give the numbers of L = 1 to 1e-14 relative
    (measured 4.4e-16): dz² and 1/dz² stay doubles for L in [1e-100, 1e100] and up to 1e8 cells."""
    unit = _scaled_kernels(1.0, 1.0)
    grid = memdiff.Grid(20, L=L)
    for kern, ref_kern in zip(_scaled_kernels(L, 1.0), unit):
        got = _solve(kern, grid=grid, c0=C0)
        ref = _solve(ref_kern)
        assert np.abs(got - ref).max() <= 1e-14 * np.abs(ref).max(), kern


@pytest.mark.parametrize("t_final", [1e-150, 1e150, 1e300])
def test_final_time_at_its_ends_is_scale_invariant(t_final):
    """t_final from 1e-150 to 1e300 (10 steps) with rates scaled by 1/t_final: the numbers of
    t_final = 1 to 1e-14 (measured <= 2.2e-16). Jeffreys needs D k >= 1e-300, so it stops at 1e150."""
    jeffreys = t_final <= 1e150
    for kern, ref_kern in zip(_scaled_kernels(1.0, t_final, jeffreys), _scaled_kernels(1.0, 1.0, jeffreys)):
        got = memdiff.solve(kern, GRID, C0, t_final=t_final, dt=t_final / 10, save_at=[t_final]).c[-1]
        ref = memdiff.solve(ref_kern, GRID, C0, t_final=1.0, dt=0.1, save_at=[1.0]).c[-1]
        assert np.abs(got - ref).max() <= 1e-14 * np.abs(ref).max(), kern


def test_a_million_cells():
    """10^6 cells (x up to 4e12), band plus sin(7z) data, Fickian to T = 0.1 in 10 and 20 steps:
    second order against the semi-discrete solution, errors 3.12e-3 and 6.73e-4 (the same to 7
    digits as on 10^4 cells), mass to 1e-12 (measured 2e-13)."""
    grid = memdiff.Grid(10**6)
    c0 = 1.0 + np.sin(7.0 * grid.z) + (np.abs(grid.z) < 0.2)
    ref = semi_discrete(c0, 10**6, 1.0, 0.1, _heat(1.0))
    errs = []
    for n in (10, 20):
        got = memdiff.solve(kernels.Fickian(1.0), grid, c0, t_final=0.1, dt=0.1 / n, save_at=[0.1]).c[-1]
        errs.append(np.abs(got - ref).max())
        np.testing.assert_allclose(grid.integrate(got), grid.integrate(c0), rtol=1e-12)
    assert errs[0] < 3.2e-3 and errs[1] < 7e-4 and errs[0] / errs[1] > 3.5, errs


@pytest.mark.parametrize("kwargs,match", [
    (dict(n_cells=8, L=9e-101), r"^L must be a finite number in \[1e-100, 1e\+100\], got 9e-101"),
    (dict(n_cells=8, L=2e100), r"^L must be a finite number in \[1e-100, 1e\+100\], got 2e\+100"),
    (dict(n_cells=10**8 + 1), r"^n_cells must be an integer in \[2, 1e\+08\], got 100000001"),
])
def test_grid_refuses_beyond_its_ranges(kwargs, match):
    with pytest.raises(ValueError, match=match):
        memdiff.Grid(**kwargs)
