"""Pure-NumPy twins of the compiled loops in :mod:`memdiff._numba`.

Same signatures and in-place semantics; written with whole-array operations and
``scipy.linalg.solve_banded`` instead of the hand-written Thomas sweep, so that a
test comparing the two checks the compiled code against an independent version.
Slow; for tests and for debugging.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded

from .quadrature.base import exponential_phi  # the weights are NumPy already: the twin is the formula itself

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


def tridiag_factor(off, n, dz):
    """``(cp, inv)`` of ``I - off L`` as the compiled loop returns them: ``inv`` the reciprocal
    pivots and ``cp = upper / pivot`` (0 in the last row), from the textbook recurrence
    ``pivot_i = diag_i - r² / pivot_{i-1}`` (the compiled version forms the pivots without its
    cancellation). The twin loops themselves solve with ``solve_banded`` and do not use them."""
    ab = _banded(off, n, dz)
    upper, diag = ab[0, 1:], ab[1]
    pivot = np.empty(n)
    pivot[0] = diag[0]
    for i in range(1, n):
        pivot[i] = diag[i] - upper[i - 1] ** 2 / pivot[i - 1]
    inv = 1.0 / pivot
    cp = np.zeros(n)
    cp[:-1] = upper * inv[:-1]
    return cp, inv


def run_exponential(c, g_prev, H, delta_prev, n0, n1, dz, t, h, n_euler, local, weights, rates, source):
    for step in range(n0, n1):
        m_ = step + 1
        tau = h if h > 0.0 else t[m_] - t[m_ - 1]
        r = np.inf if m_ < 2 else (1.0 if h > 0.0 else tau / (t[m_ - 1] - t[m_ - 2]))
        if m_ <= n_euler or m_ == 1 or r > 2.0:
            w, lag = tau, 0.0
        else:
            w, lag = tau * (1 + r) / (1 + 2 * r), r * r / (1 + 2 * r)
        decay = np.exp(-rates * tau)
        phi0, phi1 = exponential_phi(rates, tau)
        off = w * (local + weights @ phi0)
        ab = _banded(off, c.size, dz)
        # solve for the new state (the compiled loop solves for the increment)
        hist = w * ((weights * decay) @ H + (weights @ phi1) * g_prev)
        rhs = c + lag * delta_prev + _divergence(hist) / dz
        if source.shape[0]:
            rhs = rhs + w * source[step - n0]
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


def run_soe(c, g_prev, U, n0, n1, dz, t, h, alpha, D_alpha, weights, rates, source):
    g2a = math.gamma(2.0 - alpha)
    for step in range(n0, n1):
        tau = h if h > 0.0 else t[step + 1] - t[step]
        scale = g2a * tau**alpha
        off = scale * D_alpha
        u = rates * tau
        decay = np.exp(-u)
        gain = -np.expm1(-u) / u
        hist = scale * ((weights * decay) @ U)
        rhs = c + _divergence(-hist) / dz
        if source.shape[0]:
            rhs = rhs + source[step - n0]
        c[:] = solve_banded((1, 1), _banded(off, c.size, dz), rhs)
        g = np.diff(c) / dz
        F = off * g - hist
        U[:] = decay[:, None] * U + gain[:, None] * F[None, :]
        g_prev[:] = g
        if not np.isfinite(c.sum()):
            return step + 1
    return OK


def run_l1_graded(c, g_prev, Fh, n0, n1, dz, t, alpha, D_alpha, source):
    g2a = math.gamma(2.0 - alpha)
    b = 1.0 - alpha
    for step in range(n0, n1):
        m = step + 1
        tau = t[m] - t[m - 1]
        ann = tau ** (-alpha) / g2a
        off = D_alpha / ann
        k = np.arange(1, m)
        u, h = t[m] - t[k], t[k] - t[k - 1]
        a = u**b * np.expm1(b * np.log1p(h / u)) / (g2a * h) / ann  # no cancellation for h << u
        h = a @ Fh[1:m]
        rhs = c + _divergence(-h) / dz
        if source.shape[0]:
            rhs = rhs + source[step - n0]
        c[:] = solve_banded((1, 1), _banded(off, c.size, dz), rhs)
        g = np.diff(c) / dz
        Fh[m] = off * g - h
        g_prev[:] = g
        if not np.isfinite(c.sum()):
            return m
    return OK


def run_two_species(cd, cnd, n0, n1, dz, dt, D, k, beta):
    # TR-BDF2 as in the compiled loop, but each stage solves the whole 2n x 2n system
    # I - p M in s = c_d + c_nd, y = c_d - beta c_nd (unknowns interleaved per cell, a
    # (3, 3)-banded matrix; the stiff exchange sits on the y diagonal), not by elimination
    import scipy.sparse as sp

    n = cd.size
    p = (1.0 - 0.5 * math.sqrt(2.0)) * dt
    c0 = 0.5 * (math.sqrt(2.0) - 1.0)
    nb = np.full(n, 2.0)
    nb[0] = nb[-1] = 1.0 if n > 1 else 0.0
    lap = sp.diags([np.ones(n - 1), -nb, np.ones(n - 1)], [-1, 0, 1]) / dz**2
    a = p * D / (1.0 + beta)  # p D L c_d = a L (beta s + y)
    A = sp.bmat([[sp.identity(n) - a * beta * lap, -a * lap],
                 [-a * beta * lap, (1.0 + p * k * (1.0 + beta)) * sp.identity(n) - a * lap]])
    order = np.arange(2 * n).reshape(2, n).T.ravel()  # s_0, y_0, s_1, y_1, ...
    A = A.tocsr()[order][:, order]
    ab = np.zeros((7, 2 * n))  # ab[3 + i - j, j] = A[i, j]
    for d in range(-3, 4):
        diag = A.diagonal(d)
        ab[3 - d, max(d, 0):max(d, 0) + diag.size] = diag

    def stage(scale, wd, wn):
        dlap = D * _divergence(np.diff(cd)) / dz**2
        rs = scale * p * dlap + c0 * (wd + wn)
        ry = scale * p * (dlap - k * (1.0 + beta) * (cd - beta * cnd)) + c0 * (wd - beta * wn)
        sol = solve_banded((3, 3), ab, np.column_stack([rs, ry]).ravel(), check_finite=False)
        ds, dy = sol[0::2], sol[1::2]
        dd, dn = (beta * ds + dy) / (1.0 + beta), (ds - dy) / (1.0 + beta)
        cd[:] += dd
        cnd[:] += dn
        return dd, dn

    zero = np.zeros(n)
    for step in range(n0, n1):
        d1, e1 = stage(2.0, zero, zero)
        stage(1.0, d1, e1)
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


# -- tagged-grain Monte Carlo: scalar Python twins, draw for draw ----------------------

PAUSED = -2


def _fold(y, L, walls):
    if not walls or -L <= y <= L:
        return y  # inside: no rounding from the shift by L
    u = (y + L) % (4.0 * L)
    if u > 2.0 * L:
        u = 4.0 * L - u
    return u - L


def _reduce(y, L, walls):
    return y if not walls or -L <= y <= L else (y + L) % (4.0 * L) - L


def run_two_state(x, mobile, y0, mobile0, t, D, k, beta, L, walls, rng, state, budget):
    n_t, n = x.shape
    rates = {True: k, False: k * beta}
    times = [float(tj) for tj in t]
    p0, j = int(state[0]), int(state[1])
    y, m, s, last, tau = float(state[2]), bool(state[3]), float(state[4]), float(state[5]), float(state[6])
    events = 0
    for p in range(p0, n):
        if j < 0:
            y, m = float(y0[p]), bool(mobile0[p])
            s, last, tau, j = rng.standard_exponential() / rates[m], 0.0, 0.0, 0
        for jj in range(j, n_t):
            tj = times[jj]
            if events >= budget:
                state[:] = (p, jj, y, float(m), s, last, tau)
                return PAUSED
            # the switches in (last, tj], then the mobile time of the interval
            while s <= tj:
                if events >= budget:
                    state[:] = (p, jj, y, float(m), s, last, tau)
                    return PAUSED
                events += 1
                tau += (s - last) if m else 0.0
                last, m = s, not m
                s = last + rng.standard_exponential() / rates[m]
            tau += (tj - last) if m else 0.0
            last = tj
            if tau > 0.0:
                y += math.sqrt(2.0 * D * tau) * rng.standard_normal()
            x[jj, p] = _fold(y, L, walls)
            mobile[jj, p] = m
            y, tau = _reduce(y, L, walls), 0.0
            events += 1
        j = -1
    state[0], state[1] = n, -1
    return OK


def run_ctrw(x, y0, t, alpha, tau, sigma, L, walls, rng, state, budget):
    n_t, n = x.shape
    a_pi = alpha * math.pi

    def wait():
        u = 1.0 - rng.random()
        v = 1.0 - rng.random()
        return -tau * math.log(u) * (math.sin(a_pi * (1.0 - v)) / math.sin(a_pi * v)) ** (1.0 / alpha)

    times = [float(tj) for tj in t]
    p0, j = int(state[0]), int(state[1])
    y, s, jumps = float(state[2]), float(state[3]), float(state[4])
    events = 0
    for p in range(p0, n):
        if j < 0:
            y, s, jumps, j = float(y0[p]), wait(), 0.0, 0
        for jj in range(j, n_t):
            tj = times[jj]
            if events >= budget:
                state[:] = (p, jj, y, s, jumps)
                return PAUSED
            while s <= tj:
                if events >= budget:
                    state[:] = (p, jj, y, s, jumps)
                    return PAUSED
                events += 1
                jumps += 1.0
                s += wait()
            if jumps:
                y += sigma * math.sqrt(jumps) * rng.standard_normal()
            x[jj, p] = _fold(y, L, walls)
            y, jumps = _reduce(y, L, walls), 0.0
            events += 1
        j = -1
    state[0], state[1] = n, -1
    return OK
