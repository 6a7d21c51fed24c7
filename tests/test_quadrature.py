"""Convolution rules as data: weight identities, exactness, and the scheme registry."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.special import gamma, gammaln

from memdiff import _loops, _numba, kernels, quadrature
from memdiff.quadrature import exponential_phi, gl_weights, l1_weights


@settings(max_examples=30, deadline=None)
@given(order=st.floats(0.02, 0.98), n=st.integers(1, 3000))
def test_gl_weights_are_binomial_and_partial_sums_vanish(order, n):
    w = gl_weights(order, n)
    assert w[0] == 1.0 and np.all(w[1:] < 0)
    # coefficients of (1 - z)^order; partial sums are those of (1 - z)^(order - 1):
    # sum_{j<=m} w_j = Gamma(m + 1 - order) / (Gamma(1 - order) Gamma(m + 1)) -> 0
    m = np.array([n])
    expected = np.exp(gammaln(m + 1 - order) - gammaln(1 - order) - gammaln(m + 1))
    np.testing.assert_allclose(w.sum(), expected, rtol=1e-10)
    assert w.sum() < 1.0 / gamma(1 - order) * n ** (-order) * 1.01


@settings(max_examples=30, deadline=None)
@given(alpha=st.floats(0.02, 0.98), n=st.integers(2, 2000))
def test_l1_weights_positive_decreasing_and_flux_weights_negative(alpha, n):
    b = l1_weights(alpha, n)
    assert b[0] == 1.0 and np.all(b > 0) and np.all(np.diff(b) < 0)
    r = _numba.reciprocal_series(b)
    # b log-convex => 1/b(z) has r_0 > 0 and r_j <= 0 for j >= 1 (Kaluza), partial sums -> 0+
    assert r[0] == 1.0 and np.all(r[1:] <= 0)
    assert 0 < r.sum() < 1


def test_reciprocal_series_inverts_the_convolution():
    rng = np.random.default_rng(0)
    b = np.concatenate([[2.0], rng.random(300)])
    r = _numba.reciprocal_series(b)
    conv = np.convolve(b, r)[: b.size]
    np.testing.assert_allclose(conv, np.r_[1.0, np.zeros(b.size - 1)], atol=1e-9 * np.abs(r).max())
    np.testing.assert_allclose(_loops.reciprocal_series(b), r, rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("u", [0.0, 1e-9, 1e-4, 0.05, 0.0999, 0.1, 0.5, 3.0, 50.0, 800.0])
def test_exponential_phi_is_exact(u):
    dt = 0.37
    a = u / dt
    p0, p1 = exponential_phi(np.array([a]), dt)
    with mp.workdps(40):
        A, h = mp.mpf(u) / mp.mpf(dt), mp.mpf(dt)
        r0 = float(mp.quad(lambda s: mp.exp(-A * (h - s)) * s / h, [0, h]))
        r1 = float(mp.quad(lambda s: mp.exp(-A * (h - s)) * (1 - s / h), [0, h]))
    np.testing.assert_allclose([p0[0], p1[0]], [r0, r1], rtol=1e-13)


def test_product_hat_integrals_are_exact_for_exponentials():
    k = kernels.Jeffreys(D=1.0, k=3.0, beta=0.5)
    dt, n = 0.05, 40
    kappa, kappa_end = quadrature.ProductTrapezoid.hat_integrals(k, dt, n)
    a = 3.0 * 1.5
    hat = lambda j: (lambda t: float(k(t)) * max(0.0, 1 - abs(t / dt - j)))
    for j in (0, 1, 7, n - 1):
        lo, hi = max(0, j - 1) * dt, (j + 1) * dt
        np.testing.assert_allclose(kappa[j], quad(hat(j), lo, hi, points=[j * dt], epsrel=1e-13)[0], rtol=1e-12)
    np.testing.assert_allclose(kappa_end[5], quad(lambda t: float(k(t)) * (t / dt - 4), 4 * dt, 5 * dt, epsrel=1e-13)[0], rtol=1e-12)
    # the hats partition unity: sum of kappa over a full history = integral of K
    total = kappa[:n].sum() + kappa_end[n]
    np.testing.assert_allclose(total, -3.0 * (1 - np.exp(-a * n * dt)) / a, rtol=1e-12)


def test_registry_selection():
    assert quadrature.available() == ["exponential", "gl", "l1", "product", "soe"]
    assert quadrature.select(kernels.Jeffreys(1, 1, 1)).name == "exponential"
    assert quadrature.select(kernels.Fickian(1)).name == "exponential"
    assert quadrature.select(kernels.PowerLaw(1, 0.5)).name == "l1"
    assert quadrature.available(kernels.PowerLaw(1, 0.5)) == ["gl", "l1", "soe"]
    with pytest.raises(ValueError, match="^scheme 'product' does not support kernel PowerLaw; schemes for it: gl, l1, soe"):
        quadrature.select(kernels.PowerLaw(1, 0.5), "product")
    with pytest.raises(TypeError, match="^scheme must be a string"):
        quadrature.select(kernels.Fickian(1), 3)


def test_bdf2_exponential_stepping_has_spectral_radius_below_one():
    """Per mode, the (a, H, lag) recursion of BDF2 + exact exponential history has
    spectral radius < 1 for every eigenvalue x and step: unconditional stability."""
    D, k, beta = 1.0, 50.0, 1 / 9
    w, r = -D * k, k * (1 + beta)
    for dt in (1e-4, 1e-2, 1.0, 100.0):
        p0, p1 = (v[0] for v in exponential_phi(np.array([r]), dt))
        e = np.exp(-r * dt)
        a_ = 2 * dt / 3
        for x in np.logspace(-3, 8, 300):
            # unknowns (a^n, H^n, d^n = a^n - a^{n-1}) from (a^{n-1}, H^{n-1}, d^{n-1})
            A = np.array([[1 + a_ * x * D, a_ * x * w, 0.0], [-p0, 1.0, 0.0], [-1.0, 0.0, 1.0]])
            B = np.array([[1.0, 0.0, 1 / 3], [p1, e, 0.0], [-1.0, 0.0, 0.0]])
            assert max(abs(np.linalg.eigvals(np.linalg.solve(A, B)))) < 1.0 + 1e-12, (dt, x)
