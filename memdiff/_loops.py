"""Pure-NumPy twins of the compiled loops in :mod:`memdiff._numba`.

Same signatures and in-place semantics; written with whole-array operations and
``scipy.linalg.solve_banded`` instead of the hand-written Thomas sweep, so that a
test comparing the two checks the compiled code against an independent version.
Slow; for tests and for debugging.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded

OK = -1


def _banded(off, n, dz):
    r = off / (dz * dz)
    ab = np.zeros((3, n))
    nb = np.full(n, 2.0)
    nb[0] = nb[-1] = 1.0
    ab[0, 1:] = -r
    ab[1] = 1.0 + r * nb
    ab[2, :-1] = -r
    return ab


def _divergence(h):
    """(h_{i+1/2} - h_{i-1/2}) with zero wall flux, without the 1/dz."""
    return np.diff(np.concatenate([[0.0], h, [0.0]]))


def tridiag_factor(off, n, dz):  # noqa: D103 - the twin keeps the banded matrix instead
    return _banded(off, n, dz), None


def run_exponential(c, g_prev, H, delta_prev, n0, n1, dz, w_flux, lag, off, cp, inv,
                    local, weights, decay, phi0, phi1, source):
    ab = _banded(off, c.size, dz)
    for step in range(n0, n1):
        # solve for the new state (the compiled loop solves for the increment)
        hist = w_flux * ((weights * decay) @ H + (weights @ phi1) * g_prev)
        rhs = c + lag * delta_prev + _divergence(hist) / dz
        if source.shape[0]:
            rhs = rhs + source[step - n0]
        new = solve_banded((1, 1), ab, rhs)
        delta_prev[:] = new - c
        c[:] = new
        g = np.diff(c) / dz
        H[:] = decay[:, None] * H + phi1[:, None] * g_prev[None, :] + phi0[:, None] * g[None, :]
        g_prev[:] = g
        if not np.isfinite(c.sum()):
            return step + 1
    return OK


def run_direct(c, G, delta_prev, n0, n1, dz, off, lag, cp, inv, W, s, source):
    ab = _banded(off, c.size, dz)
    for step in range(n0, n1):
        m = step + 1
        h = s[m] * G[0] + W[1:m] @ G[m - 1:0:-1] if m > 1 else s[m] * G[0]
        rhs = c + lag * delta_prev + _divergence(h) / dz
        if source.shape[0]:
            rhs = rhs + source[step - n0]
        new = solve_banded((1, 1), ab, rhs)
        delta_prev[:] = new - c
        c[:] = new
        G[m] = np.diff(c) / dz
        if not np.isfinite(c.sum()):
            return m
    return OK


def run_soe(c, g_prev, U, n0, n1, dz, off, cp, inv, history_weights, decay, gain, source):
    ab = _banded(off, c.size, dz)
    for step in range(n0, n1):
        h = history_weights @ U
        rhs = c + _divergence(-h) / dz
        if source.shape[0]:
            rhs = rhs + source[step - n0]
        c[:] = solve_banded((1, 1), ab, rhs)
        g = np.diff(c) / dz
        F = off * g - h
        U[:] = decay[:, None] * (U + gain[:, None] * F[None, :])
        g_prev[:] = g
        if not np.isfinite(c.sum()):
            return step + 1
    return OK


def run_two_species(cd, cnd, n0, n1, dz, off, cp, inv, beta, exchanged):
    ab = _banded(off, cd.size, dz)
    r = off / (dz * dz)

    def exchange():
        s = cd + cnd
        e = (cd - beta * cnd) * (1.0 - exchanged * (1.0 + beta))
        cd[:] = (beta * s + e) / (1.0 + beta)
        cnd[:] = (s - e) / (1.0 + beta)

    for step in range(n0, n1):
        exchange()
        lap = _divergence(np.diff(cd))
        cd[:] = solve_banded((1, 1), ab, cd + r * lap)
        exchange()
        if not np.isfinite((cd + cnd).sum()):
            return step + 1
    return OK


def reciprocal_series(b):
    N = b.size
    r = np.zeros(N)
    r[0] = 1.0 / b[0]
    for m in range(1, N):
        r[m] = -np.dot(b[1:m + 1], r[m - 1::-1]) * r[0]
    return r
