"""Building blocks of the closed forms in :mod:`.scaling` and :mod:`.nongaussian`, written
once: products a·t that stay 0 at t = 0, and the exponential functions E1, F and H without
cancellation."""

from __future__ import annotations

import numpy as np

from ..quadrature import exponential_phi

__all__ = ["rate_times", "E1", "FH"]


def rate_times(rate, t):
    """``rate * t``: 0 at t = 0 even when ``rate`` overflowed to inf, inf where the product overflows."""
    rate, t = np.broadcast_arrays(np.asarray(rate, dtype=float), np.asarray(t, dtype=float))
    out = np.zeros(t.shape)
    with np.errstate(over="ignore"):
        np.multiply(rate, t, out=out, where=t > 0)
    return out


def E1(x):
    """:math:`(1 - e^{-x})/x` (1 at x = 0, 0 at x = inf), without cancellation."""
    safe = np.where(x > 0, x, 1.0)
    return np.where(x > 0, -np.expm1(-safe) / safe, 1.0)


def FH(x):
    """F(x) and H(x) of :mod:`memdiff.analysis.nongaussian`'s docstring: the one-step exponential weights
    :func:`memdiff.quadrature.exponential_phi` at unit step (Taylor series for small x;
    finite for every x >= 0, inf included)."""
    return exponential_phi(np.asarray(x, dtype=float), 1.0)
