"""The three grain models of :mod:`memdiff.particles` whose densities are memdiff's continuum
models: :func:`two_state` and :func:`ctrw` (the compiled loops, called in resumable budgets of
events by :func:`_run_resumable`) and :func:`renewal` (NumPy, one pass per stay)."""

from __future__ import annotations

import math

import numpy as np

from .. import _backend, _validate
from . import _costs
from ._common import fold, generator, half_length, initial_positions, initial_states, make_sample, output_times
from .sample import ParticleSample

#: the starts of :func:`renewal`
RENEWAL_STARTS = ("equilibrium", "mobile")


def two_state(n_particles, *, D, k, beta, t, L=1.0, x0=0.0, seed=None, mobile0=None, backend=None) -> ParticleSample:
    r"""Grains switching between a mobile (Brownian) and a frozen state, Eq. (1) (``react_diff``).

    A mobile grain diffuses with diffusivity D and freezes at rate k; a frozen grain
    stays put and is released at rate kβ. The equilibrium mobile fraction is
    :math:`p = \beta/(1+\beta)`; from an equilibrium start, on the free line

    .. math::

        \langle (x-x_0)^2\rangle = 2D_F t,\quad D_F = Dp,\qquad
        \langle (x-x_0)^2\rangle_\text{mobile at t} = 2D_F t + 2(D-D_F)\frac{1-e^{-at}}{a},
        \quad a = k(1+\beta),

    and the mobile fraction from an all-mobile start is :math:`p + (1-p)e^{-at}`.

    Parameters
    ----------
    n_particles : int
        Number of grains (>= 1).
    D, k, beta : float
        Diffusivity of mobile grains, freezing rate, and ratio release rate / k (> 0).
    t : float or 1-D array_like
        Output times, non-decreasing, >= 0 (t = 0 gives x0 and the initial states).
    L : float, optional
        Half-length of the tumbler (> 0, default 1), or ``math.inf`` for the free line.
    x0 : float or array_like, shape (n_particles,)
        Initial positions in [-L, L].
    seed : int, numpy.random.Generator or None
        Seed of ``numpy.random.default_rng``; a Generator is used (and advanced) as is.
    mobile0 : None, bool or bool array_like, shape (n_particles,)
        Initial states; None draws each grain mobile with probability p.
    backend : {"numba", "numpy"}, optional
        The compiled loop (default) or its NumPy twin, which draws the same numbers in the same order.

    Returns
    -------
    ParticleSample
        ``model="two_state"``, ``mobile`` the states at the output times.

    Notes
    -----
    Exact in time: per grain the switching times are drawn as
    :math:`\mathrm{Exp}(k)` or :math:`\mathrm{Exp}(k\beta)` waits, the time
    :math:`\tau_j` spent mobile in :math:`(t_{j-1}, t_j]` is summed over every switch
    inside, and :math:`y \mathrel{+}= \sqrt{2D\tau_j}\,\xi_j`, :math:`\xi_j \sim N(0,1)`.
    """
    n = _validate.positive_int("n_particles", n_particles)
    _backend.get(backend)
    D = _validate.positive("D", D)
    k = _validate.positive("k", k)
    beta = _validate.positive("beta", beta)
    t = output_times(t)
    L = half_length(L)
    x0 = initial_positions(x0, n, L)
    _costs.check_two_state_cost(n, D, k, beta, t, L)
    rng = generator(seed)
    if mobile0 is None:
        start = rng.random(n) < beta / (1.0 + beta)
    else:
        start = initial_states(mobile0, n)
    x = np.empty((t.size, n))
    mobile = np.empty((t.size, n), dtype=np.bool_)
    walls = math.isfinite(L)
    loops = _backend.get(backend)
    loop = lambda state, budget: loops.run_two_state(x, mobile, x0, start, t, D, k, beta, L if walls else 0.0, walls,
                                                     rng, state, budget)
    _run_resumable(loops, loop, 7, _costs.TWO_STATE_CHUNK_EVENTS, "two_state")
    params = {"D": D, "k": k, "beta": beta}
    return make_sample("two_state", t, x, x0, mobile, L, params, seed)


def ctrw(n_particles, *, alpha, D_alpha, t, L=1.0, x0=0.0, seed=None, tau=None, backend=None) -> ParticleSample:
    r"""Continuous-time random walk with Mittag-Leffler waiting times, Eq. (25) (``tfrac_de``).

    Renewal at t = 0; waits (exact sampler, Kozubowski; Fulger, Scalas & Germano 2008)

    .. math::

        w = -\tau\ln U\,\Big(\frac{\sin\alpha\pi}{\tan\alpha\pi V} - \cos\alpha\pi\Big)^{1/\alpha}
          = -\tau\ln U\,\Big(\frac{\sin\alpha\pi(1-V)}{\sin\alpha\pi V}\Big)^{1/\alpha},

    U, V uniform on (0, 1] (α = 1: :math:`\mathrm{Exp}(\tau)`), and jumps
    :math:`N(0,\sigma^2)`, :math:`\sigma^2 = 2D_\alpha\tau^\alpha`. The number of jumps
    has :math:`E[N(t)] = (t/\tau)^\alpha/\Gamma(1+\alpha)` and
    :math:`E[N(N-1)] = 2(t/\tau)^{2\alpha}/\Gamma(1+2\alpha)` exactly, so on the free line

    .. math::

        \langle (x-x_0)^2\rangle = \frac{2D_\alpha t^\alpha}{\Gamma(1+\alpha)},\qquad
        \langle (x-x_0)^4\rangle = 3\sigma^4 E[N^2]

    at every t whatever τ; as τ -> 0 the density tends to the solution of
    :math:`\partial_t c = D_\alpha\,{}_0\mathcal D_t^{1-\alpha}\partial_z^2 c`
    (:func:`memdiff.exact.fractional_pulse`).

    Parameters
    ----------
    n_particles : int
        Number of grains (>= 1).
    alpha : float
        Exponent, in (0, 1].
    D_alpha : float
        Generalised diffusivity (> 0).
    t : float or 1-D array_like
        Output times, non-decreasing, >= 0.
    L, x0, seed, backend
        As in :func:`two_state`.
    tau : float or None
        Waiting-time scale (> 0). None chooses
        :math:`\tau = t_\max (1000\,\Gamma(1+\alpha))^{-1/\alpha}`: 1000 expected jumps by
        max(t) (τ = 1 if max(t) = 0).

    Returns
    -------
    ParticleSample
        ``model="ctrw"``, ``mobile=None``; ``params`` holds ``tau`` and ``jump_std`` = σ.

    Notes
    -----
    The :math:`n_j` jumps between two output times are added as one normal of variance
    :math:`n_j\sigma^2` (exact), so the cost is two uniforms per jump.
    """
    n = _validate.positive_int("n_particles", n_particles)
    _backend.get(backend)
    alpha = _validate.in_interval("alpha", alpha, 0.0, 1.0, closed="right")
    D_alpha = _validate.positive("D_alpha", D_alpha)
    t = output_times(t)
    L = half_length(L)
    x0 = initial_positions(x0, n, L)
    if tau is None:
        t_max = float(t.max())
        tau = t_max * (_costs.EXPECTED_JUMPS * math.gamma(1.0 + alpha)) ** (-1.0 / alpha) if t_max > 0 else 1.0
    else:
        tau = _validate.positive("tau", tau)
    sigma = math.sqrt(2.0 * D_alpha * tau**alpha)
    if not math.isfinite(sigma) or sigma == 0.0:
        raise ValueError(f"jump_std = sqrt(2 D_alpha tau^alpha) = {sigma!r} is not a positive double for D_alpha={D_alpha!r}, "
                         f"tau={tau!r}, alpha={alpha!r}; choose D_alpha and tau with 2 D_alpha tau^alpha in [1e-300, 1e300]")
    _costs.check_ctrw_cost(n, alpha, D_alpha, tau, t, L)
    rng = generator(seed)
    x = np.empty((t.size, n))
    walls = math.isfinite(L)
    loops = _backend.get(backend)
    loop = lambda state, budget: loops.run_ctrw(x, x0, t, alpha, tau, sigma, L if walls else 0.0, walls, rng,
                                                state, budget)
    _run_resumable(loops, loop, 5, _costs.CTRW_CHUNK_EVENTS, "ctrw")
    params = {"alpha": alpha, "D_alpha": D_alpha, "tau": tau, "jump_std": sigma}
    return make_sample("ctrw", t, x, x0, None, L, params, seed)


def renewal(n_particles, *, D, k, bed, t, L=1.0, x0=0.0, start="equilibrium", seed=None, flowing=None) -> ParticleSample:
    r"""Grains alternating between the flowing layer and the bed (``DESIGN.md`` §6).

    A grain in the flowing layer (mobile) diffuses with diffusivity D and stays there an
    :math:`\mathrm{Exp}(k)` time (or a time drawn from ``flowing``); then it rests in the bed
    (frozen) for a time drawn from ``bed``, and so on, all stays independent. From the
    equilibrium start the mobile concentration obeys the memory-flux equation exactly with
    :math:`\hat K(s) = D/(1 + k\hat\Phi_b(s))` (:class:`memdiff.kernels.MobileImmobile`), and
    on the free line every finite-mean bed law gives

    .. math::

        \langle (x-x_0)^2\rangle = 2D_F t,\qquad D_F = \frac{D}{1 + k\bar\tau_b}
        \quad\Big(\frac{D\,\bar\tau_f}{\bar\tau_f + \bar\tau_b}\text{ with a flowing law}\Big).

    The exact per-mode reference is :func:`memdiff.exact.renewal_modes`. An exponential bed law
    of mean 1/(kβ) is :func:`two_state` with the same D, k, β.

    Parameters
    ----------
    n_particles : int
        Number of grains (>= 1).
    D : float
        Diffusivity in the flowing layer (> 0).
    k : float or None
        Rate of leaving the flowing layer (> 0): its stays are :math:`\mathrm{Exp}(k)`. With
        ``flowing`` given, None (or 1/flowing.mean, accepted as a check).
    bed : memdiff.residence.ResidenceLaw
        Law of the bed stays (any law; an infinite mean needs ``start="mobile"``).
    t : float or 1-D array_like
        Output times, non-decreasing, >= 0.
    L, x0, seed
        As in :func:`two_state`.
    start : {"equilibrium", "mobile"}
        ``"equilibrium"``: each grain mobile with probability
        :math:`\bar\tau_f/(\bar\tau_f + \bar\tau_b)` (= 1/(1 + kτ̄_b)), in the middle of a stay:
        its remaining time is drawn from the forward-recurrence law :math:`\Phi(t)/\bar\tau`
        of its state (``sample_residual``; Exp(k) again in the layer). Needs finite means.
        ``"mobile"``: every grain has just entered the layer (the only start for a bed law of
        infinite mean, which never reaches equilibrium).
    flowing : memdiff.residence.ResidenceLaw or None
        Law of the flowing-layer stays instead of Exp(k); it must have a finite mean (a layer
        transit is short), and k = 1/flowing.mean.

    Returns
    -------
    ParticleSample
        ``model="renewal"``, ``mobile`` the states at the output times (False: in the bed);
        ``params`` holds ``D, k, bed, flowing, start`` (k = 1/flowing.mean with a flowing law).

    Notes
    -----
    Exact in time, like :func:`two_state`: the position is the Brownian motion run on the
    grain's accumulated mobile time, :math:`y(t_j) = y_0 + W(2D\,M(t_j))`. The stays are drawn
    one after the other, vectorised over the grains whose stay begins by max(t) (one NumPy pass
    per stay), giving :math:`M(t_j)`; then
    :math:`y \mathrel{+}= \sqrt{2D(M(t_j) - M(t_{j-1}))}\,\xi_j` and the fold onto [-L, L]
    (reflecting walls). A stay that ends exactly at an output time counts as over (the state
    is right-continuous). The laws' ``sample(n, rng)`` take the same Generator, so a seed gives
    the same grains.
    """
    from .. import residence

    n = _validate.positive_int("n_particles", n_particles)
    D = _validate.positive("D", D)
    if not isinstance(bed, residence.ResidenceLaw):
        raise TypeError(f"bed must be a memdiff.residence.ResidenceLaw, got {bed!r}")
    k, mean_f = residence.layer_stay(k, flowing)
    t = output_times(t)
    L = half_length(L)
    x0 = initial_positions(x0, n, L)
    mean_b = float(bed.mean)
    if start not in RENEWAL_STARTS:
        raise ValueError(f"start must be one of {', '.join(map(repr, RENEWAL_STARTS))}, got {start!r}")
    if start == "equilibrium" and not math.isfinite(mean_b):
        raise ValueError(f"start='equilibrium' needs a bed law of finite mean, got {bed!r} with mean {mean_b!r}: it has "
                         "no equilibrium (the grains age); use start='mobile'")
    _costs.check_renewal_cost(n, D, mean_f, mean_b, t, L)
    rng = generator(seed)

    def layer(count, residual=False):
        if flowing is None:
            return rng.standard_exponential(count) * mean_f  # memoryless: the residual stay is Exp(k) again
        return np.asarray(flowing.sample_residual(count, rng) if residual else flowing.sample(count, rng), dtype=float)

    def rest(count, residual=False):
        return np.asarray(bed.sample_residual(count, rng) if residual else bed.sample(count, rng), dtype=float)

    x = np.empty((t.size, n))
    mobile = np.empty((t.size, n), dtype=np.bool_)
    block = max(1, _costs.RENEWAL_BLOCK_PAIRS // t.size)
    for first in range(0, n, block):
        _renewal_block(x, mobile, first, min(n, first + block), t, start, mean_f, mean_b, layer, rest, rng)
    # x holds M(t_j) now; walk the unfolded Brownian coordinate through the mobile-time increments
    walls = math.isfinite(L)
    y = x0.copy()
    before = np.zeros(n)
    for j in range(t.size):
        now = x[j].copy()
        y += np.sqrt(2.0 * D * (now - before)) * rng.standard_normal(n)
        before = now
        if walls:
            x[j], y = fold(y, L)
        else:
            x[j] = y
    params = {"D": D, "k": k, "bed": bed, "flowing": flowing, "start": start}
    return make_sample("renewal", t, x, x0, mobile, L, params, seed)


def _renewal_block(M, mobile, lo, hi, t, start, mean_f, mean_b, layer, rest, rng) -> None:
    """Fill ``M[:, lo:hi]`` with each grain's mobile time by each output time and ``mobile[:, lo:hi]``
    with its state, one vectorised pass per stay over the grains whose stay begins by max(t).

    Each grain remembers its first output time not yet filled, ``t[nxt]`` (>= the beginning of its
    stay), so a pass that ends no stay after an output time costs a gather and a compare."""
    n_t = t.size
    t_final = float(t[-1])
    count = hi - lo
    M_block = np.empty((count, n_t))  # grain-major: a grain's outputs are contiguous
    state_block = np.empty((count, n_t), dtype=np.bool_)
    M_flat, state_flat = M_block.reshape(-1), state_block.reshape(-1)
    if start == "mobile":
        state = np.ones(count, dtype=np.bool_)
        duration = layer(count)
    else:
        state = rng.random(count) < mean_f / (mean_f + mean_b)
        duration = np.empty(count)
        duration[state] = layer(int(state.sum()), residual=True)
        duration[~state] = rest(int(count - state.sum()), residual=True)
    grain = np.arange(count)
    nxt = np.zeros(count, dtype=np.intp)
    begin = np.zeros(count)  # when the current stay began
    m_begin = np.zeros(count)  # the mobile time by then
    while grain.size:
        end = begin + duration
        sees = np.flatnonzero(end > t[nxt])  # the stays [begin, end) that contain output times
        if sees.size:
            first = nxt[sees]
            after = np.searchsorted(t, end[sees], side="left")
            seen = after - first
            owner = np.repeat(sees, seen)
            j = np.repeat(first - np.cumsum(seen) + seen, seen) + np.arange(owner.size)
            where = grain[owner] * n_t + j
            now = state[owner]
            M_flat[where] = m_begin[owner] + np.where(now, t[j] - begin[owner], 0.0)
            state_flat[where] = now
            nxt[sees] = after
        m_begin = m_begin + np.where(state, duration, 0.0)
        going = end <= t_final  # another stay begins by max(t)
        if not going.all():
            keep = np.flatnonzero(going)
            grain, state, end, m_begin, nxt = grain[keep], state[keep], end[keep], m_begin[keep], nxt[keep]
        state = ~state
        begin = end
        duration = np.empty(grain.size)
        n_layer = int(state.sum())
        duration[state] = layer(n_layer)
        duration[~state] = rest(grain.size - n_layer)
    M[:, lo:hi] = M_block.T
    mobile[:, lo:hi] = state_block.T


def _run_resumable(loops, loop, state_size: int, budget: int, name: str) -> None:
    """Call the resumable compiled ``loop(state, budget)`` until it is done. Each call does at
    most ``budget`` events (~1 s) and returns, so that Ctrl-C (a KeyboardInterrupt raised by
    Python between calls) stops a long sample; the result does not depend on ``budget``."""
    state = np.zeros(state_size)
    state[1] = -1.0  # grain 0, before its first draw
    while True:
        status = loop(state, int(budget))
        if status == loops.OK:
            return
        if status != loops.PAUSED:
            raise RuntimeError(f"{name}: the compiled loop failed with status {status}")
