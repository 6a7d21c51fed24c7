"""Mittag-Leffler function, delegated to pymittagleffler (Garrappa's algorithm)."""

from __future__ import annotations

import numpy as np
import pymittagleffler

from .. import _validate

__all__ = ["mittag_leffler"]


def mittag_leffler(z, alpha, beta=1.0):
    r"""Two-parameter Mittag-Leffler function
    :math:`E_{\alpha,\beta}(z) = \sum_{k\ge0} z^k/\Gamma(\alpha k+\beta)`.

    Parameters
    ----------
    z : array_like
        Real or complex arguments; ``-inf`` is allowed for real z (the limit 0
        for 0 < alpha < 2).
    alpha : float
        > 0.
    beta : float, optional
        Real (default 1).

    Returns
    -------
    ndarray or float
        Same shape as ``z``; real when ``z`` is real, complex otherwise.

    Notes
    -----
    Evaluated by ``pymittagleffler`` (a compiled implementation of Garrappa's
    optimal-parabolic-contour inverse Laplace transform). The test suite checks
    it against mpmath to 1e-12 relative for 0 < alpha <= 1 and z in [-1e6, 0].
    """
    alpha = _validate.positive("alpha", alpha)
    beta = _validate.real_scalar("beta", beta)
    zarr = np.asarray(z)
    if zarr.dtype.kind not in "biufc":
        raise TypeError(f"z must be an array of real or complex numbers, got {z!r}")
    real = zarr.dtype.kind != "c"
    if np.any(np.isnan(zarr)):
        raise ValueError("z must not contain NaN")
    if real and np.any(np.isposinf(zarr)):
        raise ValueError("z = +inf: E_alpha,beta(z) grows without bound there; z must be finite or -inf")
    if not real and np.any(np.isinf(zarr)):
        raise ValueError("z must be finite when complex")
    zc = np.atleast_1d(zarr).astype(complex)
    minus_inf = np.atleast_1d(np.isneginf(zarr)) if real else np.zeros(zc.shape, dtype=bool)
    out = np.empty(zc.shape, dtype=complex)
    finite = ~minus_inf
    if np.any(finite):
        out[finite] = pymittagleffler.mittag_leffler(zc[finite], alpha, beta)
    if np.any(minus_inf):
        if not alpha < 2:
            raise ValueError(f"z = -inf is only defined for alpha in (0, 2), got alpha={alpha!r}")
        out[minus_inf] = 0.0
    res = out.real if real else out
    if zarr.ndim == 0:
        return res[0].item()
    return res
