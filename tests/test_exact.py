"""Exact solutions against independent references: matrix exponentials (scipy and
mpmath), the paper's printed formula in mpmath, the method of images, and limits."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial.legendre import leggauss

from memdiff import exact
from checks import assert_two_species_modes_match_mp
from references import heat_band_images, paper_an_mp

BETA_1_9 = 1.0 / 9.0


def _system(x, beta, Da):
    return np.array([[-x - 1.0 / Da, beta / Da], [1.0 / Da, -beta / Da]])


def _rel_err(got, ref):
    return abs(got - ref) / abs(ref)


# --- two-species modes vs matrix exponentials ---------------------------------------

SCIPY_GRID = list(
    itertools.product(
        [0.01, BETA_1_9, 0.5, 2.0, 10.0],  # beta, including beta > 1
        [1e-6, 1e-4, 1e-3, 1e-2, 0.1, 1.0],  # Da
        [1e-3, 1e-2, 0.1, 1.0],  # T
    )
)


@pytest.mark.parametrize("beta,Da,T", SCIPY_GRID)
def test_two_species_modes_match_scipy_expm(beta, Da, T):
    """Per coefficient, <= 1e-12 relative to scipy.linalg.expm.

    scipy's scaling-and-squaring is accurate relative to the largest entry of
    exp(MT); with ||MT|| ~ 1e4..1e6 (Da <= 1e-4) its small entries carry errors
    up to ~1e-10 that our closed form does not have (the mpmath test below shows
    the closed form is right there). So the 1e-12 comparison with scipy is made
    where ||MT||_1 <= 2e3; stiffer cases are checked against 60-digit mpmath.
    """
    v0 = np.array([beta / (1 + beta), 1 / (1 + beta)])
    checked = 0
    for n in range(0, 40):
        x = (n * np.pi) ** 2
        M = _system(x, beta, Da)
        if np.abs(M).sum(axis=0).max() * T > 2e3:
            continue
        ref = scipy.linalg.expm(M * T) @ v0
        a, b = exact.two_species_modes(x, T, v0[0], v0[1], beta=beta, Da=Da)
        for got, r in ((a, ref[0]), (b, ref[1])):
            if abs(r) > 1e-280:
                assert _rel_err(got, r) <= 1e-12, (n, got, r)
                checked += 1
    if Da >= 1e-2:
        assert checked > 0


MP_GRID = list(
    itertools.product(
        [1e-4, BETA_1_9, 1.0, 3.0, 10.0],  # beta
        [1e-8, 1e-6, 1e-3, 1.0],  # Da
        [1e-8, 1e-4, 0.1, 10.0],  # T
    )
)


@pytest.mark.parametrize("beta,Da,T", MP_GRID)
def test_two_species_modes_match_mpmath_expm_extremes(beta, Da, T):
    """Equilibrium and non-equilibrium starts, modes up to n = 1e5, Da down to 1e-8."""
    assert_two_species_modes_match_mp(beta, Da, T, (1, 7, 100, 10_000, 100_000),
                                      ((beta / (1 + beta), 1 / (1 + beta)), (1.0, 0.0), (0.0, 1.0), (0.3, -0.7)))


def test_two_species_pulse_is_the_expm_series():
    """The fields equal the cosine series built from scipy expm coefficients."""
    beta, Da, ell, N = 0.4, 0.05, 0.3, 60
    Z = np.linspace(-1, 1, 37)
    T = np.array([0.0, 0.003, 0.05, 0.7])
    sol = exact.two_species_pulse(Z, T, beta=beta, Da=Da, ell=ell, n_terms=N)
    for i, t in enumerate(T):
        cd = np.zeros_like(Z)
        cnd = np.zeros_like(Z)
        for n in range(N + 1):
            band = 1.0 if n == 0 else np.sin(n * np.pi * ell) / (n * np.pi * ell)
            v = scipy.linalg.expm(_system((n * np.pi) ** 2, beta, Da) * t) @ np.array(
                [beta / (1 + beta), 1 / (1 + beta)]
            )
            w = (0.5 if n == 0 else 1.0) * band * np.cos(n * np.pi * Z)
            cd += v[0] * w
            cnd += v[1] * w
        np.testing.assert_allclose(sol.cd[i], cd, rtol=0, atol=1e-12)
        np.testing.assert_allclose(sol.cnd[i], cnd, rtol=0, atol=1e-12)
        np.testing.assert_allclose(sol.total[i], cd + cnd, rtol=0, atol=1e-12)


# --- the paper's printed solution ---------------------------------------------------


@pytest.mark.parametrize("Da", [5e-3, 5e-2, 1e-6, 0.5])
@pytest.mark.parametrize("T", [1e-6, 0.01, 0.1, 1.0])
def test_paper_modes_match_printed_formula_in_mpmath(Da, T):
    beta, ell = BETA_1_9, 0.2
    for n in (1, 2, 3, 11, 57, 301, 2001):  # n*ell not an integer: sinc(n pi ell) != 0
        x = (n * np.pi) ** 2
        got = np.sinc(n * ell) * exact.paper_modes(x, T, beta=beta, Da=Da)
        ref = paper_an_mp(n, T, beta, Da, ell)
        if abs(ref) > 1e-280:
            assert _rel_err(got, ref) <= 1e-12, (n, got, ref)


def test_paper_pulse_field_matches_printed_series():
    beta, Da, ell, N = BETA_1_9, 5e-3, 0.2, 80
    Z = np.array([-1.0, -0.55, -0.2, 0.0, 0.13, 0.2, 0.9])
    for T in (0.01, 0.1, 1.0):
        ref = np.full_like(Z, 0.5)
        for n in range(1, N + 1):
            ref += paper_an_mp(n, T, beta, Da, ell) * np.cos(n * np.pi * Z)
        ref *= beta / (1 + beta)
        got = exact.paper_pulse(Z, T, beta=beta, Da=Da, ell=ell, n_terms=N)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13)


def test_paper_and_consistent_solutions_differ_as_documented():
    """γ = Da vs γ = 1: different initial slopes; the printed one keeps C_d's jumps."""
    beta, Da, ell = BETA_1_9, 5e-3, 0.2
    n = np.arange(1, 6)
    x = (n * np.pi) ** 2
    h = 1e-9
    slope_paper = (exact.paper_modes(x, h, beta=beta, Da=Da) - 1.0) / h
    a, _ = exact.two_species_modes(x, h, 1.0, 1.0 / beta, beta=beta, Da=Da)
    slope_consistent = (a - 1.0) / h
    np.testing.assert_allclose(slope_paper, -x * Da, rtol=1e-5)
    np.testing.assert_allclose(slope_consistent, -x, rtol=1e-5)
    # the jump of C_d across Z = ell at T = 0.01: persistent in the paper's solution,
    # gone from the consistent c_d (it lives in c_nd there)
    def jump(f, h):
        v = f(np.array([ell - h, ell + h]))
        return v[0] - v[1]

    paper = lambda Z: exact.paper_pulse(Z, 0.01, beta=beta, Da=Da, ell=ell, n_terms=100_000)
    cons = lambda Z: exact.two_species_pulse(Z, 0.01, beta=beta, Da=Da, ell=ell, n_terms=100_000)
    band_jump = beta / (1 + beta) / (2 * ell)
    # a jump stays as h shrinks; a continuous profile's difference shrinks like h
    assert jump(paper, 1e-4) > 0.5 * band_jump
    assert jump(paper, 1e-4) > 0.9 * jump(paper, 1e-3)
    d3, d4 = jump(lambda Z: cons(Z).cd, 1e-3), jump(lambda Z: cons(Z).cd, 1e-4)
    assert 8.0 < d3 / d4 < 12.0
    cnd_jump = 1 / (1 + beta) / (2 * ell) * np.exp(-beta * 0.01 / Da)
    assert jump(lambda Z: cons(Z).cnd, 1e-4) > 0.9 * cnd_jump


@pytest.mark.parametrize("Da", [1e-6, 5e-3, 5e-2, 0.7])
def test_gamma_zero_is_the_bed_species(Da):
    """The printed form with γ = 0 is exactly β c_nd of the two-species band: both solve
    Eq. coeff_ode with a'(0) = 0. So Eq. an_t (γ = Da) is β c_nd up to O(Da)."""
    beta = BETA_1_9
    x = (np.arange(0, 50) * np.pi) ** 2
    T = np.array([[1e-5], [0.01], [0.3], [3.0]])
    _, b = exact.two_species_modes(x, T, 1.0, 1.0 / beta, beta=beta, Da=Da)
    np.testing.assert_allclose(exact.paper_modes(x, T, beta=beta, Da=Da, gamma=0.0), beta * b, rtol=1e-12, atol=1e-300)
    gap = np.abs(exact.paper_modes(x, T, beta=beta, Da=Da) - beta * b).max()
    assert gap < 2 * Da


# --- Fickian and fractional ---------------------------------------------------------


@pytest.mark.parametrize("T", [1e-3, 0.01, 0.1, 1.0])
def test_fickian_pulse_matches_method_of_images(T):
    beta, ell = BETA_1_9, 0.2
    D_F = beta / (1 + beta)
    Z = np.linspace(-1, 1, 201)
    got = exact.fickian_pulse(Z, T, beta=beta, ell=ell, n_terms=3000)
    ref = D_F * heat_band_images(Z, T, D_F, ell)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13)


@pytest.mark.parametrize("D_alpha", [0.3, 1.0, 2.5])
def test_fractional_pulse_at_alpha_one_is_the_heat_equation(D_alpha):
    Z = np.linspace(-1, 1, 101)
    T = np.array([0.002, 0.05, 0.4])
    got = exact.fractional_pulse(Z, T, alpha=1.0, ell=0.25, D_alpha=D_alpha, n_terms=2000)
    for i, t in enumerate(T):
        ref = heat_band_images(Z, t, D_alpha, 0.25)
        np.testing.assert_allclose(got[i], ref, rtol=0, atol=1e-12)


def test_fractional_modes_solve_the_mode_equation():
    """a' = -D_α x ₀D^{1-α} a  <=>  a(T) = 1 - D_α x I^α[a](T): check the integral form."""
    from scipy.integrate import quad
    from scipy.special import gamma

    alpha, D_alpha, x, T = 0.6, 0.8, 2.0, 0.7
    a = lambda t: float(exact.fractional_modes(x, t, alpha=alpha, D_alpha=D_alpha))
    integral, _ = quad(lambda s: a(s), 0, T, weight="alg", wvar=(0, alpha - 1), epsabs=1e-13)
    # quad's 'alg' weight is (s-0)^0 (T-s)^(alpha-1)
    lhs = a(T)
    rhs = 1.0 - D_alpha * x * integral / gamma(alpha)
    assert abs(lhs - rhs) < 1e-10


# --- limits and conservation --------------------------------------------------------


@pytest.mark.parametrize("T", [0.01, 0.1, 1.0])
def test_both_jeffreys_solutions_tend_to_fickian_as_Da_to_zero(T):
    """The difference to Eq. cd_exact_soln_pulse_Da0 shrinks like Da (measured order 1)."""
    Z = np.linspace(-1, 1, 401)
    Das = np.array([1e-4, 1e-5, 1e-6])
    f = exact.fickian_pulse(Z, T, beta=BETA_1_9, ell=0.2, n_terms=4000)
    for solver in (
        lambda Da: exact.two_species_pulse(Z, T, beta=BETA_1_9, Da=Da, ell=0.2, n_terms=4000).cd,
        lambda Da: exact.paper_pulse(Z, T, beta=BETA_1_9, Da=Da, ell=0.2, n_terms=4000),
    ):
        diff = np.array([np.abs(solver(Da) - f).max() for Da in Das])
        order = np.polyfit(np.log(Das), np.log(diff), 1)[0]
        assert abs(order - 1.0) < 0.1, (diff, order)
        assert diff[-1] < 1e-4


@pytest.mark.parametrize("beta", [BETA_1_9, 2.0])
def test_long_time_limit(beta):
    Z = np.linspace(-1, 1, 21)
    sol = exact.two_species_pulse(Z, 1e3, beta=beta, Da=0.05, ell=0.2)
    np.testing.assert_allclose(sol.cd, beta / (1 + beta) * 0.5, rtol=1e-12)
    np.testing.assert_allclose(sol.cnd, 1 / (1 + beta) * 0.5, rtol=1e-12)
    np.testing.assert_allclose(sol.total, 0.5, rtol=1e-12)
    paper = exact.paper_pulse(Z, 1e3, beta=beta, Da=0.05, ell=0.2)
    np.testing.assert_allclose(paper, beta / (1 + beta) * 0.5, rtol=1e-12)
    frac = exact.fractional_pulse(Z, 1e3, alpha=0.9, ell=0.2, n_terms=50)
    # E_0.9(-pi^2 1e3^0.9) ~ 1e-4: the fractional band relaxes only algebraically
    assert np.abs(frac - 0.5).max() < 1e-3


def _integral(f, n_panels=100, order=24):
    """Composite Gauss-Legendre on [-1, 1] (exact to round-off for the truncated series)."""
    nodes, weights = leggauss(order)
    edges = np.linspace(-1, 1, n_panels + 1)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    Z = (mid[:, None] + half[:, None] * nodes[None, :]).ravel()
    W = (half[:, None] * weights[None, :]).ravel()
    return W @ f(Z)


def test_mass_is_constant_in_time():
    T = np.array([0.0, 1e-4, 0.01, 0.1, 1.0, 10.0])
    kw = dict(T=T, ell=0.2, n_terms=300)
    beta, Da = BETA_1_9, 5e-3
    cd = _integral(lambda Z: exact.two_species_pulse(Z, beta=beta, Da=Da, **kw).cd.T)
    tot = _integral(lambda Z: exact.two_species_pulse(Z, beta=beta, Da=Da, **kw).total.T)
    paper = _integral(lambda Z: exact.paper_pulse(Z, beta=beta, Da=Da, **kw).T)
    fick = _integral(lambda Z: exact.fickian_pulse(Z, beta=beta, **kw).T)
    frac = _integral(lambda Z: exact.fractional_pulse(Z, alpha=0.5, **kw).T)
    for got, want in ((cd, 0.1), (tot, 1.0), (paper, 0.1), (fick, 0.1), (frac, 1.0)):
        np.testing.assert_allclose(got, want, rtol=1e-12)


def test_initial_band_with_gibbs_ringing():
    Z = np.array([-0.9, -0.5, 0.0, 0.1, 0.5, 0.9])
    inside = np.abs(Z) < 0.2
    band = np.where(inside, 1 / 0.4, 0.0)
    sol = exact.two_species_pulse(Z, 0.0, beta=BETA_1_9, Da=0.01, ell=0.2, n_terms=5000)
    np.testing.assert_allclose(sol.total, band, atol=1e-3)
    np.testing.assert_allclose(sol.cd, 0.1 * band, atol=1e-4)
    np.testing.assert_allclose(exact.fractional_pulse(Z, 0.0, alpha=0.5, ell=0.2, n_terms=5000), band, atol=1e-3)


def test_lanczos_sigma_suppresses_gibbs_overshoot():
    Z = np.linspace(0.1, 0.3, 2001)
    raw = exact.fickian_pulse(Z, 0.0, beta=1.0, ell=0.2, n_terms=200)
    smooth = exact.fickian_pulse(Z, 0.0, beta=1.0, ell=0.2, n_terms=200, sigma=True)
    top = 0.5 / 0.4
    assert raw.max() > 1.08 * top  # the ~9% Gibbs overshoot
    assert smooth.max() < 1.005 * top


def test_extremes_stay_finite():
    Z = np.linspace(-1, 1, 51)
    T = np.logspace(-8, 3, 12)
    for Da in (1e-8, 1e-3, 10.0):
        sol = exact.two_species_pulse(Z, T, beta=BETA_1_9, Da=Da, ell=0.2, n_terms=100_000)
        paper = exact.paper_pulse(Z, T, beta=BETA_1_9, Da=Da, ell=0.2, n_terms=100_000)
        for f in (sol.cd, sol.cnd, paper):
            assert np.isfinite(f).all()
            assert np.abs(f).max() < 10.0
    frac = exact.fractional_pulse(Z, T, alpha=0.3, ell=0.2, n_terms=20_000)
    assert np.isfinite(frac).all() and np.abs(frac).max() < 10.0


# --- shapes and bad input -----------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    beta=st.floats(1e-3, 20.0),
    Da=st.floats(1e-8, 5.0),
    ell=st.floats(0.01, 1.0),
    T=st.lists(st.floats(0.0, 100.0), min_size=1, max_size=4),
    nz=st.integers(1, 7),
    scalar_T=st.booleans(),
)
def test_property_shapes_finiteness_mass(beta, Da, ell, T, nz, scalar_T):
    Tin = T[0] if scalar_T else np.array(T)
    Z = np.linspace(-1, 1, nz).reshape(1, nz) if nz > 3 else np.linspace(-1, 1, nz)
    sol = exact.two_species_pulse(Z, Tin, beta=beta, Da=Da, ell=ell, n_terms=64)
    expected = np.shape(Tin) + Z.shape
    assert sol.cd.shape == sol.cnd.shape == sol.total.shape == expected
    assert np.isfinite(sol.total).all()
    mass = _integral(
        lambda z: exact.two_species_pulse(z, Tin, beta=beta, Da=Da, ell=ell, n_terms=64).total.T,
        n_panels=20,
    )
    np.testing.assert_allclose(mass, 1.0, rtol=1e-12)
    paper = exact.paper_pulse(Z, Tin, beta=beta, Da=Da, ell=ell, n_terms=64)
    assert paper.shape == expected and np.isfinite(paper).all()


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(beta=-1.0), "beta"),
        (dict(beta=0.0), "beta"),
        (dict(Da=0.0), "Da"),
        (dict(Da=np.nan), "Da"),
        (dict(ell=0.0), "ell"),
        (dict(ell=1.5), "ell"),
        (dict(Z=[0.0, 1.2]), "Z"),
        (dict(Z=[0.0, np.inf]), "Z"),
        (dict(Z=[]), "Z"),
        (dict(T=-0.1), "T"),
        (dict(T=[[0.1]]), "T"),
        (dict(n_terms=0), "n_terms"),
    ],
)
def test_bad_input_names_the_argument(kwargs, name):
    args = dict(Z=[0.0, 0.5], T=0.1, beta=BETA_1_9, Da=0.01, ell=0.2) | kwargs
    with pytest.raises(ValueError, match=rf"^{name} must"):
        exact.two_species_pulse(**args)


def test_bad_fractional_input():
    with pytest.raises(ValueError, match="^alpha must .*\\(0, 1\\]"):
        exact.fractional_pulse([0.0], 0.1, alpha=1.5, ell=0.2)
    with pytest.raises(ValueError, match="^D_alpha must"):
        exact.fractional_pulse([0.0], 0.1, alpha=0.5, ell=0.2, D_alpha=-1)
    with pytest.raises(TypeError, match="^n_terms must be an integer"):
        exact.fickian_pulse([0.0], 0.1, beta=1.0, ell=0.2, n_terms=10.5)
