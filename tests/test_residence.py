"""Residence-time laws (memdiff.residence) against independent references.

References: closed forms evaluated by mpmath at 30-40 digits; scipy.integrate.quad of the
defining integrals (∫Φ, ∫ψ, ∫e^{-st}Φ); the Stieltjes (mixture-of-exponentials) representation of
the Mittag-Leffler and tempered transforms at 30 digits; for the tumbler an implementation of the
bed time written here from the circle-ellipse quadratic in y (not the module's parametrisation),
and DESIGN.md §6's measured numbers. Samplers: Kolmogorov-Smirnov at n = 1e5 against the
law's CDF, p > 1e-3 with fixed seeds; chi-square for atoms; sample means within 4 standard
errors. Measured (2026-12): transforms agree with the references to 1e-13 or better except
where the reference quadrature itself is ill-conditioned; the bounds below are 1e-10.
"""

from __future__ import annotations

import dataclasses
import math

import mpmath as mp
import numpy as np
import pytest
from scipy import integrate, optimize, special, stats

from memdiff import residence
from memdiff.params import TumblerParameters

KM05 = TumblerParameters.khan_morris_2005()
P_MIN = 1e-3
pytestmark = pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")  # references at their limit
N_DRAWS = 100_000
LAPLACE_TOL = 1e-10
EMPIRICAL_SAMPLES = np.array([0.12, 0.5, 0.5, 0.8, 1.7, 2.3, 2.3, 2.3, 4.0])

LAWS = {
    "exponential": residence.Exponential(0.7),
    "mittag_leffler": residence.MittagLeffler(0.6, 0.5),
    "tempered": residence.TemperedPowerLaw(0.6, 0.2, 5.0),
    "gamma_cm": residence.Gamma(0.5, 0.7),
    "gamma": residence.Gamma(3.0, 0.7),
    "deterministic": residence.Deterministic(0.7),
    "empirical": residence.Empirical(EMPIRICAL_SAMPLES),
    "tumbler_km05": residence.TumblerBed.from_parameters(KM05),
    "tumbler_low": residence.TumblerBed(1.0, 2.0, 0.3, 0.1),  # the lens pokes out of the drum
    "tumbler_core": residence.TumblerBed(1.0, 2.0, 0.7, 0.1),  # never-flowing core, non-monotone T(r)
}
FINITE = [k for k, law in LAWS.items() if math.isfinite(law.mean)]
CONTINUOUS = [k for k, law in LAWS.items() if law.atoms[0].size == 0]
TUMBLERS = [k for k in LAWS if k.startswith("tumbler")]


def _breaks(law) -> list[float]:
    """Where Φ has a jump or kink (quad splits there), and the end of a bounded support."""
    if isinstance(law, residence.TumblerBed):
        return [float(v) for v in law.t_range if v > 0]
    return [float(v) for v in law.atoms[0] if v > 0]


def _quad(f, a, b, points=(), **kw):
    """Adaptive quadrature of f over [a, b] (b may be inf), split at ``points``."""
    edges = sorted({a, b, *[p for p in points if a < p < b]})
    opts = dict(epsabs=0.0, epsrel=1e-13, limit=800) | kw
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        total += integrate.quad(f, lo, hi, **opts)[0]
    return total


def _tumbler_quad(law, f):
    """∫ f over the tumbler law's support [lo, hi] by quad in v, t = lo + (hi − lo) v²: smooth for
    the square-root behaviour of Φ (and 1/sqrt peak of ψ) at the minimum of T(r)."""
    lo, hi = law.t_range
    edge = float(law.bed_time(law.R))  # inside the support in the core case: ψ jumps there
    points = [math.sqrt((edge - lo) / (hi - lo))] if lo < edge < hi else None
    return integrate.quad(lambda v: float(f(lo + (hi - lo) * v * v)) * 2 * (hi - lo) * v, 0.0, 1.0,
                          epsabs=0.0, epsrel=1e-12, limit=200, points=points)[0]


def _heavy_quad(f, a=0.0, scale=1.0):
    """∫_a^∞ f for a slowly decaying f: decades of the time scale, then the tail."""
    edges = [a] + [scale * 10.0**k for k in range(-8, 9) if scale * 10.0**k > a]
    return _quad(f, edges[0], edges[-1], edges[1:-1]) + integrate.quad(f, edges[-1], np.inf, limit=400)[0]


# -- an independent tumbler bed time -------------------------------------------------


def _surface(R, phi):
    """y_s: the area above the chord is the segment R²(θ − sin θ)/2, θ = 2 acos(y_s/R)."""
    above = lambda y: R * R * (2 * math.acos(y / R) - math.sin(2 * math.acos(y / R))) / 2
    return optimize.brentq(lambda y: math.pi * R * R - above(y) - phi * math.pi * R * R, -R, R, xtol=1e-15)


class _Bed:
    """Bed time from the circle x² + y² = r² and the ellipse x²/a² + (y − y_s)²/δ₀² = 1:
    (r² − y²)/a² + (y − y_s)²/δ₀² = 1 is a quadratic in y; the root in [y_s − δ₀, y_s] is the
    crossing height y*, and the arc below it is π + 2 asin(y*/r)."""

    def __init__(self, R, omega, phi, delta0):
        self.R, self.omega, self.d0 = R, omega, delta0
        self.ys = 0.0 if phi == 0.5 else _surface(R, phi)
        self.a = math.sqrt(R * R - self.ys**2)
        self.r_lo = abs(self.ys - delta0)

    def time(self, r):
        a2, d2, ys = self.a**2, self.d0**2, self.ys
        A, B, C = 1 / d2 - 1 / a2, -2 * ys / d2, ys * ys / d2 + r * r / a2 - 1
        disc = math.sqrt(max(B * B - 4 * A * C, 0.0))
        roots = [(-B - disc) / (2 * A), (-B + disc) / (2 * A)]
        inside = [y for y in roots if ys - self.d0 - 1e-12 <= y <= ys + 1e-12 and abs(y) <= r * (1 + 1e-12)]
        assert len(inside) == 1, (r, roots)
        y = max(-r, min(r, inside[0]))
        return (math.pi + 2 * math.asin(y / r)) / self.omega

    def transform(self, s):
        """E[T h(sT)] with r of density 2r/(R² − r_lo²), in r = r_lo + (R − r_lo) sin²(πu/2)."""
        R, lo = self.R, self.r_lo

        def f(u):
            r = lo + (R - lo) * math.sin(math.pi * u / 2) ** 2
            T = self.time(min(max(r, lo), R))
            z = s * T
            h = -np.expm1(-z) / z if abs(z) > 1e-6 else 1 - z / 2 + z * z / 6
            return T * h * 2 * r * (R - lo) * math.pi / 2 * math.sin(math.pi * u) / (R * R - lo * lo)

        kw = dict(epsabs=0.0, epsrel=1e-13, limit=4000)
        re = integrate.quad(lambda u: f(u).real, 0, 1, **kw)[0]
        im = integrate.quad(lambda u: f(u).imag, 0, 1, **kw)[0] if s.imag else 0.0
        return complex(re, im)


def _bed(law) -> _Bed:
    return _Bed(law.R, law.omega, law.phi, law.delta0)


# -- survival, density, mean ---------------------------------------------------------


@pytest.mark.parametrize("name", LAWS)
def test_survival_starts_at_one_minus_atom_at_zero_and_decreases(name):
    law = LAWS[name]
    times, masses = law.atoms
    assert law.survival(0.0) == pytest.approx(1.0 - masses[times == 0].sum(), abs=1e-15)
    hi = _breaks(law)[-1] * 1.5 if _breaks(law) else 50.0
    t = np.concatenate([np.linspace(0.0, hi, 401), np.geomspace(1e-9, 1e4, 100)])
    t.sort()
    phi = law.survival(t)
    assert phi.shape == t.shape
    assert np.all((phi >= 0) & (phi <= 1))
    assert np.all(np.diff(phi) <= 1e-14)
    assert law.cdf(t[5]) == pytest.approx(1.0 - phi[5], abs=1e-15)


def test_empirical_atom_at_zero():
    law = residence.Empirical([0.0, 1.0, 2.0, 2.0])
    assert law.survival(0.0) == 0.75
    assert law.mean == 1.25


@pytest.mark.parametrize("name", LAWS)
def test_pdf_integrates_to_one_minus_atom_mass(name):
    law = LAWS[name]
    continuous = 1.0 - law.atoms[1].sum()
    if continuous == 0.0:
        assert np.all(law.pdf(np.linspace(0, 10, 101)) == 0.0)
        return
    if isinstance(law, residence.MittagLeffler):  # heavy tail: ∫_0^T ψ = 1 − Φ(T)
        for T in (30.0,):
            got = _quad(lambda t: float(law.pdf(t)), 0.0, T, [T * 1e-6, T * 1e-3, T * 0.1], epsrel=1e-11)
            assert got == pytest.approx(1.0 - float(law.survival(T)), rel=1e-9)
        return
    if isinstance(law, residence.TumblerBed):
        got = _tumbler_quad(law, law.pdf)
    elif isinstance(law, residence.TemperedPowerLaw):
        got = _quad(lambda t: float(law.pdf(t)), 0.0, 40 * law.cutoff, law.cutoff * 10.0 ** np.arange(-6, 2))
    else:
        got = _heavy_quad(lambda t: float(law.pdf(t)), 0.0, law.mean)
    assert got == pytest.approx(continuous, rel=1e-9)


@pytest.mark.parametrize("name", FINITE)
def test_mean_is_the_integral_of_survival(name):
    law = LAWS[name]
    br = _breaks(law)
    if isinstance(law, residence.TumblerBed):
        got = law.t_range[0] + _tumbler_quad(law, law.survival)
    elif isinstance(law, residence.TemperedPowerLaw):
        got = _quad(lambda t: float(law.survival(t)), 0.0, 40 * law.cutoff, law.cutoff * 10.0 ** np.arange(-6, 2))
    elif law.delayed:
        got = _quad(lambda t: float(law.survival(t)), 0.0, br[-1], br[:-1])
    else:
        got = _heavy_quad(lambda t: float(law.survival(t)), 0.0, law.mean)
    assert got == pytest.approx(law.mean, rel=1e-10)


def test_tempered_survival_is_the_tail_of_its_density():
    """The mixture quadrature of Φ against ∫_t^∞ ψ, ψ from the Mittag-Leffler function."""
    cases = [(LAWS["tempered"], (1e-5, 3.0)), (residence.TemperedPowerLaw(0.3, 1.0, 1e4), (0.1,)),
             (residence.TemperedPowerLaw(0.9, 1.0, 0.1), (4.0,))]
    for law, times in cases:
        for t in times:
            top = 40 * law.cutoff + t
            points = [p for p in law.cutoff * 10.0 ** np.arange(-6, 2) if p > t]
            ref = _quad(lambda u, law=law: float(law.pdf(u)), t, top, points, epsrel=1e-12)
            assert float(law.survival(t)) == pytest.approx(ref, rel=1e-11)


def test_tumbler_pdf_is_minus_the_derivative_of_survival():
    for name in TUMBLERS:
        law = LAWS[name]
        lo, hi = law.t_range
        t = np.linspace(lo, hi, 13)[1:-1]
        h = 1e-6 * (hi - lo)
        slope = -(law.survival(t + h) - law.survival(t - h)) / (2 * h)
        np.testing.assert_allclose(law.pdf(t), slope, rtol=1e-6)


# -- Laplace transforms ----------------------------------------------------------------


def _mp_closed(law, s):
    """Φ̂(s) from the closed form, in mpmath (principal branches)."""
    s = mp.mpc(s)
    if isinstance(law, residence.Exponential):
        return mp.mpf(law.mean) / (1 + s * law.mean)
    if isinstance(law, residence.MittagLeffler):
        g, tau = mp.mpf(law.gamma), mp.mpf(law.tau)
        return s ** (g - 1) / (s**g + tau ** (-g))
    if isinstance(law, residence.TemperedPowerLaw):
        g, tau, lam = mp.mpf(law.gamma), mp.mpf(law.tau), 1 / mp.mpf(law.cutoff)
        return (1 - (1 + (tau * lam) ** g) / (1 + (tau * (s + lam)) ** g)) / s
    if isinstance(law, residence.Gamma):
        k, th = mp.mpf(law.shape), mp.mpf(law.mean) / mp.mpf(law.shape)
        return (1 - (1 + s * th) ** (-k)) / s
    times, masses = law.atoms
    return mp.fsum(mp.mpf(m) * (1 - mp.exp(-s * mp.mpf(t))) / s for t, m in zip(times, masses))


def _mp_pdf(law, s):
    """ψ̂(s) directly (not as 1 − sΦ̂, which loses the small values)."""
    s = mp.mpc(s)
    if isinstance(law, residence.Exponential):
        return 1 / (1 + s * law.mean)
    if isinstance(law, residence.MittagLeffler):
        return 1 / (1 + (s * law.tau) ** mp.mpf(law.gamma))
    if isinstance(law, residence.TemperedPowerLaw):
        g, tau, lam = mp.mpf(law.gamma), mp.mpf(law.tau), 1 / mp.mpf(law.cutoff)
        return (1 + (tau * lam) ** g) / (1 + (tau * (s + lam)) ** g)
    if isinstance(law, residence.Gamma):
        return (1 + s * mp.mpf(law.mean) / law.shape) ** (-mp.mpf(law.shape))
    times, masses = law.atoms
    return mp.fsum(mp.mpf(m) * mp.exp(-s * mp.mpf(t)) for t, m in zip(times, masses))


def _mp_stieltjes(law, s):
    """Φ̂ of the (tempered) Mittag-Leffler law from its mixture of exponentials: with
    u = (τR)^γ of density sin(γπ)/(γπ D(u)), D(u) = u² + 2u cos γπ + 1,
    Φ̂(s) = E[w(R)/(R + λ + s)]/E[w(R)], w(R) = R/(R + λ) (λ = 0: the plain law)."""
    g, tau = mp.mpf(law.gamma), mp.mpf(law.tau)
    lam = 1 / mp.mpf(law.cutoff) if isinstance(law, residence.TemperedPowerLaw) else mp.mpf(0)
    s = mp.mpc(s)
    c = mp.cos(g * mp.pi)

    def density(u):
        return mp.sin(g * mp.pi) / (g * mp.pi * (u * u + 2 * u * c + 1))

    def weight(u):
        R = u ** (1 / g) / tau
        return R / (R + lam) if lam else mp.mpf(1)

    points = {mp.mpf(0), -c if c < 0 else mp.mpf(1), mp.mpf(10), mp.inf}
    if s.real + lam < 0:  # the integrand's near pole, R = -Re(s) - λ
        points.add((tau * (-s.real - lam)) ** g)
    points = sorted(points)
    num = mp.quad(lambda u: density(u) * weight(u) / (u ** (1 / g) / tau + lam + s), points)
    den = mp.quad(lambda u: density(u) * weight(u), points) if lam else 1
    return num / den


REAL_AND_COMPLEX_S = [1e-3, 7.0, 0.5 + 2.0j, 3.0 - 40.0j]
SURVIVAL = {  # the survival functions written out: the references do not call the law
    "exponential": lambda t: math.exp(-t / 0.7),
    "gamma_cm": lambda t: special.gammaincc(0.5, t / 1.4),
    "gamma": lambda t: special.gammaincc(3.0, t * 3 / 0.7),
    "deterministic": lambda t: float(t < 0.7),
    "empirical": lambda t: float(np.mean(EMPIRICAL_SAMPLES > t)),
}


@pytest.mark.parametrize("name", SURVIVAL)
def test_laplace_survival_against_quadrature(name):
    """∫_0^∞ e^{-st}Φ(t) dt by adaptive quadrature (real and imaginary parts)."""
    law, phi = LAWS[name], SURVIVAL[name]
    br = _breaks(law)
    top = br[-1] if law.delayed else 60 * law.mean
    points = np.sqrt(br if law.delayed else [1e-6, 1e-3, 0.1, 1.0, 10.0])
    for s in REAL_AND_COMPLEX_S:
        s = complex(s)
        # in v, t = v²: smooth where the Gamma density is singular at 0
        parts = [_quad(lambda v, part=part, s=s: float(part(np.exp(-s * v * v))) * phi(v * v) * 2 * v, 0.0, math.sqrt(top), points)
                 if part is np.real or s.imag else 0.0 for part in (np.real, np.imag)]
        assert complex(law.laplace_survival(s)) == pytest.approx(complex(*parts), rel=LAPLACE_TOL, abs=1e-300)


@pytest.mark.parametrize("name", ["mittag_leffler", "tempered"])
def test_laplace_survival_of_the_power_laws(name):
    """Against ∫e^{-st}Φ dt by quad (real s; Φ from the Mittag-Leffler function or the mixture
    rule) and against the 30-digit Stieltjes integral (complex s, both half-planes)."""
    law = LAWS[name]
    s = 2.0
    ref = _quad(lambda t: math.exp(-s * t) * float(law.survival(t)), 0.0, 40.0 / s, 10.0 ** np.arange(-6, 1.0))
    assert complex(law.laplace_survival(s)) == pytest.approx(ref, rel=1e-10)
    with mp.workdps(30):
        for s in (0.5 + 2.0j, -0.15 - 2.0j, -30.0 + 1.0j):
            ref = complex(_mp_stieltjes(law, s))
            assert complex(law.laplace_survival(s)) == pytest.approx(ref, rel=LAPLACE_TOL)


@pytest.mark.parametrize("name", TUMBLERS)
def test_tumbler_laplace_against_an_independent_bed_time(name):
    """E[T h(sT)] by quad over r with the circle-ellipse quadratic, from s = 1e-6 to the
    asymptotic regime (|s| t_max ~ 3e3) and into the left half-plane."""
    law = LAWS[name]
    ref = _bed(law)
    for s in (1e-6, 0.5, 3.0 + 4.0j, -2.0 + 1.0j, -5.0 + 20.0j, 150.0j, 300.0 + 3000.0j, 1000.0j):
        s = complex(s)
        assert complex(law.laplace_survival(s)) == pytest.approx(ref.transform(s), rel=LAPLACE_TOL)


def test_tumbler_laplace_against_quadrature_of_its_survival():
    law = LAWS["tumbler_km05"]
    hi = law.t_range[1]
    for s in (2.0 + 3.0j,):
        parts = [_quad(lambda t, part=part, s=s: float(part(np.exp(-s * t))) * float(law.survival(t)), 0.0, hi, epsrel=1e-12)
                 for part in (np.real, np.imag)]
        assert complex(law.laplace_survival(s)) == pytest.approx(complex(*parts), rel=LAPLACE_TOL)


EXTREME_S = [1e-12, 1e-8 + 1e-8j, 1e-4, 5.0, -0.3 + 0.4j, -2.0 + 0.1j, -2.0 - 0.1j, -3.0 + 1e-9j,
             1e3j, 1e6 * (1 + 1j), 1e9 - 1e9j, 1e12, 1e12j, -1e12 + 1e9j]


@pytest.mark.parametrize("name", ["exponential", "mittag_leffler", "tempered", "gamma_cm", "gamma",
                                  "deterministic", "empirical"])
def test_laplace_at_extreme_moduli_and_continuation(name):
    """|s| from 1e-12 to 1e12, both half-planes (the delayed laws only where e^{-sτ} stays a double),
    against the closed forms at 40 digits: Φ̂ and ψ̂ to 1e-13."""
    law = LAWS[name]
    with mp.workdps(40):
        for s in EXTREME_S:
            if law.delayed and s.real < -100:
                continue
            got, ref = complex(law.laplace_survival(s)), complex(_mp_closed(law, s))
            assert abs(got - ref) <= 1e-13 * abs(ref), (s, got, ref)
            got, ref = complex(law.laplace_pdf(s)), complex(_mp_pdf(law, s))
            assert abs(got - ref) <= 1e-13 * abs(ref), (s, got, ref)


@pytest.mark.parametrize("name", TUMBLERS)
def test_tumbler_laplace_at_small_and_large_moduli(name):
    """Small |s|: the Taylor series mean − s E[T²]/2 (E[T²] by quad of the independent bed time);
    large |s| in every direction: sΦ̂ → 1 with ψ̂ = 1 − sΦ̂ = O(|s|^-1/2), continuous across the
    hand-over from quadrature to the asymptotic series."""
    law = LAWS[name]
    ref = _bed(law)
    norm = law.R**2 - ref.r_lo**2
    second = _quad(lambda r: ref.time(r) ** 2 * 2 * r / norm, ref.r_lo, law.R)
    for s in (1e-12, 1e-9j, 1e-7):
        assert complex(law.laplace_survival(s)) == pytest.approx(law.mean - s * second / 2, rel=1e-14)
    t_hi = law.t_range[1]
    for mag in (1e4, 1e6, 1e9, 1e12):
        for angle in (0.0, 1.0, math.pi / 2, 2.0):
            s = mag * complex(math.cos(angle), math.sin(angle))
            if s.real * t_hi < -600:
                continue
            psi = complex(law.laplace_pdf(s))
            assert complex(s * law.laplace_survival(s)) == pytest.approx(1.0 - psi, rel=1e-14)
            assert abs(psi) < 50.0 * max(1.0, abs(np.exp(-s * t_hi))) / math.sqrt(mag)
    for arg in (0.4, math.pi / 2):  # across |s| t_max = 200, where the asymptotic series may take over
        s = np.array([199.0, 201.0]) / t_hi * np.exp(1j * arg)
        both = law.laplace_survival(s)
        assert both[1] == pytest.approx(ref.transform(complex(s[1])), rel=LAPLACE_TOL)


@pytest.mark.parametrize("name", LAWS)
def test_laplace_shapes_pdf_and_residual(name):
    law = LAWS[name]
    s = np.array([[0.3, 1.0 + 2.0j], [4.0, 0.0]])
    phi, psi = law.laplace_survival(s), law.laplace_pdf(s)
    assert phi.shape == psi.shape == s.shape and phi.dtype == complex
    assert phi[1, 1] == law.mean and psi[1, 1] == 1.0
    np.testing.assert_allclose(psi[0], 1.0 - s[0] * phi[0], rtol=1e-13)
    assert np.shape(law.laplace_survival(0.5)) == ()
    if math.isfinite(law.mean):
        np.testing.assert_allclose(law.laplace_residual(s), phi / law.mean, rtol=1e-15)
    else:
        with pytest.raises(ValueError, match="infinite mean: no equilibrium"):
            law.laplace_residual(s)


def test_exponential_closed_forms():
    law = residence.Exponential(0.7)
    t = np.array([0.0, 0.3, 2.0, 30.0])
    np.testing.assert_allclose(law.survival(t), np.exp(-t / 0.7), rtol=1e-15)
    np.testing.assert_allclose(law.pdf(t), np.exp(-t / 0.7) / 0.7, rtol=1e-15)
    s = np.array([0.1, 2.0 + 1.0j, -1.0 + 3.0j])
    np.testing.assert_allclose(law.laplace_survival(s), 0.7 / (1 + 0.7 * s), rtol=1e-15)
    np.testing.assert_allclose(law.laplace_residual(s), 1 / (1 + 0.7 * s), rtol=1e-15)


def test_mittag_leffler_tends_to_the_exponential_as_gamma_tends_to_one():
    tau = 0.8
    t = np.array([0.1, 0.5, 1.0, 2.0, 4.0])
    s = np.array([0.2, 1.0, 3.0 + 2.0j])
    errors = []
    for g in (0.99, 0.999):
        law = residence.MittagLeffler(g, tau)
        errors.append(np.abs(law.survival(t) - np.exp(-t / tau)).max())
        np.testing.assert_allclose(law.laplace_survival(s), tau / (1 + s * tau), rtol=20 * (1 - g))
    assert errors[1] < 5e-3 and errors[1] < errors[0] / 5


def test_tempered_mean_and_acceptance():
    for g, tau, cutoff in [(0.6, 0.2, 5.0), (0.05, 1.0, 1e-6), (0.3, 1.0, 1e8), (0.99, 1.0, 1.0), (0.9, 2.0, 1e-2)]:
        law = residence.TemperedPowerLaw(g, tau, cutoff)
        lam = 1 / cutoff
        assert law.mean == pytest.approx(g * tau**g * lam ** (g - 1) / (1 + (tau * lam) ** g), rel=1e-14)
        assert complex(law.laplace_survival(1e-12 / cutoff)) == pytest.approx(law.mean, rel=1e-11)
        assert min(law.acceptance) > 0.8 and max(law.acceptance) <= 1.0
        assert law.survival(0.0) == pytest.approx(1.0, abs=1e-14)  # the rule against the closed-form normalisation


# -- samplers ---------------------------------------------------------------------------


def _cdf_on_grid(law, x):
    """The law's CDF, interpolated from 4000 points (for the laws whose survival is not cheap)."""
    grid = np.unique(np.concatenate([[0.0], np.geomspace(x.min() / 2, x.max() * 2, 4000)]))
    cdf = 1.0 - law.survival(grid)
    return lambda q: np.interp(q, grid, cdf)


@pytest.mark.parametrize("name", CONTINUOUS)
def test_sampler_kolmogorov_smirnov(name):
    law = LAWS[name]
    x = law.sample(N_DRAWS, np.random.default_rng(20261216))
    assert x.shape == (N_DRAWS,) and np.all(x >= 0)
    cdf = _cdf_on_grid(law, x) if isinstance(law, residence.TemperedPowerLaw) else law.cdf
    assert stats.kstest(x, cdf).pvalue > P_MIN
    if math.isfinite(law.mean):
        assert abs(x.mean() - law.mean) < 4 * x.std() / math.sqrt(N_DRAWS)


def test_samplers_accept_seeds_and_none():
    law = LAWS["gamma"]
    np.testing.assert_array_equal(law.sample(5, 3), law.sample(5, np.random.default_rng(3)))
    assert law.sample(4, None).shape == (4,) and law.sample(0, 1).shape == (0,)
    assert law.sample_residual(np.int64(3), 2).shape == (3,)


def test_atomic_samplers():
    law = LAWS["deterministic"]
    assert np.all(law.sample(1000, 1) == 0.7)
    law = LAWS["empirical"]
    times, masses = law.atoms
    x = law.sample(N_DRAWS, 5)
    counts = np.array([(x == t).sum() for t in times])
    assert counts.sum() == N_DRAWS
    assert stats.chisquare(counts, N_DRAWS * masses).pvalue > P_MIN
    assert times.tolist() == [0.12, 0.5, 0.8, 1.7, 2.3, 4.0]
    np.testing.assert_allclose(masses, np.array([1, 2, 1, 1, 3, 1]) / 9)


def _residual_cdf(law):
    """CDF of Φ/mean: closed forms where there is one, else Φ integrated on a fine grid."""
    m = law.mean
    if isinstance(law, residence.Exponential):
        return lambda t: -np.expm1(-t / m)
    if isinstance(law, residence.Gamma):  # ∫_0^t S = t S(t) + m F_{k+1}(t)
        k, th = law.shape, law.scale
        return lambda t: (t * stats.gamma.sf(t, k, scale=th) + m * stats.gamma.cdf(t, k + 1, scale=th)) / m
    if law.atoms[0].size:
        times, masses = law.atoms
        return lambda t: np.minimum(np.asarray(t)[..., None], times) @ masses / m
    if isinstance(law, residence.TumblerBed):
        grid = np.linspace(0.0, law.t_range[1], 20001)
    else:
        grid = np.concatenate([[0.0], np.geomspace(1e-10 * m, 200 * m, 3000)])
    integral = integrate.cumulative_simpson(law.survival(grid), x=grid, initial=0.0)
    return lambda t: np.interp(t, grid, integral / m)


@pytest.mark.parametrize("name", FINITE)
def test_residual_sampler_kolmogorov_smirnov(name):
    law = LAWS[name]
    x = law.sample_residual(N_DRAWS, np.random.default_rng(7))
    assert stats.kstest(x, _residual_cdf(law)).pvalue > P_MIN


def test_infinite_mean_has_no_residual_law():
    with pytest.raises(ValueError, match=r"infinite mean: no equilibrium .* start all grains mobile"):
        LAWS["mittag_leffler"].sample_residual(10, 1)


# -- the tumbler ---------------------------------------------------------------------


@pytest.mark.parametrize("phi", [0.3, 0.5, 0.7])
@pytest.mark.parametrize("depth", [0.05, 0.1, 0.2])
def test_tumbler_mean_is_littles_law(phi, depth):
    """The flux-weighted mean bed time, by quadrature of T(r) r dr with the independent bed time,
    against the closed-form bed area over the flux (and against the module's own T(r))."""
    law = residence.TumblerBed(1.0, 2.0, phi, depth)
    ref = _bed(law)
    assert law.r_lo == pytest.approx(ref.r_lo, rel=1e-12)
    norm = law.R**2 - ref.r_lo**2
    mean = _quad(lambda r: ref.time(r) * 2 * r / norm, ref.r_lo, law.R, epsrel=1e-13)
    assert mean == pytest.approx(law.little_mean(), rel=1e-10)
    r = np.linspace(ref.r_lo, law.R, 41)[1:-1]
    np.testing.assert_allclose(law.bed_time(r), [ref.time(v) for v in r], rtol=1e-11)


def test_khan_morris_bed_law_matches_design():
    """DESIGN.md §6: mean 0.7331 s = Little's law; 10/50/90 % quantiles 0.657, 0.755, 0.789 s;
    support (0, π/ω]."""
    law = LAWS["tumbler_km05"]
    assert law.mean == pytest.approx(0.7331, abs=5e-5)
    assert law.little_mean() == law.mean
    lo, hi = law.t_range
    assert lo == 0.0 and hi == pytest.approx(math.pi / KM05.omega, rel=1e-15)
    np.testing.assert_allclose(law.bed_time([law.r_lo, law.R]), [0.0, math.pi / KM05.omega], rtol=1e-15, atol=1e-17)
    for q, expected in [(0.1, 0.657), (0.5, 0.755), (0.9, 0.789)]:
        t = optimize.brentq(lambda t, q=q: float(law.cdf(t)) - q, 1e-9, hi, xtol=1e-12)
        assert t == pytest.approx(expected, abs=5e-4)


def test_tumbler_core_case():
    """φ > 1/2 with y_s > δ₀: circles below r_lo never reach the layer; T(r) falls from 2π/ω
    (circles grazing the layer) to a minimum, then rises."""
    law = LAWS["tumbler_core"]
    assert law.surface_height > law.delta0 and law.r_lo == pytest.approx(law.surface_height - law.delta0)
    r = np.linspace(law.r_lo, law.R, 400)
    T = law.bed_time(r)
    assert T[0] == pytest.approx(2 * math.pi / law.omega, rel=1e-12)
    k = int(np.argmin(T))
    assert 0 < k < r.size - 1 and np.all(np.diff(T[: k + 1]) < 0) and np.all(np.diff(T[k:]) > 0)
    assert law.t_range == pytest.approx((T.min(), T[0]), rel=1e-5)


def test_tumbler_from_parameters():
    bed = residence.TumblerBed.from_parameters(KM05)
    assert (bed.R, bed.omega, bed.phi, bed.delta0) == (KM05.R, KM05.omega, KM05.phi, KM05.delta0)
    rates = TumblerParameters.from_rates(D=1e-6, k=200.0, beta=1 / 9, L=0.3)
    with pytest.raises(ValueError, match=r"needs the drum's geometry .*from_rates"):
        residence.TumblerBed.from_parameters(rates)
    with pytest.raises(TypeError, match="params must be a memdiff.params.TumblerParameters"):
        residence.TumblerBed.from_parameters({"R": 1.0})


# -- the dataclass side and the refusals -------------------------------------------------


def test_frozen_reprs_flags_and_numpy_scalars():
    law = residence.TemperedPowerLaw(np.float64(0.6), np.float32(0.25), np.int64(5))
    assert repr(law) == "TemperedPowerLaw(gamma=0.6, tau=0.25, cutoff=5.0)"
    assert type(law.tau) is float
    with pytest.raises(dataclasses.FrozenInstanceError):
        law.tau = 1.0
    assert repr(LAWS["tumbler_km05"]).startswith("TumblerBed(R=0.01425, omega=3.89557")
    assert repr(LAWS["empirical"]) == "Empirical(samples=<9 values in [0.12, 4]>, mean=1.61333)"
    assert residence.Empirical([1.0, 2.0]) == residence.Empirical([2.0, 1.0])
    assert hash(residence.Gamma(2, 1)) == hash(residence.Gamma(2.0, 1.0))
    delayed = {k for k, law in LAWS.items() if law.delayed}
    assert delayed == {"deterministic", "empirical", *TUMBLERS}
    assert np.shape(law.survival(1.0)) == () and law.survival([[1.0]]).shape == (1, 1)


BAD = [
    (lambda: residence.Exponential(-1.0), ValueError, r"mean must be a finite number > 0, got -1\.0"),
    (lambda: residence.Exponential(math.inf), ValueError, r"mean must be a finite number > 0, got inf"),
    (lambda: residence.MittagLeffler(1.0, 1.0), ValueError, r"gamma must be a finite number in \(0, 1\), got 1\.0"),
    (lambda: residence.MittagLeffler(0.5, 0.0), ValueError, r"tau must be a finite number > 0, got 0\.0"),
    (lambda: residence.TemperedPowerLaw(0.0, 1.0, 1.0), ValueError, r"gamma must be a finite number in \(0, 1\)"),
    (lambda: residence.TemperedPowerLaw(0.5, 1.0, -2.0), ValueError, r"cutoff must be a finite number > 0, got -2\.0"),
    (lambda: residence.TemperedPowerLaw(0.5, 1e300, 1e-300), ValueError, r"\(tau/cutoff\)\^gamma must be in"),
    (lambda: residence.Gamma(0.0, 1.0), ValueError, r"shape must be a finite number > 0, got 0\.0"),
    (lambda: residence.Gamma(1.0, np.nan), ValueError, r"mean must be a finite number > 0, got nan"),
    (lambda: residence.Deterministic(-0.5), ValueError, r"tau must be a finite number > 0, got -0\.5"),
    (lambda: residence.Empirical([]), ValueError, r"samples must not be empty"),
    (lambda: residence.Empirical([1.0, -2.0]), ValueError, r"samples must be >= 0 \(times\), got -2\.0"),
    (lambda: residence.Empirical([1.0, np.inf]), ValueError, r"samples must contain only finite values, got inf"),
    (lambda: residence.Empirical([0.0, 0.0]), ValueError, r"samples must not all be 0"),
    (lambda: residence.Empirical([[1.0]]), ValueError, r"samples must have 1 dimension"),
    (lambda: residence.TumblerBed(0.0, 1.0, 0.5, 0.1), ValueError, r"R must be a finite number > 0, got 0\.0"),
    (lambda: residence.TumblerBed(1.0, -1.0, 0.5, 0.1), ValueError, r"omega must be a finite number > 0, got -1\.0"),
    (lambda: residence.TumblerBed(1.0, 1.0, 1.0, 0.1), ValueError, r"phi must be a finite number in \(0, 1\), got 1\.0"),
    (lambda: residence.TumblerBed(1.0, 1.0, 0.5, 0.0), ValueError, r"delta0 must be a finite number > 0, got 0\.0"),
    (lambda: residence.TumblerBed(1.0, 1.0, 0.5, 1.2), ValueError, r"delta0 must be < a = sqrt\(R\^2 - y_s\^2\) = 1, .*got 1\.2"),
    (lambda: residence.TumblerBed(1.0, 1.0, 0.05, 0.3), ValueError, r"delta0 must be < R \+ y_s = 0\.19.*got 0\.3"),
    (lambda: residence.TumblerBed(1.0, 1.0, 0.7, LAWS["tumbler_core"].surface_height), ValueError,
     r"lowest point on the drum's axis"),
    (lambda: LAWS["gamma"].survival(-1.0), ValueError, r"t must be >= 0, got -1\.0"),
    (lambda: LAWS["gamma"].pdf([1.0, np.nan]), ValueError, r"t must contain only finite values, got nan"),
    (lambda: LAWS["gamma"].laplace_survival([1.0, np.inf]), ValueError, r"s must contain only finite values, got \(inf"),
    (lambda: LAWS["gamma"].laplace_pdf("a"), TypeError, r"s must be an array of real or complex numbers"),
    (lambda: LAWS["gamma"].sample(-1), ValueError, r"n must be an integer >= 0, got -1"),
    (lambda: LAWS["gamma"].sample(2.5), TypeError, r"n must be an integer >= 0, got 2\.5"),
    (lambda: LAWS["gamma"].sample(2, rng=-3), TypeError, r"rng must be None, an integer seed >= 0 or a numpy"),
    (lambda: LAWS["tumbler_km05"].bed_time(0.02), ValueError, r"r must be in \[r_lo, R\] = \[0\.001425, 0\.01425\], got 0\.02"),
]


@pytest.mark.parametrize("call, error, match", BAD, ids=[m[:40] for _, _, m in BAD])
def test_bad_inputs_are_refused_with_the_argument_named(call, error, match):
    with pytest.raises(error, match=match):
        call()
