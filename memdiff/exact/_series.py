"""Neumann cosine series on Z in [-1, 1]: argument handling and evaluation.

A field is written ``f(Z) = a_0/2 + sum_{n>=1} a_n cos(n pi Z)``; the functions
here take the coefficients ``a_n(T)`` for ``n = 0..N`` and sum the series at
many points without building an ``(N, n_Z)`` matrix larger than a few MB.
"""

from __future__ import annotations

import numpy as np

from .. import _validate

DEFAULT_N_TERMS = 1000
MAX_N_TERMS = 10**6
#: the range of the model parameters (beta, Da, D, D_alpha) of the exact solutions: tested at
#: both ends against mpmath; below it products fall into subnormal numbers (no full precision)
PARAMETER_RANGE = (1e-300, 1e300)
_CHUNK_ELEMENTS = 1 << 20  # cos-matrix entries evaluated at a time (8 MB)


def prepare(Z, T, n_terms, ell=None):
    """Validate the common arguments; return (Z array, T array, n_terms, ell)."""
    Z = _validate.real_array("Z", Z)
    if np.any(np.abs(Z) > 1.0):
        bad = float(Z[np.abs(Z) > 1.0].ravel()[0])
        raise ValueError(f"Z must lie in [-1, 1] (the dimensionless tumbler), got {bad!r} in it")
    T = _validate.nonnegative_times("T", T)
    n_terms = _validate.positive_int("n_terms", n_terms)
    if n_terms > MAX_N_TERMS:
        raise ValueError(f"n_terms must be an integer in [1, {MAX_N_TERMS}], got {n_terms}")
    if ell is not None:
        ell = _validate.in_interval("ell", ell, 0.0, 1.0, closed="right")
    return Z, T, n_terms, ell


def parameter(name: str, value) -> float:
    """A model parameter of an exact solution: a finite number in :data:`PARAMETER_RANGE`."""
    v = _validate.positive(name, value)
    lo, hi = PARAMETER_RANGE
    if not lo <= v <= hi:
        raise ValueError(f"{name} must be a finite number in [{lo:g}, {hi:g}] (the range the exact solutions are "
                         f"tested on, against mpmath; beyond it products of the parameters leave the range of "
                         f"full-precision doubles), got {value!r}")
    return v


def safe_product(scale, x):
    """``scale * x`` for an exponent: +inf where it overflows, and exactly 0 where x = 0 (the
    mean mode), even when ``scale`` itself overflowed to inf (no inf·0 = NaN)."""
    scale, x = np.broadcast_arrays(np.asarray(scale, dtype=float), np.asarray(x, dtype=float))
    out = np.zeros(x.shape)
    with np.errstate(over="ignore"):
        np.multiply(scale, x, out=out, where=x > 0)
    return out


def mode_numbers(n_terms: int) -> np.ndarray:
    """``n = 0, 1, ..., n_terms`` as floats."""
    return np.arange(n_terms + 1, dtype=float)


def band_coefficients(n: np.ndarray, ell: float) -> np.ndarray:
    r"""Cosine coefficients of the unit-area band :math:`\frac{1}{2\ell}\mathbf 1_{|Z|<\ell}`:
    :math:`a_n = \operatorname{sinc}(n\pi\ell)` (so :math:`a_0 = 1`)."""
    return np.sinc(n * ell)  # numpy's sinc is sin(pi x)/(pi x)


def lanczos_sigma(n: np.ndarray, n_terms: int) -> np.ndarray:
    r"""Cubic Lanczos σ-factors :math:`\operatorname{sinc}^3(n\pi/N)` with :math:`N = n_\text{terms}+1`,
    so the last retained term is :math:`n = N-1` as in the paper. For plots only."""
    return np.sinc(n / (n_terms + 1)) ** 3


def evaluate(coeffs: np.ndarray, Z: np.ndarray, T: np.ndarray, sigma: bool) -> np.ndarray:
    """Sum ``coeffs[..., 0]/2 + sum_n coeffs[..., n] cos(n pi Z)``.

    ``coeffs`` has shape ``(T.size, N + 1)``; the result has shape ``T.shape + Z.shape``.
    """
    n_terms = coeffs.shape[-1] - 1
    n = mode_numbers(n_terms)
    w = coeffs.copy()
    if sigma:
        w *= lanczos_sigma(n, n_terms)
    w[:, 0] *= 0.5
    z = Z.ravel()
    out = np.zeros((w.shape[0], z.size))
    step = max(1, _CHUNK_ELEMENTS // max(z.size, 1))
    for start in range(0, n.size, step):
        stop = min(start + step, n.size)
        out += w[:, start:stop] @ np.cos(np.pi * np.outer(n[start:stop], z))
    return out.reshape(T.shape + Z.shape)
