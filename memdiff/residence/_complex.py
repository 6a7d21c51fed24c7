r"""Complex-safe elementary functions of the bed laws' transforms, and the Gauss–Legendre rule.

The functions of complex z keep their accuracy where the naive formula cancels (:math:`e^z - 1`,
:math:`\log(1 + z)`, :math:`(1 - e^{-z})/z` near z = 0) and let the signed zero of the imaginary part
pick the side of the cut. Private to :mod:`memdiff.residence`: its public names are for the laws'
modules (``simple``, ``powerlaw``, ``tumbler``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


# -- complex-safe elementary functions ------------------------------------------------


def _complex(re, im) -> np.ndarray:
    """re + i im built by parts (``1j * inf`` would give nan + inf j; signed zeros are kept)."""
    out = np.empty(np.shape(re), dtype=complex)
    out.real = re
    out.imag = im
    return out


def expm1(z: np.ndarray) -> np.ndarray:
    r""":math:`e^z - 1` for complex z, accurate relative to :math:`|e^z - 1|` near z = 0:
    :math:`\operatorname{Re} = \operatorname{expm1}(x)\cos y - 2\sin^2(y/2)`, :math:`\operatorname{Im} = e^x\sin y`."""
    x, y = z.real, z.imag
    with np.errstate(over="ignore", invalid="ignore"):
        re = np.expm1(x) * np.cos(y) - 2.0 * np.sin(0.5 * y) ** 2
        im = np.where(y == 0.0, y, np.exp(x) * np.sin(y))
    return _complex(re, im)


def log1p(z: np.ndarray) -> np.ndarray:
    r"""Principal :math:`\log(1 + z)` for complex z (cut z < -1), accurate near z = 0:
    :math:`\tfrac12\operatorname{log1p}(x(2+x) + y^2) + i\,\operatorname{atan2}(y, 1 + x)`."""
    x, y = z.real, z.imag
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.abs(z) < 0.5
        re = np.where(small, 0.5 * np.log1p(x * (2.0 + x) + y * y), np.log(np.hypot(1.0 + x, y)))
    return _complex(re, np.arctan2(y, 1.0 + x))


def log(z: np.ndarray) -> np.ndarray:
    """Principal complex logarithm (signed zeros of the imaginary part pick the side of the cut)."""
    return _complex(np.log(np.abs(z)), np.arctan2(z.imag, z.real))


def one_minus_exp_over(z: np.ndarray, e: np.ndarray | None = None) -> np.ndarray:
    r""":math:`h(z) = (1 - e^{-z})/z` (complex z), h(0) = 1: a series for :math:`|z| < 10^{-4}`,
    :math:`-\operatorname{expm1}(-z)/z` otherwise (no cancellation anywhere). ``e``, when given, is
    :math:`e^{-z}` already computed (the Gauss sums need both: one exponential per node, not two)."""
    with np.errstate(over="ignore", invalid="ignore"):
        if e is None:
            e = np.exp(-z)
        # 1 - e^{-z} directly where it does not cancel (|e^{-z} - 1| >= 1/2: most points of a Gauss
        # sum at large |s|), the careful expm1 form only where it would: the same accuracy, half the cost
        d = 1.0 - e
        near = ~(np.abs(d) >= 0.5)
        if np.any(near):
            d[near] = -expm1(-z[near])
            small = np.abs(z) < 1e-4
            out = d / np.where(small, 1.0, z)
            zs = z[small]
            out[small] = 1.0 - zs / 2.0 * (1.0 - zs / 3.0 * (1.0 - zs / 4.0 * (1.0 - zs / 5.0)))
            return out
        return d / z


def gauss_pair(s: np.ndarray, T: np.ndarray, w: np.ndarray):
    r"""The Gauss sums :math:`\sum_j w_j (1 - e^{-sT_j})/s` and :math:`\sum_j w_j e^{-sT_j}` for each s,
    with one exponential per (s, node)."""
    z = np.outer(s, T)
    with np.errstate(over="ignore", invalid="ignore"):
        e = np.exp(-z)
        return (one_minus_exp_over(z, e) * T) @ w, e @ w


def pow1p_minus1_over(z: np.ndarray, a: float) -> np.ndarray:
    r""":math:`((1 + z)^a - 1)/z` (principal power), its limit a at z = 0, by
    :math:`\operatorname{expm1}(a\operatorname{log1p} z)/z`; a series where :math:`|az|` and
    :math:`|z|` are below :math:`10^{-4}`."""
    out = np.empty(z.shape, dtype=complex)
    small = np.abs(z) * max(1.0, abs(a)) < 1e-4
    zs = z[small]
    acc = np.zeros(zs.shape, dtype=complex)
    coef = [a]  # binomial(a, j), j = 1..5
    for j in range(2, 6):
        coef.append(coef[-1] * (a - j + 1) / j)
    for cj in coef[::-1]:
        acc = acc * zs + cj
    out[small] = acc
    zb = z[~small]
    with np.errstate(over="ignore", invalid="ignore"):
        out[~small] = expm1(a * log1p(zb)) / zb
    return out


def _split(x):
    c = 134217729.0 * x  # Veltkamp: 2^27 + 1
    hi = c - (c - x)
    return hi, x - hi


def _two_product(a, b):
    """(p, e) with p = fl(ab) and p + e = ab exactly (Dekker), e = 0 where it overflows."""
    p = a * b
    with np.errstate(over="ignore", invalid="ignore"):
        ah, al = _split(a)
        bh, bl = _split(b)
        e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return p, np.where(np.isfinite(e), e, 0.0)


def h_exp(s: np.ndarray, tau) -> tuple[np.ndarray, np.ndarray]:
    r"""(h(sτ), :math:`e^{-s\tau}`) for complex s and real τ >= 0 (broadcast), with the product sτ
    carried to twice the working precision (Dekker), so that the phase of :math:`e^{-s\tau}` is
    right for the given doubles even where :math:`|s\tau|` is 1e12: with sτ = z + δ exactly,
    :math:`e^{-s\tau} = e^{-z}(1 + \operatorname{expm1}(-\delta))` and
    :math:`h(s\tau) = h(z) - e^{-z}\operatorname{expm1}(-\delta)/z` (to a relative :math:`|\delta/z|`)."""
    re, re_lo = _two_product(s.real, tau)
    im, im_lo = _two_product(s.imag, tau)
    z, dz = _complex(re, im), _complex(re_lo, im_lo)
    shape = z.shape
    h = one_minus_exp_over(z.ravel()).reshape(shape)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        e = np.exp(-z)
        d = expm1(-dz)
        fix = np.where((dz == 0) | (np.abs(z) < 1e-4), 0.0, -e * d / z)
        e = np.where(dz == 0, e, e + e * d)
    return h + fix, e


@lru_cache(maxsize=16)
def gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [0, 1], read-only: computed once per n (``leggauss`` was
    a fifth of the drum law's transforms, called for every subdivision)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w
