"""Compiled loops: the only module of memdiff that imports numba.

Every function takes plain arrays, floats and ints (dt, α, β are arguments, never
closure constants, so a new value never recompiles), mutates its state arrays in
place, and returns an integer status. ``memdiff._loops`` holds a pure-NumPy twin of
each, with the same signature, that the tests compare against.

Grid conventions: ``c`` has ``n`` cell values; faces are the ``n - 1`` interior ones
(the walls carry no flux). The implicit matrix ``I - W0 L`` (L the Neumann
Laplacian) is tridiagonal with constant coefficients and is factored once by
:func:`tridiag_factor`.

Status: ``-1`` when every step finished with a finite state, otherwise the
(absolute) index of the first step whose state was not finite; the state arrays
then hold that step's values.
"""

from __future__ import annotations

import numpy as np
from numba import njit

OK = -1


@njit(cache=True)
def tridiag_factor(off, n, dz):
    """LU factors of ``I - off * L``; returns (cp, inv_denominator) for :func:`_solve`."""
    r = off / (dz * dz)
    cp = np.zeros(n)
    inv = np.zeros(n)
    lower = -r
    for i in range(n):
        nb = (1.0 if i > 0 else 0.0) + (1.0 if i < n - 1 else 0.0)
        diag = 1.0 + r * nb
        if i == 0:
            den = diag
        else:
            den = diag - lower * cp[i - 1]
        inv[i] = 1.0 / den
        if i < n - 1:
            cp[i] = -r * inv[i]
    return cp, inv


@njit(cache=True, inline="always")
def _solve(rhs, cp, inv, lower, x):
    n = rhs.size
    x[0] = rhs[0] * inv[0]
    for i in range(1, n):
        x[i] = (rhs[i] - lower * x[i - 1]) * inv[i]
    for i in range(n - 2, -1, -1):
        x[i] -= cp[i] * x[i + 1]


@njit(cache=True, inline="always")
def _gradient(c, dz, g):
    for f in range(c.size - 1):
        g[f] = (c[f + 1] - c[f]) / dz


@njit(cache=True, inline="always")
def _add_divergence(c, h, dz, rhs):
    """rhs = c + (h_{i+1/2} - h_{i-1/2}) / dz with zero flux at the walls."""
    n = c.size
    left = 0.0
    for i in range(n):
        right = h[i] if i < n - 1 else 0.0
        rhs[i] = c[i] + (right - left) / dz
        left = right


@njit(cache=True)
def run_exponential(c, g_prev, H, q_prev, n0, n1, dz, w_new, w_old, off, cp, inv,
                    local, weights, decay, phi0, phi1, source):
    """Steps n0+1 .. n1 of the θ-weighted flux ``Q = w_new q^n + w_old q^{n-1}`` with an
    exponential-sum history (``w_new = w_old = dt/2``: Crank-Nicolson; ``w_old = 0``: backward Euler).

    State (in place): ``c`` (n,), ``g_prev`` (n-1,) = grad c at the current step,
    ``H`` (M, n-1), ``q_prev`` (n-1,). ``source`` is (n1-n0, n) step integrals of the
    source, or (0, n) for none.
    """
    n = c.size
    M = weights.size
    hist = np.empty(n - 1)
    g = np.empty(n - 1)
    rhs = np.empty(n)
    lower = -off / (dz * dz)
    has_source = source.shape[0] > 0
    for step in range(n0, n1):
        for f in range(n - 1):
            acc = 0.0
            for m in range(M):
                acc += weights[m] * (decay[m] * H[m, f] + phi1[m] * g_prev[f])
            hist[f] = w_new * acc - w_old * q_prev[f]
        _add_divergence(c, hist, dz, rhs)
        if has_source:
            for i in range(n):
                rhs[i] += source[step - n0, i]
        _solve(rhs, cp, inv, lower, c)
        _gradient(c, dz, g)
        for f in range(n - 1):
            q = local * g[f]
            for m in range(M):
                H[m, f] = decay[m] * H[m, f] + phi1[m] * g_prev[f] + phi0[m] * g[f]
                q += weights[m] * H[m, f]
            q_prev[f] = -q
            g_prev[f] = g[f]
        total = 0.0
        for i in range(n):
            total += c[i]
        if not np.isfinite(total):
            return step + 1
    return OK


@njit(cache=True)
def run_direct(c, G, n0, n1, dz, off, cp, inv, W, s, source):
    """Steps n0+1 .. n1 with the direct-sum history ``sum_{j=1}^{m-1} W_j g^{m-j} + s_m g^0``.

    ``G`` (N+1, n-1) holds the face gradients of every step so far; row 0 is g^0 and
    row m is written when step m completes.
    """
    n = c.size
    F = n - 1
    h = np.empty(F)
    rhs = np.empty(n)
    lower = -off / (dz * dz)
    has_source = source.shape[0] > 0
    for step in range(n0, n1):
        m = step + 1
        sm = s[m]
        for f in range(F):
            h[f] = sm * G[0, f]
        for j in range(1, m):
            wj = W[j]
            row = m - j
            for f in range(F):
                h[f] += wj * G[row, f]
        _add_divergence(c, h, dz, rhs)
        if has_source:
            for i in range(n):
                rhs[i] += source[step - n0, i]
        _solve(rhs, cp, inv, lower, c)
        _gradient(c, dz, G[m])
        total = 0.0
        for i in range(n):
            total += c[i]
        if not np.isfinite(total):
            return m
    return OK


@njit(cache=True)
def run_two_species(cd, cnd, n0, n1, dz, off, cp, inv, beta, relax_half):
    """Strang splitting for Eq. ``react_diff``: half a step of exact exchange, a
    Crank-Nicolson diffusion step for c_d (``(I - off L) cd' = (I + off L) cd``, off = D dt/2),
    half a step of exchange.

    Exchange conserves s = c_d + c_nd and relaxes e = c_d - beta c_nd by the factor
    ``relax_half = exp(-k (1 + beta) dt / 2)``.
    """
    n = cd.size
    rhs = np.empty(n)
    lower = -off / (dz * dz)
    r = off / (dz * dz)
    for step in range(n0, n1):
        for half in range(2):
            for i in range(n):
                s = cd[i] + cnd[i]
                e = (cd[i] - beta * cnd[i]) * relax_half
                cd[i] = (beta * s + e) / (1.0 + beta)
                cnd[i] = (s - e) / (1.0 + beta)
            if half == 0:
                # explicit half of Crank-Nicolson: rhs = (I + off L) cd
                for i in range(n):
                    lap = 0.0
                    if i > 0:
                        lap += cd[i - 1] - cd[i]
                    if i < n - 1:
                        lap += cd[i + 1] - cd[i]
                    rhs[i] = cd[i] + r * lap
                _solve(rhs, cp, inv, lower, cd)
        total = 0.0
        for i in range(n):
            total += cd[i] + cnd[i]
        if not np.isfinite(total):
            return step + 1
    return OK


@njit(cache=True)
def reciprocal_series(b):
    """Coefficients r of 1/b(zeta) (b[0] != 0): r_0 = 1/b_0, r_m = -(sum_{k=1}^m b_k r_{m-k}) / b_0."""
    N = b.size
    r = np.zeros(N)
    r[0] = 1.0 / b[0]
    for m in range(1, N):
        acc = 0.0
        for k in range(1, m + 1):
            acc += b[k] * r[m - k]
        r[m] = -acc * r[0]
    return r
