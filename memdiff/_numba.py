"""Compiled loops: the only module of memdiff that imports numba.

Every function takes plain arrays, floats and ints (dt, α, β are arguments, never
closure constants, so a new value never recompiles), mutates its state arrays in
place, and returns an integer status. ``memdiff._loops`` holds a pure-NumPy twin of
each, with the same signature, that the tests compare against.

Grid conventions: ``c`` has ``n`` cell values; faces are the ``n - 1`` interior ones
(the walls carry no flux). The implicit matrix ``I - W0 L`` (L the Neumann
Laplacian) is tridiagonal with constant coefficients and is factored once by
:func:`tridiag_factor`. Each step solves for the increment,
``(I - W0 L)(c^n - c^{n-1}) = div(H^n + W0 g^{n-1})``, whose right-hand side is a
pure divergence: the mass changes only by the rounding of small increments.

Status: ``-1`` when every step finished with a finite state, otherwise the
(absolute) index of the first step whose state was not finite; the state arrays
then hold that step's values.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

OK = -1

#: the loops let LLVM fuse a*b + c into one rounding (fused multiply-add) and nothing else: no
#: reassociation, so a loop's result depends on its inputs alone, bit for bit, run after run
FMA = {"contract"}


@njit(cache=True)
def tridiag_factor(off, n, dz):
    """LU factors of ``I - off * L``; returns (cp, inv_denominator) for :func:`_solve`.

    The pivots are ``r + e_i`` (the last one ``e_{n-1}``), r = off/dz², with the excess
    ``e_0 = 1``, ``e_i = 1 + r e_{i-1}/(r + e_{i-1})`` in [1, i+1]: formed without the
    cancellation of ``1 + 2r - r²/pivot``, which loses the last pivot (of size about n,
    the matrix's constant mode) once r·eps > n, i.e. r > ~1e16. Accurate for any finite r.
    """
    r = off / (dz * dz)
    cp = np.zeros(n)
    inv = np.zeros(n)
    e = 1.0
    for i in range(n):
        if i > 0:
            # e <- 1 + r e / (r + e), without overflow for huge r or division by r = 0
            e = 1.0 + (e / (1.0 + e / r) if r >= 1.0 else e * r / (r + e))
        if i < n - 1:
            inv[i] = 1.0 / (r + e)
            cp[i] = -1.0 / (1.0 + e / r) if r >= 1.0 else -r / (r + e)
        else:
            inv[i] = 1.0 / e
    return cp, inv


@njit(cache=True, inline="always")
def _solve(rhs, cp, inv, lower, x):
    """x = (I - off L)^{-1} rhs from :func:`tridiag_factor`'s factors; ``lower`` = -off/dz².

    The one Thomas algorithm of every loop (:func:`_sweeps` after scaling by the pivots)."""
    for i in range(rhs.size):
        x[i] = rhs[i] * inv[i]
    _sweeps(x, cp, inv, lower)


@njit(cache=True, inline="always")
def _sweeps(x, cp, inv, lower):
    """The two sweeps of the Thomas algorithm on ``x = rhs / pivot`` (in place).

    The matrix is symmetric, so the forward multipliers lower/pivot_i are ``cp[i]``
    (upper/pivot_i) except in the last row: each sweep is then one multiply-add per cell on
    the critical path, ``x_i <- x_i - cp_i x_{i-1}``, which the loops' ``fastmath=FMA`` fuses.
    The value of the previous cell is carried in a register: reloading ``x[i+1]`` from the
    store just made puts store-to-load forwarding on that path (the backward sweep ran at
    less than half the forward one's speed)."""
    n = x.size
    if n == 1:
        return
    prev = x[0]
    for i in range(1, n - 1):
        prev = x[i] - cp[i] * prev
        x[i] = prev
    nxt = x[n - 1] - (lower * inv[n - 1]) * prev
    x[n - 1] = nxt
    for j in range(n - 1):
        i = n - 2 - j
        nxt = x[i] - cp[i] * nxt
        x[i] = nxt


@njit(cache=True, inline="always")
def _gradient(c, dz, g):
    for f in range(c.size - 1):
        g[f] = (c[f + 1] - c[f]) / dz


@njit(cache=True, inline="always")
def _divergence(h, dz, rhs):
    """rhs = (h_{i+1/2} - h_{i-1/2}) / dz with zero flux at the walls."""
    n = rhs.size
    left = 0.0
    for i in range(n):
        right = h[i] if i < n - 1 else 0.0
        rhs[i] = (right - left) / dz
        left = right


@njit(cache=True, inline="always")
def _divergence_times(h, inv_dz, rhs):
    """rhs = (h_{i+1/2} - h_{i-1/2}) * inv_dz with zero flux at the walls."""
    n = rhs.size
    rhs[0] = h[0] * inv_dz
    for i in range(1, n - 1):
        rhs[i] = (h[i] - h[i - 1]) * inv_dz
    rhs[n - 1] = (0.0 - h[n - 2]) * inv_dz


@njit(cache=True, inline="always")
def _increment(c, delta):
    for i in range(c.size):
        c[i] += delta[i]


#: above this u = a dt, e^{-u} < 1e-304 is negligible against the 1/u terms of phi0, phi1
PHI_LARGE_U = 700.0


@njit(cache=True, inline="always")
def _phi_scaled(u):
    """``(phi0, phi1) / dt`` of one exponential, u = a dt, for u <= :data:`PHI_LARGE_U`."""
    if u < 0.1:
        p0 = 0.0
        p1 = 0.0
        fact = 2.0
        term_u = 1.0
        for k in range(12):
            term = term_u / fact
            p0 += term
            p1 += (k + 1) * term
            term_u *= -u
            fact *= k + 3
        return p0, p1
    e = np.exp(-u)
    return (u - 1.0 + e) / (u * u), (1.0 - (1.0 + u) * e) / (u * u)


@njit(cache=True, inline="always")
def _phi(rate, tau):
    """``(phi0, phi1)`` of one exponential over a step tau (see :func:`exponential_phi`).

    For u = rate·tau beyond :data:`PHI_LARGE_U` (the exchange limit, k·dt beyond what
    doubles resolve) they are ``(1 - 1/u)/rate`` and ``(1/u)/rate``, formed from the rate:
    ``tau·p0(u)`` would lose the memory term to 0·(finite) once u overflows or 1/u² underflows.
    """
    u = rate * tau
    if u > PHI_LARGE_U:
        return (1.0 - 1.0 / u) / rate, (1.0 / u) / rate
    p0, p1 = _phi_scaled(u)
    return tau * p0, tau * p1


@njit(cache=True)
def exponential_phi(rates, dt):
    """``(phi0, phi1)``, arrays like ``rates``: the exact weights of a piecewise-linear g against
    each :math:`e^{-a(t_n-s)}` over one step dt (the twin is
    :func:`memdiff.quadrature.exponential_phi`). Finite for every a·dt >= 0, inf included."""
    phi0 = np.empty(rates.size)
    phi1 = np.empty(rates.size)
    for m in range(rates.size):
        phi0[m], phi1[m] = _phi(rates[m], dt)
    return phi0, phi1


@njit(cache=True, fastmath=FMA)
def run_exponential(c, g_prev, H, delta_prev, n0, n1, dz, t, h, n_euler, local, weights, rates, source):
    """Steps n0+1 .. n1 on the step times ``t`` of
    ``c^n - c^{n-1} = lag_n (c^{n-1} - c^{n-2}) - w_n div q^n + w_n s^n`` with
    ``q^n = -(local g^n + sum_m w_m H_m^n)`` and the exact exponential history
    ``H_m^n = e^{-a_m tau} H_m^{n-1} + tau (phi1 g^{n-1} + phi0 g^n)``, tau = t_n - t_{n-1}.

    Variable-step BDF2 (``w_n = tau (1+r)/(1+2r)``, ``lag_n = r^2/(1+2r)``, r the step
    ratio); backward Euler (``w_n = tau``, ``lag_n = 0``) for steps n <= ``n_euler`` and
    wherever r > 2 (BDF2 is zero-stable only for r < 1 + sqrt 2). Weights and the
    tridiagonal factors are recomputed only when tau or the method changes. ``h`` > 0 says that
    every step is h (a uniform grid: differences of ``t`` would vary in their last bits and
    refactor the matrix at every other step); 0 takes each step from ``t``.

    State (in place): ``c`` (n,), ``g_prev`` (n-1,) = grad c now, ``H`` (M, n-1),
    ``delta_prev`` (n,) = the last increment. ``source`` is (n1-n0, n) of s(t_n, z), or (0, n).
    """
    n = c.size
    M = weights.size
    hf = np.empty(n - 1)
    g = np.empty(n - 1)
    decay = np.empty(M)
    phi0 = np.empty(M)
    phi1 = np.empty(M)
    cp = np.empty(n)
    inv = np.empty(n)
    inv_dz = 1.0 / dz
    has_source = source.shape[0] > 0
    last_tau = -1.0
    last_w = -1.0
    w = 0.0
    lag = 0.0
    off = 0.0
    lower = 0.0
    for step in range(n0, n1):
        m_ = step + 1
        tau = h if h > 0.0 else t[m_] - t[m_ - 1]
        if m_ <= n_euler or m_ == 1:
            w, lag = tau, 0.0
        else:
            r = 1.0 if h > 0.0 else tau / (t[m_ - 1] - t[m_ - 2])
            if r > 2.0:
                w, lag = tau, 0.0
            else:
                w, lag = tau * (1.0 + r) / (1.0 + 2.0 * r), r * r / (1.0 + 2.0 * r)
        if tau != last_tau or w != last_w:
            wphi = 0.0
            for m in range(M):
                decay[m] = np.exp(-rates[m] * tau)
                phi0[m], phi1[m] = _phi(rates[m], tau)
                wphi += weights[m] * phi0[m]
            off = w * (local + wphi)
            cpf, invf = tridiag_factor(off, n, dz)
            cp[:] = cpf
            inv[:] = invf
            lower = -off * inv_dz * inv_dz
            last_tau, last_w = tau, w
        # the history flux on the faces, hf = sum_m w_m (e^{-a_m tau} H_m + phi1_m g^{n-1}); node-outer,
        # face-inner sweeps along memory (H is (M, n-1) in C order), each face summing m = 0, 1, ...
        if M == 0:
            for f in range(n - 1):
                hf[f] = 0.0
        for m in range(M):
            wm, dm, pm = weights[m], decay[m], phi1[m]
            Hm = H[m]
            if m == 0:
                for f in range(n - 1):
                    hf[f] = wm * (dm * Hm[f] + pm * g_prev[f])
            else:
                for f in range(n - 1):
                    hf[f] += wm * (dm * Hm[f] + pm * g_prev[f])
        # lag delta^{n-1} + div(w hf + off g^{n-1}) + w s^n, divided by the pivots, and the forward
        # sweep of the solve in the same pass (the flux of the face on the left and the eliminated
        # value of the cell on the left carried in registers) ...
        left = 0.0
        prev = 0.0
        row = step - n0
        for i in range(n - 1):
            right = w * hf[i] + off * g_prev[i]
            b = lag * delta_prev[i] + (right - left) * inv_dz
            if has_source:
                b += w * source[row, i]
            prev = b * inv[i] - cp[i] * prev
            delta_prev[i] = prev
            left = right
        b = lag * delta_prev[n - 1] + (0.0 - left) * inv_dz
        if has_source:
            b += w * source[row, n - 1]
        nxt = b * inv[n - 1] - (lower * inv[n - 1]) * prev
        delta_prev[n - 1] = nxt
        # ... then the backward sweep, the new c, its gradient and the sum for the finiteness check
        right_c = c[n - 1] + nxt
        c[n - 1] = right_c
        total = right_c
        for j in range(n - 1):
            i = n - 2 - j
            nxt = delta_prev[i] - cp[i] * nxt
            delta_prev[i] = nxt
            ci = c[i] + nxt
            c[i] = ci
            g[i] = (right_c - ci) * inv_dz
            right_c = ci
            total += ci
        for m in range(M):
            dm, p1, p0 = decay[m], phi1[m], phi0[m]
            Hm = H[m]
            for f in range(n - 1):
                Hm[f] = dm * Hm[f] + p1 * g_prev[f] + p0 * g[f]
        for f in range(n - 1):
            g_prev[f] = g[f]
        if not np.isfinite(total):
            return step + 1
    return OK


@njit(cache=True, fastmath=FMA)
def run_direct(c, G, delta_prev, n0, n1, dz, off, lag, cp, inv, W, s, source):
    """Steps n0+1 .. n1 of ``delta^m = lag delta^{m-1} + div(H^m + off g^{m-1})`` (solved
    with ``I - off L``) and the direct-sum history ``H^m = sum_{j=1}^{m-1} W_j g^{m-j} + s_m g^0``.

    ``G`` (N+1, n-1) holds the face gradients of every step so far; row 0 is g^0 and
    row m is written when step m completes. ``delta_prev`` (n,) is the last increment.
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
            h[f] = sm * G[0, f] + off * G[m - 1, f]
        for j in range(1, m):
            wj = W[j]
            row = m - j
            for f in range(F):
                h[f] += wj * G[row, f]
        _divergence(h, dz, rhs)
        for i in range(n):
            rhs[i] += lag * delta_prev[i]
        if has_source:
            for i in range(n):
                rhs[i] += source[step - n0, i]
        _solve(rhs, cp, inv, lower, delta_prev)
        _increment(c, delta_prev)
        _gradient(c, dz, G[m])
        total = 0.0
        for i in range(n):
            total += c[i]
        if not np.isfinite(total):
            return m
    return OK


@njit(cache=True, inline="always")
def _flux_step(c, g_prev, hist, off, dz, cp, inv, source, row, flux, rhs, delta):
    """One step of ``delta = div F + S``, ``F = off g^new - hist`` (the flux-form L1 family):
    ``(I - off L) delta = div(off g_prev - hist) + S`` by :func:`_solve`, then ``c``, ``g_prev``
    and ``flux`` updated. ``rhs`` and ``delta`` are (n,) work arrays. Returns sum(c)."""
    n = c.size
    inv_dz = 1.0 / dz
    for f in range(n - 1):
        flux[f] = off * g_prev[f] - hist[f]
    _divergence_times(flux, inv_dz, rhs)
    if row >= 0:
        for i in range(n):
            rhs[i] += source[row, i]
    _solve(rhs, cp, inv, -off * inv_dz * inv_dz, delta)
    total = 0.0
    for i in range(n):
        c[i] += delta[i]
        total += c[i]
    for f in range(n - 1):
        g = (c[f + 1] - c[f]) * inv_dz
        flux[f] = off * g - hist[f]
        g_prev[f] = g
    return total


@njit(cache=True, fastmath=FMA)
def run_soe(c, g_prev, U, n0, n1, dz, t, h, alpha, D_alpha, weights, rates, source):
    """Steps n0+1 .. n1 on the step times ``t`` of the fast L1 scheme in flux form:

    ``F^n = off_n g^n - h^n``, ``off_n = Gamma(2-alpha) tau_n^alpha D_alpha``,
    ``h^n = Gamma(2-alpha) tau_n^alpha sum_i w_i e^{-s_i tau_n} U_i``, ``delta^n = div F^n + S^n``
    (solved with ``I - off_n L``), then ``U_i <- e^{-s_i tau_n} U_i + F^n (1 - e^{-s_i tau_n})/(s_i tau_n)``:
    U_i is the SOE history of the piecewise-constant flux rate, decayed to t_{n-1}.

    ``h`` > 0: every step is h (as in :func:`run_exponential`); 0: steps from ``t``.
    State (in place): ``c`` (n,), ``g_prev`` (n-1,), ``U`` (M, n-1). ``source`` is
    (n1-n0, n) of step integrals, or (0, n).
    """
    n = c.size
    M = weights.size
    if n1 <= n0:
        return OK
    hist = np.empty(n - 1)
    flux = np.empty(n - 1)
    rhs = np.empty(n)
    delta = np.empty(n)
    decay = np.empty(M)
    gain = np.empty(M)
    decay_next = np.empty(M)
    gain_next = np.empty(M)
    cp = np.empty(n)
    inv = np.empty(n)
    g2a = math.gamma(2.0 - alpha)
    last_tau = -1.0
    off = 0.0
    scale = 0.0
    # Within a chunk U holds V = e^{-s_m tau_n} U_m, the history already decayed over the coming
    # step, and hist its sum: one sweep over U per step then does both the update of step n and
    # the history of step n+1, V <- e^{-s tau_{n+1}} (V + gain_n F^n), hist += w V. At the ends of
    # a chunk U is the undecayed history, as saved in checkpoints; the first step of a chunk
    # decays it (the same sweep with gain 0) and the last one does not (decay 1), so chunking
    # does not change a value. All three are :func:`_soe_sweep`.
    tau = h if h > 0.0 else t[n0 + 1] - t[n0]
    _soe_decay(rates, tau, decay, gain)
    zeros = np.zeros(M)
    flux[:] = 0.0
    _soe_sweep(U, decay, zeros, flux, weights, hist)  # V = e^{-s tau} (U + 0)
    ones = np.ones(M)
    for step in range(n0, n1):
        tau = h if h > 0.0 else t[step + 1] - t[step]
        if tau != last_tau:
            scale = g2a * tau**alpha
            off = scale * D_alpha
            cpf, invf = tridiag_factor(off, n, dz)
            cp[:] = cpf
            inv[:] = invf
            last_tau = tau
        for i in range(n - 1):
            hist[i] *= scale
        total = _flux_step(c, g_prev, hist, off, dz, cp, inv, source, step - n0 if source.shape[0] else -1, flux, rhs, delta)
        if step == n1 - 1:
            _soe_sweep(U, ones, gain, flux, weights, hist)  # U = V + gain F: undecayed at the chunk's end
        else:
            tau_next = h if h > 0.0 else t[step + 2] - t[step + 1]
            if tau_next == tau:
                decay_next[:] = decay
                gain_next[:] = gain
            else:
                _soe_decay(rates, tau_next, decay_next, gain_next)
            _soe_sweep(U, decay_next, gain, flux, weights, hist)
            decay[:] = decay_next
            gain[:] = gain_next
        if not np.isfinite(total):
            return step + 1
    return OK


@njit(cache=True, inline="always")
def _soe_sweep(U, decay, gain, flux, weights, hist):
    """The one sweep over the SOE history: ``U_m <- decay_m (U_m + gain_m F)`` and
    ``hist = sum_m w_m U_m`` of the result, node-outer and face-inner (along memory).

    Four nodes per pass over the faces: ``hist`` is then loaded and stored once per four
    updates instead of once per update (measured 2.65e9 against 1.85e9 updates/s, M = 50 on
    199 faces; a bare update loop without the sum runs 3.2e9/s)."""
    F = flux.size
    M = U.shape[0]
    for i in range(F):
        hist[i] = 0.0
    m = 0
    while m + 4 <= M:
        d0, d1, d2, d3 = decay[m], decay[m + 1], decay[m + 2], decay[m + 3]
        g0, g1, g2, g3 = gain[m], gain[m + 1], gain[m + 2], gain[m + 3]
        w0, w1, w2, w3 = weights[m], weights[m + 1], weights[m + 2], weights[m + 3]
        U0, U1, U2, U3 = U[m], U[m + 1], U[m + 2], U[m + 3]
        for i in range(F):
            f = flux[i]
            v0 = d0 * (U0[i] + g0 * f)
            v1 = d1 * (U1[i] + g1 * f)
            v2 = d2 * (U2[i] + g2 * f)
            v3 = d3 * (U3[i] + g3 * f)
            U0[i] = v0
            U1[i] = v1
            U2[i] = v2
            U3[i] = v3
            hist[i] += (w0 * v0 + w1 * v1) + (w2 * v2 + w3 * v3)
        m += 4
    while m < M:
        dm, gm, wm = decay[m], gain[m], weights[m]
        Um = U[m]
        for i in range(F):
            v = dm * (Um[i] + gm * flux[i])
            Um[i] = v
            hist[i] += wm * v
        m += 1


@njit(cache=True, inline="always")
def _soe_decay(rates, tau, decay, gain):
    """``decay = e^{-s tau}`` and ``gain = (1 - e^{-s tau})/(s tau)`` of every node (in place)."""
    for m in range(rates.size):
        u = rates[m] * tau
        decay[m] = np.exp(-u)
        gain[m] = -np.expm1(-u) / u if u > 1e-12 else 1.0 - 0.5 * u


@njit(cache=True, fastmath=FMA)
def run_l1_graded(c, g_prev, Fh, n0, n1, dz, t, alpha, D_alpha, source):
    """Steps n0+1 .. n1 of the L1 scheme on arbitrary step times ``t``, in flux form:

    ``a_nn F^n + sum_{k<n} a_nk F^k = D_alpha g^n``, ``delta^n = div F^n + S^n``, with
    ``a_nk = [(t_n - t_{k-1})^{1-alpha} - (t_n - t_k)^{1-alpha}] / (Gamma(2-alpha) tau_k)``, formed as
    ``u^{1-alpha} expm1((1-alpha) log1p(tau_k/u)) / (Gamma(2-alpha) tau_k)``, u = t_n - t_k.
    ``Fh`` (N+1, n-1) keeps every face flux (row k = F^k). O(n) per face and step.
    """
    n = c.size
    hist = np.empty(n - 1)
    rhs = np.empty(n)
    delta = np.empty(n)
    g2a = math.gamma(2.0 - alpha)
    b = 1.0 - alpha
    for step in range(n0, n1):
        m_ = step + 1
        tn = t[m_]
        ann = (tn - t[m_ - 1]) ** (-alpha) / g2a
        off = D_alpha / ann
        cp, inv = tridiag_factor(off, n, dz)
        for f in range(n - 1):
            hist[f] = 0.0
        for k in range(1, m_):
            # ((u + h)^b - u^b) / h without cancellation when h << u (strongly graded grids)
            u = tn - t[k]
            h = t[k] - t[k - 1]
            a = u**b * math.expm1(b * math.log1p(h / u)) / (g2a * h) / ann
            for f in range(n - 1):
                hist[f] += a * Fh[k, f]
        total = _flux_step(c, g_prev, hist, off, dz, cp, inv, source, step - n0 if source.shape[0] else -1, Fh[m_], rhs, delta)
        if not np.isfinite(total):
            return m_
    return OK


@njit(cache=True, inline="always")
def _two_species_stage(cd, cnd, scale, c0, wd, wn, dz, pD, beta, kappa, inv_sigma, cp, inv, lower, g, lap, rhs, dd, dn):
    """One implicit stage ``(I - p M) delta = scale p M u + c0 w`` of Eq. (1) (``react_diff``),
    M = [[D L - k, k beta], [k, -k beta]], u = (cd, cnd), w = (wd, wn); adds delta to u.

    In s = c_d + c_nd and y = c_d - beta c_nd the exchange is diagonal: eliminating the y row,
    ``dy = (R_y + p D L dd) / Q``, Q = 1 + p k (1 + beta), leaves one tridiagonal system,
    ``(I - (p D / sigma) L) dd = (p D L (scale cd) + c0 wd) / sigma - kappa (scale y - c0 beta wn)``,
    with ``1/sigma = (1 + p k beta) / Q`` and ``kappa = p k / Q <= 1/(1 + beta)``: every term is of
    the size of the state (the stiff p k y is only ever divided by Q). Then the s row gives
    ``dn = p D L (scale cd + dd) + c0 (wd + wn) - dd``: a divergence plus the previous stage's
    increment, so the mass changes only by rounding. (Eliminating c_nd instead loses a
    factor 1/beta to cancellation when k dt >> 1.)
    """
    n = cd.size
    _gradient(cd, dz, g)
    for f in range(n - 1):
        g[f] *= scale * pD
    _divergence(g, dz, lap)
    for i in range(n):
        rhs[i] = (lap[i] + c0 * wd[i]) * inv_sigma - kappa * (scale * (cd[i] - beta * cnd[i]) - c0 * beta * wn[i])
    _solve(rhs, cp, inv, lower, dd)
    _gradient(dd, dz, g)
    for f in range(n - 1):
        g[f] *= pD
    _divergence(g, dz, rhs)
    for i in range(n):
        dn[i] = (lap[i] + rhs[i]) + c0 * (wd[i] + wn[i]) - dd[i]
        cd[i] += dd[i]
        cnd[i] += dn[i]


@njit(cache=True, fastmath=FMA)
def run_two_species(cd, cnd, n0, n1, dz, dt, D, k, beta):
    """Steps n0+1 .. n1 (each of length dt) of Eq. (1) (``react_diff``) by TR-BDF2 on the
    coupled system u' = M u, u = (c_d, c_nd), M = [[D L - k, k beta], [k, -k beta]].

    TR-BDF2 with gamma = 2 - sqrt 2 (Bank et al. 1985; Hosea & Shampine 1996): a trapezoidal
    stage to t + gamma dt, then BDF2 through t, t + gamma dt, t + dt. Both stages solve with
    ``I - p M``, p = (1 - sqrt(2)/2) dt, so one factorisation serves the run:

        (I - p M) d1 = 2 p M u,            U = u + d1,
        (I - p M) d2 = c0 d1 + p M U,      u' = U + d2,     c0 = (sqrt 2 - 1) / 2.

    L-stable (the amplification of every mode tends to 0 as dt -> inf) and second order, with
    no splitting error between diffusion and the stiff exchange. In place; status as above.
    """
    n = cd.size
    p = (1.0 - 0.5 * math.sqrt(2.0)) * dt
    c0 = 0.5 * (math.sqrt(2.0) - 1.0)
    pD = p * D
    pk = p * k
    Q = 1.0 + pk * (1.0 + beta)
    kappa = pk / Q
    inv_sigma = (1.0 + pk * beta) / Q
    off = pD * inv_sigma
    cp, inv = tridiag_factor(off, n, dz)
    lower = -off / (dz * dz)
    g = np.empty(n - 1)
    lap = np.empty(n)
    rhs = np.empty(n)
    zero = np.zeros(n)
    d1 = np.empty(n)
    e1 = np.empty(n)
    d2 = np.empty(n)
    e2 = np.empty(n)
    for step in range(n0, n1):
        _two_species_stage(cd, cnd, 2.0, 0.0, zero, zero, dz, pD, beta, kappa, inv_sigma, cp, inv, lower, g, lap, rhs, d1, e1)
        _two_species_stage(cd, cnd, 1.0, c0, d1, e1, dz, pD, beta, kappa, inv_sigma, cp, inv, lower, g, lap, rhs, d2, e2)
        total = 0.0
        for i in range(n):
            total += cd[i] + cnd[i]
        if not np.isfinite(total):
            return step + 1
    return OK


#: multiply-adds of :func:`reciprocal_series` per compiled call (about 0.1 s): between calls Python
#: runs, so Ctrl-C during a long set-up (the L1 weights of 2**17 steps take ~15 s) is seen at once
RECIPROCAL_BUDGET = 5e7


def reciprocal_series(b):
    """Coefficients r of 1/b(zeta) (b[0] != 0): r_0 = 1/b_0, r_m = -(sum_{k=1}^m b_k r_{m-k}) / b_0.

    O(N²): computed a block of rows per compiled call (:data:`RECIPROCAL_BUDGET` multiply-adds),
    so that a KeyboardInterrupt is raised within a fraction of a second; the same operations in
    the same order as one call, bit for bit."""
    N = b.size
    r = np.zeros(N)
    m = 0
    while m < N:
        # rows m .. m1-1 cost about (m1² - m²)/2 multiply-adds
        m1 = min(N, max(m + 1, int(math.sqrt(float(m) * m + 2.0 * RECIPROCAL_BUDGET))))
        _reciprocal_rows(b, r, m, m1)
        m = m1
    return r


@njit(cache=True)
def _reciprocal_rows(b, r, m0, m1):
    """Rows m0 .. m1-1 of :func:`reciprocal_series`, in place (rows below m0 already in r)."""
    if m0 == 0:
        r[0] = 1.0 / b[0]
        m0 = 1
    for m in range(m0, m1):
        acc = 0.0
        for k in range(1, m + 1):
            acc += b[k] * r[m - k]
        r[m] = -acc * r[0]


# -- tagged-grain Monte Carlo (memdiff.particles) -------------------------------------
#
# One particle at a time, all of its output times before the next particle: the only
# arrays are the outputs (n_t, n_particles), and the order of the random draws is fixed
# by the particle index alone, which is what lets memdiff._loops reproduce it draw for
# draw. Positions are kept unfolded (free motion on the line) between output times and
# folded into [-L, L] when stored, which is exact for reflecting walls (method of images);
# after each output the coordinate is reduced modulo the period 4L (the fold is 4L-periodic
# and the increments do not depend on the position), so it never grows beyond [-L, 3L) and
# keeps its absolute precision over any number of wall crossings.
#
# The loops are resumable: ``state`` holds the grain in progress and its place, and a call
# returns PAUSED after ``budget`` events (switches or jumps, and output times), so that
# memdiff.particles returns to Python (where Ctrl-C is seen) every ~1 s of work. The draws
# do not depend on where the calls pause: the result is bit-identical for any budget.

PAUSED = -2


@njit(cache=True, inline="always")
def _fold(y, L, walls):
    """Reflect the unfolded coordinate ``y`` into [-L, L]; the identity when not ``walls``."""
    if not walls or -L <= y <= L:
        return y  # inside: no rounding from the shift by L
    u = (y + L) % (4.0 * L)
    if u > 2.0 * L:
        u = 4.0 * L - u
    return u - L


@njit(cache=True, inline="always")
def _reduce(y, L, walls):
    """``y`` modulo the fold's period 4L, into [-L, 3L) (the identity inside [-L, L] or without walls)."""
    if not walls or -L <= y <= L:
        return y
    return (y + L) % (4.0 * L) - L


@njit(cache=True)
def run_two_state(x, mobile, y0, mobile0, t, D, k, beta, L, walls, rng, state, budget):
    """Exact two-state (mobile/frozen) grains, written into ``x`` and ``mobile`` (n_t, n).

    Per particle: the next switch is ``Exp(rate)`` after the last one (rate ``k`` when
    mobile, ``k beta`` when frozen); the time spent mobile between consecutive output
    times is summed exactly over every switch in between, and ``y`` gains
    ``sqrt(2 D tau_mobile) N(0, 1)``, one normal per output time with tau_mobile > 0.
    Draw order per particle: the first switch, then for each output time the switches
    inside it in order, then its normal. ``t`` (n_t,) is non-decreasing and >= 0.

    ``state`` (7,) = (p, j, y, mobile, next switch, last switch, mobile time so far) of the
    grain in progress, j = -1 before its first draw; start with (0, -1, 0, 0, 0, 0, 0).
    Returns PAUSED after ``budget`` events (switches and output times), OK when done.
    """
    n_t, n = x.shape
    two_D = 2.0 * D
    on_rate = k * beta
    p = int(state[0])
    j = int(state[1])
    y = state[2]
    m = state[3] != 0.0
    s = state[4]
    last = state[5]
    tau = state[6]
    events = 0
    while p < n:
        if j < 0:
            y = y0[p]
            m = mobile0[p]
            s = rng.standard_exponential() / (k if m else on_rate)
            last = 0.0
            tau = 0.0
            j = 0
        while j < n_t:
            tj = t[j]
            if events >= budget:
                state[0], state[1], state[2], state[3] = p, j, y, 1.0 if m else 0.0
                state[4], state[5], state[6] = s, last, tau
                return PAUSED
            while s <= tj:
                if events >= budget:
                    state[0], state[1], state[2], state[3] = p, j, y, 1.0 if m else 0.0
                    state[4], state[5], state[6] = s, last, tau
                    return PAUSED
                events += 1
                if m:
                    tau += s - last
                last = s
                m = not m
                s = last + rng.standard_exponential() / (k if m else on_rate)
            if m:
                tau += tj - last
            last = tj
            if tau > 0.0:
                y += math.sqrt(two_D * tau) * rng.standard_normal()
            x[j, p] = _fold(y, L, walls)
            mobile[j, p] = m
            y = _reduce(y, L, walls)
            tau = 0.0
            j += 1
            events += 1
        p += 1
        j = -1
    state[0], state[1] = n, -1
    return OK


@njit(cache=True)
def run_ctrw(x, y0, t, alpha, tau, sigma, L, walls, rng, state, budget):
    """Continuous-time random walk with Mittag-Leffler waiting times, into ``x`` (n_t, n).

    Waiting time ``w = tau (-ln U) (sin(alpha pi (1-V)) / sin(alpha pi V))^(1/alpha)``
    with ``U = 1 - random()``, ``V = 1 - random()`` (drawn in that order), which is
    ``sin(alpha pi)/tan(alpha pi V) - cos(alpha pi)`` written without cancellation.
    Jumps are N(0, sigma^2); the n_j jumps between two output times add up to
    ``sigma sqrt(n_j) N(0, 1)``, one normal per output time with n_j > 0. Renewal at 0.

    ``state`` (5,) = (p, j, y, next renewal, jumps so far) of the grain in progress, j = -1
    before its first draw; start with (0, -1, 0, 0, 0). Returns PAUSED after ``budget``
    events (jumps and output times), OK when done.
    """
    n_t, n = x.shape
    a_pi = alpha * math.pi
    inv_alpha = 1.0 / alpha
    p = int(state[0])
    j = int(state[1])
    y = state[2]
    s = state[3]
    jumps = state[4]
    events = 0
    while p < n:
        if j < 0:
            y = y0[p]
            u = 1.0 - rng.random()
            v = 1.0 - rng.random()
            s = -tau * math.log(u) * (math.sin(a_pi * (1.0 - v)) / math.sin(a_pi * v)) ** inv_alpha
            jumps = 0.0
            j = 0
        while j < n_t:
            tj = t[j]
            if events >= budget:
                state[0], state[1], state[2], state[3], state[4] = p, j, y, s, jumps
                return PAUSED
            while s <= tj:
                if events >= budget:
                    state[0], state[1], state[2], state[3], state[4] = p, j, y, s, jumps
                    return PAUSED
                events += 1
                jumps += 1.0
                u = 1.0 - rng.random()
                v = 1.0 - rng.random()
                s += -tau * math.log(u) * (math.sin(a_pi * (1.0 - v)) / math.sin(a_pi * v)) ** inv_alpha
            if jumps > 0.0:
                y += sigma * math.sqrt(jumps) * rng.standard_normal()
            x[j, p] = _fold(y, L, walls)
            y = _reduce(y, L, walls)
            jumps = 0.0
            j += 1
            events += 1
        p += 1
        j = -1
    state[0], state[1] = n, -1
    return OK
