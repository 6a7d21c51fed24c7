"""Compiled Gauss sums of the drum's bed law (:class:`memdiff.residence.TumblerBed`'s transforms).

For each s_i, over the nodes T_j, with one complex exponential per (s, node):

.. math::

    \\phi_i = \\sum_j h(s_iT_j)\\,T_j w_j,\\qquad \\psi_i = \\sum_j e^{-s_iT_j} w_j,\\qquad
    h(z) = (1 - e^{-z})/z,

with :func:`memdiff.residence._one_minus_exp_over`'s branches: 1 - e^{-z} where
|1 - e^{-z}| >= 1/2, ``_expm1``'s careful form -expm1(-z) (Re = expm1(x) cos y - 2 sin²(y/2),
Im = e^x sin y, Im = y where y = 0) where it would cancel, the 5-term series where |z| < 1e-4.

Each row (one s) is two loops over the nodes. The first is branch-free, so that LLVM vectorises it:
e^{-z} by its own exponential and sine-cosine (one argument reduction of y/2 for sin y, cos y and
sin²(y/2); agree with libm's to 1-2 ulp), h by both forms and a select, NumPy's (Smith's) complex
division. It marks the pairs it does not settle: |z| < 1e-4 (the series), |1 - e^{-z}|² within a
relative 1e-14 of 1/4 (hypot decides, as in NumPy), Re(-z) > 709 (glibc's cexp, which NumPy calls here, scales
there so that |e^{-z}| just past exp's overflow stays finite where its parts are) and
|Im z| >= :data:`SINCOS_REDUCED`. The second redoes those by :func:`_entry`, which forms the entry as
``_gauss_pair_numpy`` does, operation by operation with libm's functions (z = s T and h T as
NumPy's complex products with T + 0i, e^{-z} as glibc's cexp). The sums are then taken in node
order (BLAS blocks them): they agree with NumPy's to rounding, and an entry that is inf or nan
leaves its sum non-finite in both.

Imported by :func:`memdiff.residence._gauss_pair` on first use (``import memdiff`` stays without
numba); with ``NUMBA_DISABLE_JIT=1`` that function runs the NumPy version instead of these loops
in the interpreter (which work, at some tens of microseconds a pair).
"""

from __future__ import annotations

import math

import numpy as np
from numba import config, njit

#: the first loop lets LLVM fuse a*b + c (as memdiff._numba's loops do), nothing else
FMA = {"contract"}

#: False under NUMBA_DISABLE_JIT=1: the callers then take the NumPy twin
JIT = not config.DISABLE_JIT

#: (s, node) pairs per compiled call (~0.03 s): between calls Python runs, so Ctrl-C is seen at once
BUDGET = 2**21

#: glibc cexp's reduction step: int((DBL_MAX_EXP - 1) ln 2); e^{-z} is formed by :func:`_entry` above it
_T_EXP = 709.0
_EXP_T = math.exp(_T_EXP)
_DBL_MAX = 1.7976931348623157e308
_DBL_MIN = 2.2250738585072014e-308

#: |q - |a|²| <= 1.5 eps |a|² for q = ar² + ai²: outside this relative margin of a bound the
#: comparison of q decides as that of hypot (< 1 ulp) would
_MARGIN = 1e-14
_NEAR_BELOW = 0.25 * (1.0 - _MARGIN)  # |1 - e^{-z}|² below: the expm1 form
_FAR_ABOVE = 0.25 * (1.0 + _MARGIN)  # above: 1 - e^{-z}
_SERIES_ABOVE = 1e-8 * (1.0 + _MARGIN)  # |z|² at most this: to _entry (the series, or hypot)

# -- exp, expm1, sin and cos of the first loop ----------------------------------------------------

#: below this, e^x = 0 in doubles (e^{-745.2} rounds to 0): x is clamped there
_EXP_LOW = -760.0
#: 2^k, k = -1100 .. 1023: e^x = p(r) 2^k
_POW2_FROM = -1100
_POW2 = np.array([math.ldexp(1.0, k) for k in range(_POW2_FROM, 1024)])
_TWO_M64 = 2.0**-64
_INV_LN2 = 1.44269504088896338700e00
#: ln 2 in two parts (fdlibm's ln2HI, ln2LO: k ln2HI is exact for |k| < 2^21)
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
#: 1/n!, n = 1 .. 13
_F1, _F2, _F3, _F4, _F5, _F6, _F7, _F8, _F9, _F10, _F11, _F12, _F13 = [1.0 / math.factorial(n) for n in range(1, 14)]

#: π/2 in three 33-bit parts and a tail (fdlibm's pio2_1, pio2_2, pio2_3, pio2_3t: n p_k is exact for
#: |n| < 2^20) and 2/π; :func:`_sincos` reduces by them for |y/2| < :data:`SINCOS_REDUCED`/2 (|n| < 2^19)
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32
_INV_PIO2 = 6.36619772367581382433e-01
SINCOS_REDUCED = 1.6e6
# fdlibm's __kernel_sin and __kernel_cos on [-π/4, π/4] (errors below 1 ulp)
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(cache=True, inline="always")
def _exp_expm1(x):
    """(e^x, e^x - 1) for x in [:data:`_EXP_LOW`, 709]: Cody-Waite by ln 2, x = k ln 2 + r, and
    e^r - 1 by Taylor to degree 13 (|r| <= ln2/2: truncation 1e-17 relative), within ~1 ulp; r = x
    for |x| < ln2/2 (k = 0), where e^x - 1 is that polynomial (accurate relative to it), elsewhere
    e^x - 1 as the difference."""
    k = math.floor(x * _INV_LN2 + 0.5)
    r = (x - k * _LN2_HI) - k * _LN2_LO
    p = _F10 + r * (_F11 + r * (_F12 + r * _F13))
    p = r * (_F1 + r * (_F2 + r * (_F3 + r * (_F4 + r * (_F5 + r * (_F6 + r * (_F7 + r * (_F8 + r * (_F9 + r * p)))))))))
    # 2^k, or 2^(k+64) 2^-64 where e^x is subnormal: the one rounding is the last product's
    sub = k < -1000.0
    ev = ((1.0 + p) * _POW2[int(k) + (64 if sub else 0) - _POW2_FROM]) * (_TWO_M64 if sub else 1.0)
    return ev, (p if k == 0.0 else ev - 1.0)


@njit(cache=True, inline="always")
def _sincos(y):
    """(sin y, cos y) for |y| < :data:`SINCOS_REDUCED`/2: one Cody-Waite reduction, fdlibm's kernels,
    the quadrant by selects (no branches: glibc's sin and cos cost ~40 ns each here)."""
    fn = math.floor(y * _INV_PIO2 + 0.5)
    r = (((y - fn * _PIO2_1) - fn * _PIO2_2) - fn * _PIO2_3) - fn * _PIO2_3T
    z = r * r
    sn = r + (z * r) * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    c1 = 1.0 - hz
    cs = c1 + (((1.0 - c1) - hz) + z * (z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))))
    q = int(fn)
    odd = (q & 1) != 0
    return (cs if odd else sn) * (1.0 - (q & 2)), (sn if odd else cs) * (1.0 - ((q + 1) & 2))


# -- NumPy's operations, one by one (the second loop) --------------------------------------------


@njit(cache=True, inline="always")
def _at_least(ar, ai, sq, bound):
    """math.hypot(ar, ai) >= bound (sq = bound²), the hypot (~20 ns here) only within
    :data:`_MARGIN` of the bound and where the squares are nan (hypot(inf, nan) = inf)."""
    q = ar * ar + ai * ai
    if q > sq * (1.0 + _MARGIN):
        return True
    if q < sq * (1.0 - _MARGIN):
        return False
    return math.hypot(ar, ai) >= bound


@njit(cache=True, inline="always")
def _div(ar, ai, br, bi):
    """(ar + i ai)/(br + i bi) as NumPy divides complex numbers (Smith's algorithm; b != 0)."""
    if abs(br) >= abs(bi):
        rat = bi / br
        scl = 1.0 / (br + bi * rat)
        return (ar + ai * rat) * scl, (ai - ar * rat) * scl
    rat = br / bi
    scl = 1.0 / (bi + br * rat)
    return (ar * rat + ai) * scl, (ai * rat - ar) * scl


@njit(cache=True, inline="always")
def _mul(ar, ai, br, bi):
    return ar * br - ai * bi, ar * bi + ai * br


@njit(cache=True, inline="always")
def _series(zr, zi):
    """1 - z/2(1 - z/3(1 - z/4(1 - z/5))), each operation as NumPy's complex one."""
    ar, ai = _div(zr, zi, 5.0, 0.0)
    ar, ai = 1.0 - ar, 0.0 - ai
    for k in (4.0, 3.0, 2.0):
        qr, qi = _div(zr, zi, k, 0.0)
        pr, pi = _mul(qr, qi, ar, ai)
        ar, ai = 1.0 - pr, 0.0 - pi
    return ar, ai


@njit(cache=True, inline="always")
def _cexp(x, y):
    """e^{x + iy} as glibc's cexp (finite x, y): scaled by e^709 above x = 709."""
    if abs(y) > _DBL_MIN:
        sn = math.sin(y)
        cs = math.cos(y)
    else:
        sn = y
        cs = 1.0
    if x > _T_EXP:
        x -= _T_EXP
        sn *= _EXP_T
        cs *= _EXP_T
        if x > _T_EXP:
            x -= _T_EXP
            sn *= _EXP_T
            cs *= _EXP_T
    if x > _T_EXP:
        return _DBL_MAX * cs, _DBL_MAX * sn
    ev = math.exp(x)
    return ev * cs, ev * sn


@njit(cache=True)
def _entry(sr, si, t):
    """(h(z) t, e^{-z}), z = s t, as ``_gauss_pair_numpy`` forms them (by parts: re, im, re, im)."""
    zr = sr * t - si * 0.0  # s (t + 0i), NumPy's complex product
    zi = sr * 0.0 + si * t
    x = -zr
    y = -zi
    er, ei = _cexp(x, y)
    dr = 1.0 - er
    di = 0.0 - ei
    if _at_least(dr, di, 0.25, 0.5):
        hr, hi = _div(dr, di, zr, zi)
    else:
        sh = math.sin(0.5 * y)
        dr = -(math.expm1(x) * math.cos(y) - 2.0 * (sh * sh))
        di = -(y if y == 0.0 else math.exp(x) * math.sin(y))
        if _at_least(zr, zi, 1e-8, 1e-4):
            hr, hi = _div(dr, di, zr, zi)
        else:
            hr, hi = _series(zr, zi)
    return hr * t - hi * 0.0, hr * 0.0 + hi * t, er, ei


@njit(cache=True, fastmath={"reassoc", "contract"})
def _dot(a, w):
    """sum_j a_j w_j, reassociated into the vector lanes' partial sums (this loop alone: nothing else
    here may be reordered, the argument reductions least of all). -0, the identity of +, starts it:
    a sum of -0 terms keeps its sign."""
    acc = -0.0
    for j in range(a.size):
        acc += a[j] * w[j]
    return acc


@njit(cache=True, error_model="numpy", fastmath=FMA)
def _rows(s, T, w, phi, psi, i0, i1):
    """phi[i], psi[i] for i in i0 .. i1-1 (in place). error_model="numpy": a division by zero
    (z = 0, a pair the second loop redoes) gives inf or nan, not an exception that blocks vectorising."""
    n = T.size
    a_r = np.empty(n)
    a_i = np.empty(n)
    e_r = np.empty(n)
    e_i = np.empty(n)
    redo = np.empty(n, dtype=np.bool_)
    for i in range(i0, i1):
        sr = s[i].real
        si = s[i].imag
        for j in range(n):
            t = T[j]
            zr = sr * t - si * 0.0
            zi = sr * 0.0 + si * t
            x = -zr
            y = -zi
            bad = (x > _T_EXP) | (abs(y) >= SINCOS_REDUCED)
            xc = _EXP_LOW if x < _EXP_LOW else (_T_EXP if x > _T_EXP else x)
            yc = y if abs(y) < SINCOS_REDUCED else 0.0
            ev, em1 = _exp_expm1(xc)
            sh, ch = _sincos(0.5 * yc)
            tiny = abs(yc) <= _DBL_MIN  # glibc: sin y = y, cos y = 1 (keeps y's signed zero)
            sh2 = sh * sh
            sn = yc if tiny else 2.0 * (sh * ch)
            cs = 1.0 if tiny else 1.0 - 2.0 * sh2
            er = ev * cs
            ei = ev * sn
            dr = 1.0 - er
            di = 0.0 - ei
            q = dr * dr + di * di
            near = q < _NEAR_BELOW
            bad |= not (near or q > _FAR_ABOVE)
            # the expm1 form, -(expm1(x) cos y - 2 sin²(y/2)) - i e^x sin y
            nr = -(em1 * cs - 2.0 * sh2)
            ni = -(yc if yc == 0.0 else ev * sn)
            dr = nr if near else dr
            di = ni if near else di
            bad |= not zr * zr + zi * zi > _SERIES_ABOVE
            # h = d / z, NumPy's division with the branch as selects (the larger part of z first)
            flip = abs(zr) < abs(zi)
            big = zi if flip else zr
            other = zr if flip else zi
            m = di if flip else dr
            k = dr if flip else di
            big = big if big != 0.0 else 1.0  # z = 0: redone (the series); no 0/0 in the interpreter
            rat = other / big
            scl = 1.0 / (big + other * rat)
            hr = (m + k * rat) * scl
            hi = (k - m * rat) * scl
            hi = -hi if flip else hi
            a_r[j] = hr * t - hi * 0.0
            a_i[j] = hr * 0.0 + hi * t
            e_r[j] = er
            e_i[j] = ei
            redo[j] = bad
        for j in range(n):
            if redo[j]:
                a_r[j], a_i[j], e_r[j], e_i[j] = _entry(sr, si, T[j])
        phi[i] = complex(_dot(a_r, w), _dot(a_i, w))
        psi[i] = complex(_dot(e_r, w), _dot(e_i, w))


def gauss_pair(s, T, w):
    """(φ, ψ) for the flat complex s (see the module docstring); T, w the nodes and weights."""
    s = np.ascontiguousarray(np.ravel(s), dtype=np.complex128)
    T = np.ascontiguousarray(T, dtype=np.float64)
    w = np.ascontiguousarray(w, dtype=np.float64)
    phi = np.empty(s.size, dtype=np.complex128)
    psi = np.empty(s.size, dtype=np.complex128)
    step = max(1, BUDGET // max(1, T.size))
    for i0 in range(0, s.size, step):
        _rows(s, T, w, phi, psi, i0, min(s.size, i0 + step))
    return phi, psi
