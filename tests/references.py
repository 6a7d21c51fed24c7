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
