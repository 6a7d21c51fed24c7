"""Independent high-precision and closed-form references used across the tests.

Nothing here imports memdiff: these are the yardsticks, written from the
mathematics (mpmath, method of images), not from the code under test.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
from scipy.special import erf


def mittag_leffler_mp(x, alpha, dps=30):
    r"""E_alpha(-x) for x >= 0, 0 < alpha < 1, in mpmath.

    Power series for x <= 1/2 (terms decrease at once); otherwise the
    completely-monotone Laplace representation, substituted so that the
    integrand is smooth:

    .. math:: E_\alpha(-x) = \frac{\sin\alpha\pi}{\alpha\pi x}\int_0^\infty
              \frac{e^{-v^{1/\alpha}}\,dv}{(v/x)^2 + 2(v/x)\cos\alpha\pi + 1}.
    """
    with mp.workdps(dps):
        a = mp.mpf(alpha)
        x = mp.mpf(x)
        if x <= 0.5:
            return mp.nsum(lambda k: (-x) ** k / mp.gamma(a * k + 1), [0, mp.inf])
        s, c = mp.sin(a * mp.pi), mp.cos(a * mp.pi)
        f = lambda v: mp.exp(-(v ** (1 / a))) / ((v / x) ** 2 + 2 * (v / x) * c + 1)
        pts = sorted({mp.mpf(0), mp.mpf("0.5"), mp.mpf(1), mp.mpf(2), x, 2 * x})
        return s / (a * mp.pi * x) * mp.quad(f, pts + [mp.inf])


def two_species_expm_mp(x, T, a0, b0, beta, Da, dps=60):
    """Per-mode 2x2 matrix exponential of the two-species system, in mpmath."""
    with mp.workdps(dps):
        x, T, beta, Da = (mp.mpf(v) for v in (x, T, beta, Da))
        M = mp.matrix([[-x - 1 / Da, beta / Da], [1 / Da, -beta / Da]])
        E = mp.expm(M * T)
        v = E * mp.matrix([mp.mpf(a0), mp.mpf(b0)])
        return float(v[0]), float(v[1])


def paper_an_mp(n, T, beta, Da, ell, dps=60):
    """Eq. ``an_t`` exactly as printed (cosh and sinh forms), in mpmath."""
    with mp.workdps(dps):
        n, T, beta, Da, ell = (mp.mpf(v) for v in (n, T, beta, Da, ell))
        xi = n * mp.pi
        ups = (1 + beta + xi**2 * Da) / (2 * Da)
        delta = (1 + beta + xi**2 * Da) ** 2 - 4 * xi**2 * beta * Da
        sd = mp.sqrt(delta)
        arg = T * sd / (2 * Da)
        sinc = mp.sin(xi * ell) / (xi * ell)
        coef = ((1 + beta) + xi**2 * Da * (1 - 2 * Da)) / sd
        return float(sinc * mp.exp(-ups * T) * (mp.cosh(arg) + coef * mp.sinh(arg)))


def heat_band_images(Z, T, D, ell, n_images=8):
    """Unit-area band of half-width ell under c_T = D c_ZZ on [-1, 1], no-flux walls,
    by the method of images (bands centred at every even integer)."""
    Z = np.asarray(Z, dtype=float)
    s = np.sqrt(4.0 * D * T)
    out = np.zeros_like(Z)
    for m in range(-n_images, n_images + 1):
        c = 2.0 * m
        out += (erf((Z - c + ell) / s) - erf((Z - c - ell) / s)) / (4.0 * ell)
    return out


def semi_discrete(c0, n_cells, L, t, mode_factor):
    """Exact solution of the space-discrete problem on the cell-centred Neumann grid.

    The DCT-II vectors cos(k pi (z_i + L) / (2L)) are exact eigenvectors of the
    discrete Laplacian with eigenvalues x_k = (2/dz)^2 sin^2(k pi / (2 n_cells));
    ``mode_factor(x, t)`` maps an eigenvalue (array) and a time to the factor by
    which a mode's amplitude has changed at t.
    """
    from scipy.fft import dct, idct

    dz = 2.0 * L / n_cells
    k = np.arange(n_cells)
    x = (2.0 / dz) ** 2 * np.sin(k * np.pi / (2 * n_cells)) ** 2
    coeff = dct(np.asarray(c0, dtype=float), type=2, norm="ortho")
    return idct(coeff * mode_factor(x, t), type=2, norm="ortho")


def memory_mode_factor(local, weights, rates):
    """Per-mode factor of a'(t) = -x (local a + sum_m w_m H_m), H_m' = a - r_m H_m, H(0) = 0,
    by scipy.linalg.expm of the (1+M)x(1+M) system."""
    from scipy.linalg import expm

    weights = np.atleast_1d(np.asarray(weights, dtype=float))
    rates = np.atleast_1d(np.asarray(rates, dtype=float))
    M = weights.size

    def factor(x, t):
        out = np.empty_like(x)
        for i, xi in enumerate(x):
            A = np.zeros((M + 1, M + 1))
            A[0, 0] = -xi * local
            A[0, 1:] = -xi * weights
            A[1:, 0] = 1.0
            A[1:, 1:] = -np.diag(rates)
            out[i] = expm(A * t)[0, 0]
        return out

    return factor


def ml_mode_factor(alpha, D_alpha):
    """E_alpha(-D_alpha x t^alpha) (pymittagleffler, itself checked against mpmath)."""
    import pymittagleffler

    return lambda x, t: pymittagleffler.mittag_leffler(-D_alpha * x * t**alpha, alpha, 1.0).real


def observed_order(h, err):
    """Least-squares slope of log(err) against log(h)."""
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


def exp_mp(u):
    """e^u, with e^u = 0 below u = -1e5 (far below anything a double holds, and fast)."""
    return mp.mpf(0) if u < -100_000 else mp.exp(u)


def two_species_eig_mp(x, T, a0, b0, beta, Da, dps=700):
    """Mode (c_d, c_nd) at T of the two-species system from its eigen-decomposition (the quadratic
    formula, naive: no cancellation survives ``dps`` digits), starting from (a0, b0)."""
    with mp.workdps(dps):
        x, T, beta, k = mp.mpf(x), mp.mpf(T), mp.mpf(beta), 1 / mp.mpf(Da)
        tr, det = -(x + k + beta * k), x * beta * k
        sq = mp.sqrt(tr * tr - 4 * det)
        lams = ((tr + sq) / 2, (tr - sq) / 2)
        (p, q), (r, s) = [(beta * k, x + k + lam) for lam in lams]
        den = p * s - q * r
        c1 = (mp.mpf(a0) * s - r * mp.mpf(b0)) / den
        c2 = (p * mp.mpf(b0) - q * mp.mpf(a0)) / den
        e1, e2 = exp_mp(lams[0] * T), exp_mp(lams[1] * T)
        return c1 * e1 * p + c2 * e2 * r, c1 * e1 * q + c2 * e2 * s
