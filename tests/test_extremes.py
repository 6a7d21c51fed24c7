"""Extreme regimes stay finite and accurate: exact solutions in the corners of (Da, β, α, T,
n_terms), the solver in the corners of (n_cells, dt, k, α), and GL's small-α warning.

Every check is against an independent reference (60-digit mpmath, the method of images,
the exact space-discrete solution). Measured values are in the docstrings.
"""

from __future__ import annotations

import contextlib
import itertools
import warnings

import mpmath as mp
import numpy as np
import pytest

import memdiff
from memdiff import TimeGrid, exact, kernels, mittag_leffler
from checks import assert_two_species_modes_match_mp
from references import (
    heat_band_images,
    memory_mode_factor,
    mittag_leffler_mp,
    ml_mode_factor,
    observed_order,
    paper_an_mp,
    semi_discrete,
    two_species_expm_mp,
)

BETA = 1.0 / 9.0


@contextlib.contextmanager
def strict():
    """Any warning is an error, and so is any overflow, invalid operation or division by
    zero (underflow to 0 is the right answer for a decayed mode and stays allowed)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
            yield


def _rel(got, ref):
    return abs(got - ref) / abs(ref)


# --- 1. exact solutions ----------------------------------------------------------------

CORNERS = list(itertools.product([1e-4, BETA, 10.0], [3.0, 10.0], [1e-8, 1e-4, 1.0, 100.0, 1e3])) + list(
    itertools.product([1e-4, BETA, 10.0], [1e-8, 1e-3, 1.0], [100.0, 1e3])
)


@pytest.mark.parametrize("beta,Da,T", CORNERS)
def test_two_species_modes_in_the_corners(beta, Da, T):
    """Da up to 10 and T up to 1e3 (tests/test_exact.py covers Da <= 1, T <= 10), modes up
    to n = 1e5, equilibrium and out-of-equilibrium starts, against 60-digit mpmath expm.
    Measured: worst relative error 7.5e-14 over all corners."""
    assert_two_species_modes_match_mp(beta, Da, T, (1, 100, 100_000),
                                      ((beta / (1 + beta), 1 / (1 + beta)), (0.3, -0.7)), guard=strict)


@pytest.mark.parametrize("Da", [1e-8, 1.0, 3.0, 10.0])
def test_paper_modes_in_the_corners(Da):
    """Eq. an_t as printed, T from 1e-8 to 1e3, n up to 100001, against mpmath.

    The band factor sinc(nπℓ) is taken from mpmath too: numpy's sinc(n·0.2) at n = 1e5 is
    off by 1.5e-11 relative only because n·0.2 is rounded before the sine (measured
    5.6e-12 with it); without it the worst measured error is below 1e-13."""
    beta, ell = BETA, 0.2
    for T in (1e-8, 10.0, 100.0, 1e3):
        for n in (1, 2, 3, 11, 57, 301, 2001, 100_001):
            with strict():
                factor = exact.paper_modes((n * np.pi) ** 2, T, beta=beta, Da=Da)
            with mp.workdps(60):
                xe = n * mp.pi * mp.mpf(ell)
                band = float(mp.sin(xe) / xe)
            ref = paper_an_mp(n, T, beta, Da, ell)
            assert np.isfinite(factor)
            if abs(ref) > 1e-280:
                assert _rel(band * factor, ref) <= 1e-12, (T, n, band * factor, ref)
            else:
                assert abs(factor) < 1e-250


def test_two_species_pulse_at_large_Da_and_late_times_is_the_mpmath_series():
    """Da = 10: the bed's modes all decay at about β/Da ≈ 0.011, so at T = 1e3 every mode
    is still e^{-11} ≈ 2e-5 of its start. The 200-mode field equals the same series built
    from 40-digit mpmath coefficients to 1e-14 (measured 2e-17)."""
    beta, Da, ell, N = BETA, 10.0, 0.2, 200
    Z = np.array([-1.0, -0.5, 0.0, 0.19, 0.21, 0.7, 1.0])
    for T in (100.0, 1e3):
        with strict():
            sol = exact.two_species_pulse(Z, T, beta=beta, Da=Da, ell=ell, n_terms=N)
        cd, cnd = np.zeros_like(Z), np.zeros_like(Z)
        for n in range(N + 1):
            band = 1.0 if n == 0 else np.sinc(n * ell)
            a, b = two_species_expm_mp((n * np.pi) ** 2, T, beta / (1 + beta) * band, band / (1 + beta), beta, Da, dps=40)
            w = (0.5 if n == 0 else 1.0) * np.cos(n * np.pi * Z)
            cd += a * w
            cnd += b * w
        np.testing.assert_allclose(sol.cd, cd, rtol=0, atol=1e-14)
        np.testing.assert_allclose(sol.cnd, cnd, rtol=0, atol=1e-14)
        assert np.abs(sol.cnd - 0.5 / (1 + beta)).max() > 1e-6  # not yet relaxed: a real check


def test_every_pulse_with_1e5_terms_is_finite_without_warnings():
    """n_terms = 1e5 over T = 1e-8 .. 1e3, (β, Da) = (1e-4, 1e-8) and (10, 10), α = 0.02 and
    0.98: no overflow, invalid value, division by zero or warning, and unit mass of the
    total fields. The trapezoid rule on 11 nodes (spacing 0.2) integrates cos(nπZ) exactly
    unless 10 | n, and those terms vanish for ℓ = 0.2 (sinc(2k) = 0), so it is exact here."""
    Z = np.linspace(-1.0, 1.0, 11)
    T = np.array([0.0, 1e-8, 1e-4, 1e-2, 1.0, 1e3])
    mass = lambda f: (f[..., 1:] + f[..., :-1]).sum(axis=-1) * 0.5 * (Z[1] - Z[0])
    with strict():
        fields = []
        for beta, Da in ((1e-4, 1e-8), (10.0, 10.0)):
            sol = exact.two_species_pulse(Z, T, beta=beta, Da=Da, ell=0.2, n_terms=100_000)
            paper = exact.paper_pulse(Z, T, beta=beta, Da=Da, ell=0.2, n_terms=100_000)
            fick = exact.fickian_pulse(Z, T, beta=beta, ell=0.2, n_terms=100_000)
            fields += [(sol.cd, beta / (1 + beta)), (sol.cnd, 1 / (1 + beta)), (sol.total, 1.0), (paper, None), (fick, beta / (1 + beta))]
        for alpha in (0.02, 0.98):
            fields.append((exact.fractional_pulse(Z, T, alpha=alpha, ell=0.2, n_terms=100_000), 1.0))
    for f, m in fields:
        assert f.shape == (T.size, Z.size) and np.isfinite(f).all()
        assert np.abs(f).max() < 10.0
        if m is not None:
            # measured <= 7e-12 at T <= 1e-4: the nodes linspace(-1, 1, 11) are rounded, and
            # cos(nπZ) at n ~ 1e5 turns that 1e-16 into ~3e-11 per term of size ~1/n
            np.testing.assert_allclose(mass(f), m, rtol=0, atol=1e-10)


@pytest.mark.parametrize("T", [1e-8, 1e-6, 1e3])
def test_fickian_pulse_extreme_times(T):
    """T = 1e-8 needs ~1e5 terms (e^{-n²π²D_F T} at n = 1e5 is e^{-99}): equals the method
    of images to 1e-10 (measured 1e-12); at T = 1e3 it is D_F/2 to round-off."""
    beta, ell = BETA, 0.2
    D_F = beta / (1 + beta)
    Z = np.array([-1.0, -0.3, 0.2 - 1e-4, 0.2, 0.2 + 1e-4, 0.5, 1.0])
    with strict():
        got = exact.fickian_pulse(Z, T, beta=beta, ell=ell, n_terms=100_000)
    ref = D_F * heat_band_images(Z, T, D_F, ell, n_images=2) if T < 1 else np.full_like(Z, D_F / 2)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10)


X_ML = np.concatenate([[0.0], np.logspace(-6, 6, 13)])


@pytest.mark.parametrize("alpha", [0.02, 0.98])
def test_mittag_leffler_extreme_alpha(alpha):
    """E_α(-x), x up to 1e6, at α = 0.02 and 0.98 (tests/test_mittag_leffler.py covers
    0.1 .. 0.9). Measured worst relative error 2.2e-15 (α = 0.02), 2.2e-14 (α = 0.98)."""
    with strict():
        got = mittag_leffler(-X_ML, alpha)
    for x, g in zip(X_ML, got):
        ref = float(mittag_leffler_mp(x, alpha))
        assert _rel(g, ref) <= 1e-12, (x, g, ref)


def _ml_asymptotic(x, alpha, terms=6):
    """E_α(-x) ~ Σ_{k=1}^{K} (-1)^{k+1} x^{-k}/Γ(1-αk): error O(x^{-K-1}), i.e. exact in
    double precision for x >= 1e6."""
    with mp.workdps(30):
        x = mp.mpf(x)
        return float(sum((-1) ** (k + 1) * x ** (-k) * mp.rgamma(1 - alpha * k) for k in range(1, terms + 1)))


@pytest.mark.parametrize("alpha", [0.02, 0.5, 0.98])
def test_mittag_leffler_beyond_1e6(alpha):
    """n_terms = 1e5 modes reach |z| = π² 1e10 ≈ 1e11 at T = 1; up to 1e14 the values agree
    with the algebraic tail to 1e-12 relative (measured <= 3e-15)."""
    x = np.logspace(6, 14, 9)
    with strict():
        got = mittag_leffler(-x, alpha)
    for xi, g in zip(x, got):
        assert _rel(g, _ml_asymptotic(xi, alpha)) <= 1e-12, (xi, g)


@pytest.mark.parametrize("alpha", [0.02, 0.98])
def test_fractional_modes_to_T_1e3(alpha):
    """E_α(-D_α x T^α) for T from 1e-8 to 1e3 where |z| <= 1e6, against mpmath."""
    D_alpha = 0.8
    checked = 0
    for T in (1e-8, 1.0, 1e3):
        for n in (1, 3, 30, 300):
            x = (n * np.pi) ** 2
            z = D_alpha * x * T**alpha
            if z > 1e6:
                continue
            with strict():
                got = float(exact.fractional_modes(x, T, alpha=alpha, D_alpha=D_alpha))
            ref = float(mittag_leffler_mp(z, alpha))
            assert _rel(got, ref) <= 1e-12, (T, n, got, ref)
            checked += 1
    assert checked >= 8


# --- 2. the solver in the corners --------------------------------------------------------

JEFF_FACTOR = memory_mode_factor(1.0, [-20.0], [20.0 * (1 + BETA)])
CORNER_CASES = [  # soe is l1 to its tolerance; it is slow only because each new dt builds its SOE
    pytest.param("jeffreys", kernels.Jeffreys(1.0, 20.0, BETA), None, JEFF_FACTOR, 2, id="jeffreys"),
    pytest.param("fickian", kernels.Fickian(0.7), None, lambda x, t: np.exp(-0.7 * x * t), 2, id="fickian"),
    pytest.param("power-l1", kernels.PowerLaw(1.0, 0.5), "l1", ml_mode_factor(0.5, 1.0), 1, id="power-l1"),
    pytest.param("power-soe", kernels.PowerLaw(1.0, 0.5), "soe", ml_mode_factor(0.5, 1.0), 1, marks=pytest.mark.slow, id="power-soe"),
    pytest.param("power-gl", kernels.PowerLaw(1.0, 0.5), "gl", ml_mode_factor(0.5, 1.0), 1, id="power-gl"),
]


def _final_error(kern, c0, T, N, scheme, ref, mass_rtol=1e-12, **kw):
    grid = memdiff.Grid(c0.size)
    sol = memdiff.solve(kern, grid, c0, t_final=T, dt=T / N, scheme=scheme, save_at=[T], **kw)
    assert sol.n_steps == N and np.isfinite(sol.c).all()
    # measured <= 1e-13 at 50 cells, 1.3e-13 (Jeffreys) and 4.1e-13 (l1) at 1e4 cells
    np.testing.assert_allclose(grid.integrate(sol.c[-1]), grid.integrate(c0), rtol=mass_rtol)
    return np.abs(sol.c[-1] - ref).max()


@pytest.mark.parametrize("name,kern,scheme,factor,order", CORNER_CASES)
def test_two_cells(name, kern, scheme, factor, order):
    """Two cells (one face, one non-trivial mode x = 2) converge at the scheme's order to
    the semi-discrete solution. Measured (T = 0.5): Jeffreys 1.86 over N = 40..320 (1.58
    over 10..80, pre-asymptotic at dt·k(1+β) = 1.1), Fickian 2.4, l1 and soe 1.05, gl 0.88."""
    c0 = np.array([1.0, 0.0])
    T = 0.5
    ref = semi_discrete(c0, 2, 1.0, T, factor)
    steps = np.array([40, 80, 160, 320]) if order == 2 else np.array([10, 20, 40, 80])
    errs = [_final_error(kern, c0, T, int(N), scheme, ref) for N in steps]
    assert observed_order(T / steps, errs) > order - 0.2, errs


@pytest.mark.parametrize(
    "kern,scheme,factor,order",
    [
        (kernels.Jeffreys(1.0, 20.0, BETA), None, lambda x, t: exact.two_species_modes(x, t, 1.0, 1 / BETA, beta=BETA, Da=0.05)[0], 2),
        (kernels.PowerLaw(1.0, 0.5), "l1", ml_mode_factor(0.5, 1.0), 1),
    ],
    ids=["jeffreys", "power-l1"],
)
def test_ten_thousand_cells(kern, scheme, factor, order):
    """1e4 cells (x up to 4e8), 100 and 200 steps to T = 0.1, band data. Measured error
    ratios 3.85 (Jeffreys: 4.9e-5 -> 1.3e-5) and 2.02 (l1: 5.0e-4 -> 2.5e-4). Mass: Jeffreys
    1.3e-13; l1 4.1e-13 after 100 steps but 9.9e-12 after 200 (docs/solver.md's 1e-13 holds
    on small grids only), so the bound here is 3e-11."""
    grid = memdiff.Grid(10_000)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    T = 0.1
    ref = semi_discrete(c0, 10_000, 1.0, T, factor)
    e1, e2 = (_final_error(kern, c0, T, N, scheme, ref, mass_rtol=3e-11) for N in (100, 200))
    assert e1 < (1e-4 if order == 2 else 1e-3)
    assert abs(np.log2(e1 / e2) - order) < 0.2, (e1, e2)


def _asymptotic_constant(kern, c0, T, scheme, ref, order):
    Ns = (32, 64, 128)
    errs = [_final_error(kern, c0, T, N, scheme, ref) for N in Ns]
    return float(np.exp(np.mean([np.log(e) + order * np.log(N / T) for e, N in zip(errs, Ns)])))


BIG_STEP_XFAIL = pytest.mark.xfail(
    strict=True,
    reason="gl at T = 1: one step errs 15-17x the extrapolated C dt (0.22 on the band, whose "
    "exact deviation from the mean is only 0.067); its fine-step errors also change sign (order 0.1 on cos)",
)


@pytest.mark.parametrize("T", [0.1, pytest.param(1.0, id="1.0")])
@pytest.mark.parametrize("which", ["band", "cos"])
@pytest.mark.parametrize("name,kern,scheme,factor,order", CORNER_CASES)
def test_one_and_two_huge_steps(name, kern, scheme, factor, order, which, T, request):
    """dt >= t_final/2: one step (dt = 2T and dt = T) and two steps (dt = 0.6T). Stable
    (finite, mass to 1e-13, L2 norm not above the start) and in the scheme's accuracy
    class: error <= 10 C dt^p with C, p the scheme's error constant fitted over N = 32..128
    and its order. Measured err/(C dt^p): Jeffreys <= 0.44, Fickian <= 6.0 (cos, T = 0.1;
    two steps at T = 1 leave 9e-2 on the band against an exact deviation of 9e-4: BDF2's lag of
    the whole first step), l1 = soe <= 3.3, gl <= 5.2 at T = 0.1 but 15-17 at T = 1 (xfail)."""
    if name == "power-gl" and T == 1.0:
        request.applymarker(BIG_STEP_XFAIL)
    grid = memdiff.Grid(50)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0) if which == "band" else 1 + np.cos(np.pi * grid.z)
    ref = semi_discrete(c0, 50, 1.0, T, factor)
    C = _asymptotic_constant(kern, c0, T, scheme, ref, order)
    for dt in (2 * T, T, 0.6 * T):
        sol = memdiff.solve(kern, grid, c0, t_final=T, dt=dt, scheme=scheme)
        n = sol.n_steps
        assert n == (1 if dt >= T else 2) and np.isfinite(sol.c).all()
        l2 = np.sqrt((sol.c**2).sum(axis=1))
        assert l2.max() <= l2[0] * (1 + 1e-12)
        np.testing.assert_allclose(sol.mass(), grid.integrate(c0), rtol=1e-13)
        err = np.abs(sol.c[-1] - ref).max()
        assert err <= 10 * C * (T / n) ** order, (dt, err, C * (T / n) ** order)


def test_steps_far_below_the_memory_time():
    """k = 1e3 (memory time 9e-4), dt = 1e-7 .. 4e-7 to T = 1e-4 (up to 1000 steps): no
    round-off build-up from tiny increments; second order. Measured 5.8e-9, 2.3e-8, 9.3e-8
    (band), 2.1e-11 .. 3.4e-10 (cos)."""
    grid = memdiff.Grid(50)
    kern = kernels.Jeffreys(1.0, 1e3, BETA)
    factor = memory_mode_factor(1.0, [-1e3], [1e3 * (1 + BETA)])
    T = 1e-4
    for c0, bound in ((np.where(np.abs(grid.z) < 0.2, 2.5, 0.0), 1e-8), (1 + np.cos(np.pi * grid.z), 5e-11)):
        ref = semi_discrete(c0, 50, 1.0, T, factor)
        steps = np.array([250, 500, 1000])
        errs = [_final_error(kern, c0, T, int(N), None, ref) for N in steps]
        assert errs[-1] < bound, errs
        assert abs(observed_order(T / steps, errs) - 2.0) < 0.1, errs


def _mp_jeffreys_factor(beta, k):
    """Per-mode c_d factor from the 40-digit two-species matrix exponential (Da = 1/k)."""
    return lambda x, t: np.array([two_species_expm_mp(xi, t, 1.0, 1.0 / beta, beta, 1.0 / k, dps=40)[0] for xi in x])


@pytest.mark.parametrize("k", [1e4, 1e6, 1e8])
def test_jeffreys_stiff_memory_large_beta(k):
    """k up to 1e8 (Da = 1e-8) with β = 10, dt·k from 5e4 to 5e8: second order from the
    first refinement. Measured 7.8e-4, 1.9e-4, 4.7e-5, 1.2e-5 (order 2.01-2.02)."""
    grid = memdiff.Grid(50)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    T = 0.1
    ref = semi_discrete(c0, 50, 1.0, T, _mp_jeffreys_factor(10.0, k))
    steps = np.array([20, 40, 80, 160])
    errs = [_final_error(kernels.Jeffreys(1.0, k, 10.0), c0, T, int(N), None, ref) for N in steps]
    assert abs(observed_order(T / steps, errs) - 2.0) < 0.1, errs
    assert errs[-1] < 2e-5


@pytest.mark.parametrize("k,floor", [(1e4, 8.6e-3), (1e6, 1.1e-4), (1e8, 8.9e-7)])
def test_jeffreys_stiff_memory_small_beta_error_floor(k, floor):
    """β = 1e-4: the solver stays finite and conservative, but while dt·k >> 1 the error does
    not fall with dt. Measured (band, T = 0.1, N = 20..160): k = 1e4: 6.1e-3, 6.1e-3, 7.9e-3,
    8.5e-3 (then 3.1e-3 at N = 1280, 3.4e-4 at 5120 once dt·k < 1); k = 1e6: 1.1e-4 flat;
    k = 1e8: 7.2e-7 .. 8.8e-7. The start-up sub-steps are capped at 1/(4·stiffness), so the
    transient's O((k h1)²) error is a fixed fraction of the x/k part it misplaces, and the
    net flux is the 1/β-times smaller difference of local and memory parts, which
    amplifies it. This pins the floor (a regression guard); the second-order claim
    for this regime is the strict xfail below."""
    grid = memdiff.Grid(50)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    T = 0.1
    ref = semi_discrete(c0, 50, 1.0, T, _mp_jeffreys_factor(1e-4, k))
    errs = [_final_error(kernels.Jeffreys(1.0, k, 1e-4), c0, T, N, None, ref) for N in (20, 40, 80, 160)]
    assert max(errs) < 1.2 * floor, errs


@pytest.mark.xfail(strict=True, reason="β = 1e-4, dt·k >> 1: a dt-independent start-up error floor (see above)")
def test_jeffreys_small_beta_second_order_while_dt_k_large():
    grid = memdiff.Grid(50)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    T, k = 0.1, 1e6
    ref = semi_discrete(c0, 50, 1.0, T, _mp_jeffreys_factor(1e-4, k))
    steps = np.array([20, 40, 80, 160])
    errs = [_final_error(kernels.Jeffreys(1.0, k, 1e-4), c0, T, int(N), None, ref) for N in steps]
    assert observed_order(T / steps, errs) > 1.8, errs


def _graded_errors(alpha, scheme, grading, steps):
    grid = memdiff.Grid(20)
    c0 = 1 + np.cos(np.pi * grid.z)
    factor = ml_mode_factor(alpha, 1.0)
    worst, final = [], []
    for N in steps:
        sol = memdiff.solve(kernels.PowerLaw(1.0, alpha), grid, c0, time_grid=TimeGrid.graded(1.0, int(N), grading), scheme=scheme)
        assert np.isfinite(sol.c).all()
        np.testing.assert_allclose(sol.mass(), grid.integrate(c0), rtol=1e-13)
        e = np.abs(sol.c[1:] - np.array([semi_discrete(c0, 20, 1.0, t, factor) for t in sol.t[1:]])).max(axis=1)
        worst.append(e.max())
        final.append(e[-1])
    return np.array(worst), np.array(final)


@pytest.mark.parametrize("scheme", ["l1", pytest.param("soe", marks=pytest.mark.slow)])
def test_power_law_alpha_098_graded(scheme):
    """α = 0.98, r = (2-α)/α = 1.04 and r = 2: first order at the worst time and at T = 1
    (the solution is nearly e^{-λt}: L1's order there is 2-α ≈ 1). Measured worst-time
    errors 1.7e-2 .. 2.1e-3 (r = 1.04) and 7.9e-3 .. 9.6e-4 (r = 2), order 0.98 and 1.01;
    final 5.1e-5 .. 5.8e-6 (order 1.05); soe equal to l1 to 3 digits."""
    steps = np.array([100, 200, 400, 800])
    for r in (2 / 0.98 - 1, 2.0):
        worst, final = _graded_errors(0.98, scheme, r, steps)
        assert abs(observed_order(1 / steps, worst) - 1.0) < 0.1, worst
        assert abs(observed_order(1 / steps, final) - 1.0) < 0.15, final
        assert final[-1] < 1e-5


@pytest.mark.parametrize("scheme", ["l1", pytest.param("soe", marks=pytest.mark.slow)])
def test_power_law_alpha_002_graded_final_time(scheme):
    """α = 0.02 on r = 2: at T = 1 second order (measured 8.4e-8 .. 1.3e-9, order 1.99-2.00;
    uniform grids give first order, 8.3e-6 .. 1.0e-6). The worst-time error cannot converge:
    E_α(-x t^α) has moved by 1 - t^{0.02} ≈ 40% already at t = 1e-20, so no representable first
    step resolves the start (measured 1.9e-3 .. 2.1e-3, flat, for r = 1 and 2)."""
    steps = np.array([100, 200, 400])
    worst, final = _graded_errors(0.02, scheme, 2.0, steps)
    assert abs(observed_order(1 / steps, final) - 2.0) < 0.1, final
    assert final[-1] < 1e-8
    assert worst.max() < 3e-3  # bounded, though not convergent


def test_power_law_alpha_002_strongly_graded_l1():
    """r = 10 (t_1 = 1e-20 at N = 100). The L1 weights [(t_n - t_{j-1})^{1-α} - (t_n - t_j)^{1-α}]/(t_j - t_{j-1})
    cancelled catastrophically when t_j - t_{j-1} << t_n, and graded l1 did not converge (7.4e-2 at
    T = 1 for N = 100 .. 800) while soe on the same grid gave 1.5e-8. Formed as
    u^{1-α} expm1((1-α) log1p(h/u)), l1 now gives 1.5e-8, 4.3e-9, 1.2e-9 at N = 100, 200, 400 (order 1.8)."""
    _, final = _graded_errors(0.02, "l1", 10.0, np.array([100, 200]))
    assert final[-1] < 1e-8 and final[0] / final[1] > 3.0, final


# --- 3. Grünwald-Letnikov near α = 0 ---------------------------------------------------


def _gl_l1_errors(alpha, c0, T=0.1, steps=(100, 200, 400, 800)):
    grid = memdiff.Grid(c0.size)
    ref = semi_discrete(c0, c0.size, 1.0, T, ml_mode_factor(alpha, 1.0))
    out = {}
    for scheme in ("gl", "l1"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            kern = kernels.PowerLaw(1.0, alpha)
            run = lambda N, scheme=scheme, kern=kern: memdiff.solve(kern, grid, c0, t_final=T, dt=T / N, scheme=scheme, save_at=[T])
            out[scheme] = np.array([np.abs(run(N).c[-1] - ref).max() for N in steps])
    return np.array(steps), out


@pytest.mark.parametrize("alpha,gap", [(0.05, 5.0), (0.1, 3.0), (0.5, None)])
def test_gl_order_near_alpha_zero(alpha, gap):
    """GL's order does not collapse as α -> 0 (measured 1.05 at α = 0.05, 1.10 at 0.1, 0.90-0.93
    at 0.5; 1.02 at 0.02), but its error constant grows while L1's shrinks: GL/L1 error ratio
    5.8-6.4 (cos) and 10.8-12 (band) at α = 0.05, 3.3-4.1 and 6.4-7.9 at 0.1, 0.8 at 0.5."""
    grid = memdiff.Grid(50)
    for c0 in (1 + np.cos(np.pi * grid.z), np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)):
        steps, errs = _gl_l1_errors(alpha, c0)
        assert abs(observed_order(0.1 / steps, errs["gl"]) - 1.0) < 0.15, errs
        assert abs(observed_order(0.1 / steps, errs["l1"]) - 1.0) < 0.05, errs
        ratio = errs["gl"] / errs["l1"]
        if gap is not None:
            assert ratio.min() > gap, ratio
        else:
            assert ratio.max() < 1.0, ratio


@pytest.mark.parametrize("alpha", [0.02, 0.05, 0.099])
def test_gl_warns_below_the_threshold(alpha):
    grid = memdiff.Grid(8)
    with pytest.warns(RuntimeWarning, match=r"scheme 'gl' with alpha=.* < 0\.1: .*Use scheme='l1', or 'soe' on a graded") as rec:
        memdiff.solve(kernels.PowerLaw(1.0, alpha), grid, np.ones(8), t_final=0.01, dt=0.001, scheme="gl")
    assert rec[0].filename == __file__  # points at the caller of solve()


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.5, 0.9])
def test_gl_does_not_warn_at_or_above_the_threshold(alpha):
    grid = memdiff.Grid(8)
    with strict():
        memdiff.solve(kernels.PowerLaw(1.0, alpha), grid, np.ones(8), t_final=0.01, dt=0.001, scheme="gl")
        memdiff.solve(kernels.PowerLaw(1.0, 0.05), grid, np.ones(8), t_final=0.01, dt=0.001, scheme="l1")
