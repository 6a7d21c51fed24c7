r"""Monte Carlo of tagged grains on the tumbler, exact in time.

Three microscopic models whose densities are the continuum models of memdiff:

* :func:`two_state` -- each grain is mobile (Brownian, diffusivity D) or frozen, and
  switches mobile -> frozen at rate k and back at rate kβ: the two-species model of
  Eq. (1) (``react_diff``), whose mobile/frozen densities are c_d/c_nd.
* :func:`renewal` -- the mobile-immobile renewal model (``DESIGN.md`` §6): exponential (or any)
  flowing-layer stays alternating with bed stays drawn from a :mod:`memdiff.residence` law, whose
  mobile concentration obeys the memory-flux equation with :class:`memdiff.kernels.MobileImmobile`.
* :func:`ctrw` -- a continuous-time random walk with Mittag-Leffler waiting times and
  Gaussian jumps, whose density converges (as the time scale τ -> 0) to the
  time-fractional model Eq. (25) (``tfrac_de``).

and two Gaussian processes with :math:`\langle (x-x_0)^2\rangle = 2Kt^\alpha` on the free line and
non-Gaussian parameter :math:`\alpha_2 = 0`, anomalous truths that no memory-flux model describes
(for testing whether a fitted model is adequate):

* :func:`fbm` -- fractional Brownian motion, stationary correlated increments (Davies-Harte on
  equally spaced times, a Cholesky factor otherwise);
* :func:`sbm` -- scaled Brownian motion, Brownian motion on the clock :math:`Kt^\alpha`:
  independent increments.

The two have the same one-time density at every t (the heat kernel at :math:`\theta = Kt^\alpha`)
and differ in their two-time statistics. Both are exact in distribution at any output times.

No time step: switching and renewal times are drawn exactly, and the displacement
between two output times is one Gaussian with the summed variance. Each grain keeps
an unfolded coordinate y (free motion on the line); the reported position is

.. math::

    u = (y + L) \bmod 4L,\qquad u \leftarrow 4L - u \text{ if } u > 2L,\qquad x = u - L,

which maps free Brownian motion onto reflected Brownian motion on [-L, L] (method of
images) and a walk with symmetric jumps onto the mirror-reflecting walk, so the walls
conserve grains by construction. ``L = math.inf`` is the free line.

The loops are compiled (:mod:`memdiff._numba`; ``backend="numpy"`` runs their twins in :mod:`memdiff._loops`) and
hold nothing but the outputs, so 10^6 grains need only ``n_t * n_particles`` values. :func:`fbm` and
:func:`sbm` are NumPy, in blocks of grains: the outputs plus a bounded work array.
"""

from __future__ import annotations

import math
import numbers
import types
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .. import _backend, _validate
from ..grid import Grid

__all__ = ["ParticleSample", "ctrw", "fbm", "renewal", "sbm", "two_state"]

SPECIES = ("all", "mobile", "frozen")
EXPECTED_JUMPS = 1000  # the default tau of ctrw gives this many jumps by max(t)

# -- how much work a sample may take ------------------------------------------------
#
# The cost of a sample is its number of events: every switch (two_state) or jump (ctrw) of
# every grain, plus one per grain and output time. It is estimated before the loop starts
# (n (expected events per grain + 1 + n_t)) and refused above the limit, with the estimate
# and the faster way to the same answer; above the warning level it runs with a
# RuntimeWarning. Measured rates of the compiled loops (2-core machine, 1e7-1e8 events):
# two_state 2.6-3.0e7 events/s, ctrw 3.4-4.1e6 events/s (two uniforms, a log, two sines and
# a power per jump).

#: two_state: events per second measured, and the warning and refusal levels (~1 min, ~11 min)
TWO_STATE_RATE = 3e7
TWO_STATE_WARN_EVENTS = 2e9
TWO_STATE_MAX_EVENTS = 2e10
#: ctrw: the same (~1 min, ~10 min)
CTRW_RATE = 4e6
CTRW_WARN_EVENTS = 2.5e8
CTRW_MAX_EVENTS = 2.5e9
#: events per call of the compiled loop (~1 s): between calls Python sees Ctrl-C
TWO_STATE_CHUNK_EVENTS = 30_000_000
CTRW_CHUNK_EVENTS = 4_000_000
#: renewal (a NumPy loop, one pass per stay over the grains still running): events per second and
#: seconds per pass measured, the warning and refusal levels in seconds, and the grain x output-time
#: pairs handled per block of grains (bounds the temporaries)
RENEWAL_RATE = 1e7
RENEWAL_PASS_SECONDS = 1e-4
RENEWAL_WARN_SECONDS = 60.0
RENEWAL_MAX_SECONDS = 600.0
RENEWAL_BLOCK_PAIRS = 4_000_000
RENEWAL_STARTS = ("equilibrium", "mobile")
#: with walls, the rms displacement over one output interval may be at most this many L:
#: beyond it the folded positions carry a rounding error above ~1e-10 L
MAX_SPREAD_PER_INTERVAL = 1e6
#: fbm and sbm (NumPy, blocks of grains): values per work array of a block (32 MB), the most output
#: values a sample may hold (16 GB), the warning and refusal levels in seconds, the most distinct
#: times fbm factors by Cholesky (its covariance takes 8 n_t^2 bytes: 200 MB at 5000), and the rates
#: measured (2-core machine): Davies-Harte complex FFT values per second (n/2 rows of the embedding
#: length, two normals each), Cholesky flops per second (factor and products), sbm normals per second
GAUSSIAN_BLOCK_VALUES = 1 << 22
GAUSSIAN_MAX_VALUES = 2e9
GAUSSIAN_WARN_SECONDS = 60.0
GAUSSIAN_MAX_SECONDS = 600.0
FBM_MAX_CHOLESKY_TIMES = 5000
DAVIES_HARTE_RATE = 4e6
CHOLESKY_FLOPS = 5e9
SBM_RATE = 1e7


@dataclass(frozen=True, eq=False)
class ParticleSample:
    r"""Positions of tagged grains at the output times.

    Attributes
    ----------
    model : str
        ``"two_state"``, ``"renewal"``, ``"ctrw"``, ``"fbm"`` or ``"sbm"``.
    t : ndarray, shape (n_t,)
        Output times (non-decreasing, >= 0).
    x : ndarray, shape (n_t, n_particles)
        Positions in [-L, L] (unfolded positions on the line when L is infinite).
    x0 : ndarray, shape (n_particles,)
        Positions at t = 0.
    mobile : ndarray of bool, shape (n_t, n_particles), or None
        State at each output time (``two_state``, ``renewal``; False is frozen, in the bed); None for
        ``ctrw``, ``fbm`` and ``sbm``.
    L : float
        Half-length of the tumbler; ``math.inf`` for the free line.
    params : Mapping
        The model parameters, read-only (``D, k, beta``; ``D, k, bed, flowing, start``;
        ``alpha, D_alpha, tau, jump_std``; or ``alpha, K`` for ``fbm`` and ``sbm``).
    seed : int, numpy.random.Generator or None
        The ``seed`` passed in.

    All arrays are read-only.
    """

    model: str
    t: np.ndarray
    x: np.ndarray
    x0: np.ndarray
    mobile: np.ndarray | None
    L: float
    params: Mapping
    seed: int | np.random.Generator | None = None

    @property
    def n_particles(self) -> int:
        """Number of grains."""
        return self.x.shape[1]

    def displacement(self) -> np.ndarray:
        """``x - x0``, shape (n_t, n_particles) (folded positions: bounded by 2L)."""
        return self.x - self.x0

    def _mask(self, species: str) -> np.ndarray | None:
        if species not in SPECIES:
            raise ValueError(f"species must be one of {', '.join(map(repr, SPECIES))}, got {species!r}")
        if species == "all":
            return None
        if self.mobile is None:
            raise ValueError(f"species={species!r} needs a two-state sample; model {self.model!r} has only 'all'")
        return self.mobile if species == "mobile" else ~self.mobile

    def msd(self, species: str = "all") -> np.ndarray:
        r"""Mean squared displacement per output time, shape (n_t,):

        .. math::

            \mathrm{MSD}(t_j) = \frac{1}{|S_j|}\sum_{p\in S_j}(x_p(t_j) - x_p(0))^2,

        :math:`S_j` all grains, or those mobile (``"mobile"``) or frozen (``"frozen"``)
        at :math:`t_j` (two-state samples). NaN where :math:`S_j` is empty.
        """
        mask = self._mask(species)
        d2 = self.displacement() ** 2
        if mask is None:
            return d2.mean(axis=1)
        count = mask.sum(axis=1)
        total = np.where(mask, d2, 0.0).sum(axis=1)
        out = np.full(self.t.shape, np.nan)
        np.divide(total, count, out=out, where=count > 0)
        return out

    def moments(self, species: str = "all", *, covariance: bool = False):
        """MSD, fourth moment, non-Gaussian parameter and their standard errors per output time,
        over the grains of ``species`` at each time
        (:func:`memdiff.analysis.displacement_moments`; ``covariance=True`` adds the MSD
        covariance across times that :func:`memdiff.fit.fit_msd` takes as ``sigma``)."""
        from ..analysis import displacement_moments

        mask = self._mask(species)
        d = self.displacement()
        if mask is not None:
            d = np.where(mask, d, np.nan)
        return displacement_moments(d, covariance=covariance)

    def histogram(self, grid: Grid, species: str = "all") -> np.ndarray:
        r"""Cell values of the grain density, shape (n_t, grid.n_cells):

        .. math::

            c_{j,i} = \frac{\#\{p \in S_j : x_p(t_j) \in \text{cell } i\}}{n\,\Delta z},

        n = ``n_particles``, so :math:`\sum_i c_{j,i}\Delta z` is the fraction of all grains
        in species :math:`S_j` (1 for ``"all"``) -- the same normalisation as c_d and c_nd
        of :func:`memdiff.exact.two_species_pulse`. ``grid.L`` must equal ``L`` (finite).
        """
        if not isinstance(grid, Grid):
            raise TypeError(f"grid must be a memdiff.Grid, got {grid!r}")
        if not math.isfinite(self.L) or grid.L != self.L:
            raise ValueError(f"grid must span the sample's [-L, L] with L = {self.L!r}, got grid.L = {grid.L!r}")
        mask = self._mask(species)
        n_cells = grid.n_cells
        out = np.empty((self.t.size, n_cells))
        scale = 1.0 / (self.n_particles * grid.dz)
        for j in range(self.t.size):
            row = self.x[j] if mask is None else self.x[j][mask[j]]
            # a grain exactly on the right wall belongs to the last cell
            idx = np.minimum(((row + self.L) / grid.dz).astype(np.int64), n_cells - 1)
            out[j] = np.bincount(idx, minlength=n_cells) * scale
        return out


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
    t = _times(t)
    L = _half_length(L)
    x0 = _initial_positions(x0, n, L)
    _check_two_state_cost(n, D, k, beta, t, L)
    rng = _generator(seed)
    if mobile0 is None:
        start = rng.random(n) < beta / (1.0 + beta)
    else:
        start = _initial_states(mobile0, n)
    x = np.empty((t.size, n))
    mobile = np.empty((t.size, n), dtype=np.bool_)
    walls = math.isfinite(L)
    loops = _backend.get(backend)
    loop = lambda state, budget: loops.run_two_state(x, mobile, x0, start, t, D, k, beta, L if walls else 0.0, walls,
                                                     rng, state, budget)
    _run_resumable(loops, loop, 7, TWO_STATE_CHUNK_EVENTS, "two_state")
    params = {"D": D, "k": k, "beta": beta}
    return _sample("two_state", t, x, x0, mobile, L, params, seed)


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
    t = _times(t)
    L = _half_length(L)
    x0 = _initial_positions(x0, n, L)
    if tau is None:
        t_max = float(t.max())
        tau = t_max * (EXPECTED_JUMPS * math.gamma(1.0 + alpha)) ** (-1.0 / alpha) if t_max > 0 else 1.0
    else:
        tau = _validate.positive("tau", tau)
    sigma = math.sqrt(2.0 * D_alpha * tau**alpha)
    if not math.isfinite(sigma) or sigma == 0.0:
        raise ValueError(f"jump_std = sqrt(2 D_alpha tau^alpha) = {sigma!r} is not a positive double for D_alpha={D_alpha!r}, "
                         f"tau={tau!r}, alpha={alpha!r}; choose D_alpha and tau with 2 D_alpha tau^alpha in [1e-300, 1e300]")
    _check_ctrw_cost(n, alpha, D_alpha, tau, t, L)
    rng = _generator(seed)
    x = np.empty((t.size, n))
    walls = math.isfinite(L)
    loops = _backend.get(backend)
    loop = lambda state, budget: loops.run_ctrw(x, x0, t, alpha, tau, sigma, L if walls else 0.0, walls, rng,
                                                state, budget)
    _run_resumable(loops, loop, 5, CTRW_CHUNK_EVENTS, "ctrw")
    params = {"alpha": alpha, "D_alpha": D_alpha, "tau": tau, "jump_std": sigma}
    return _sample("ctrw", t, x, x0, None, L, params, seed)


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
    t = _times(t)
    L = _half_length(L)
    x0 = _initial_positions(x0, n, L)
    mean_b = float(bed.mean)
    if start not in RENEWAL_STARTS:
        raise ValueError(f"start must be one of {', '.join(map(repr, RENEWAL_STARTS))}, got {start!r}")
    if start == "equilibrium" and not math.isfinite(mean_b):
        raise ValueError(f"start='equilibrium' needs a bed law of finite mean, got {bed!r} with mean {mean_b!r}: it has "
                         "no equilibrium (the grains age); use start='mobile'")
    _check_renewal_cost(n, D, mean_f, mean_b, t, L)
    rng = _generator(seed)

    def layer(count, residual=False):
        if flowing is None:
            return rng.standard_exponential(count) * mean_f  # memoryless: the residual stay is Exp(k) again
        return np.asarray(flowing.sample_residual(count, rng) if residual else flowing.sample(count, rng), dtype=float)

    def rest(count, residual=False):
        return np.asarray(bed.sample_residual(count, rng) if residual else bed.sample(count, rng), dtype=float)

    x = np.empty((t.size, n))
    mobile = np.empty((t.size, n), dtype=np.bool_)
    block = max(1, RENEWAL_BLOCK_PAIRS // t.size)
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
            x[j], y = _fold(y, L)
        else:
            x[j] = y
    params = {"D": D, "k": k, "bed": bed, "flowing": flowing, "start": start}
    return _sample("renewal", t, x, x0, mobile, L, params, seed)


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


def fbm(n_particles, *, alpha, K, t, L=1.0, x0=0.0, seed=None) -> ParticleSample:
    r"""Fractional Brownian motion: Gaussian, anomalous, and without memory flux.

    The unfolded coordinate is :math:`y(t) = x_0 + B(t)`, B the centred Gaussian process with

    .. math::

        \operatorname{Cov}(B(t), B(s)) = K\,(t^\alpha + s^\alpha - |t-s|^\alpha),\qquad
        \langle (y-x_0)^2\rangle = 2Kt^\alpha,

    Hurst exponent :math:`H = \alpha/2`: stationary increments (fractional Gaussian noise), of
    lag-1 correlation :math:`2^{\alpha-1} - 1` (negative below α = 1, positive above), and
    :math:`\alpha_2 = 0` at every t. α = 1 is Brownian motion with diffusivity K. Its one-time
    density is the heat kernel at the clock :math:`\theta = Kt^\alpha`, the same as
    :func:`sbm`'s; the two processes differ in their increments.

    Parameters
    ----------
    n_particles : int
        Number of grains (>= 1).
    alpha : float
        MSD exponent, in (0, 2).
    K : float
        Generalised diffusivity (> 0), :math:`\langle (y-x_0)^2\rangle = 2Kt^\alpha`.
    t : float or 1-D array_like
        Output times, non-decreasing (repeats allowed), >= 0.
    L, x0, seed
        As in :func:`two_state`.

    Returns
    -------
    ParticleSample
        ``model="fbm"``, ``mobile=None``, ``params`` holds ``alpha, K``.

    Raises
    ------
    ValueError
        For an argument out of its range; for more than :data:`FBM_MAX_CHOLESKY_TIMES` distinct
        positive times that are not equally spaced; for a sample estimated above
        :data:`GAUSSIAN_MAX_SECONDS` or :data:`GAUSSIAN_MAX_VALUES` output values; for
        :math:`2K\max(t)^\alpha` beyond doubles or, with walls, an rms displacement above
        :data:`MAX_SPREAD_PER_INTERVAL` L (as in :func:`two_state`).
    RuntimeError
        If the circulant embedding has a negative eigenvalue beyond rounding (a defect).

    Notes
    -----
    Exact in distribution (to rounding), by one of two methods chosen from the distinct
    positive times :math:`u_1 < \dots < u_N` in ``t``:

    * **Equally spaced**, :math:`u_j = jh` to within :math:`10^{-9}h` (t = 0 present or not):
      Davies & Harte (1987) circulant embedding. The increments are fractional Gaussian noise
      of autocovariance :math:`2Kh^\alpha\gamma(k)`,
      :math:`\gamma(k) = \tfrac12(|k+1|^\alpha - 2|k|^\alpha + |k-1|^\alpha)` (by a binomial
      series, free of cancellation). The circulant of size :math:`M = 2N'`
      (:math:`N' \ge N`, 5-smooth for a fast FFT) with first row
      :math:`\gamma(0), \dots, \gamma(N'), \gamma(N'-1), \dots, \gamma(1)` has eigenvalues
      :math:`\lambda = \mathrm{FFT}(\gamma)`, nonnegative for every H in (0, 1), a known property
      of fGn (Craigmile 2003; Perrin et al. 2002); a negative one beyond rounding raises
      RuntimeError. Then
      :math:`\mathrm{FFT}(\sqrt{\lambda/M}\,(\xi + i\eta))` carries two independent noises of
      length M in its real and imaginary parts; the first N of each, summed, are two grains.
      Cost :math:`O(nN\log N)`.
    * **Any other times** (at most :data:`FBM_MAX_CHOLESKY_TIMES`): :math:`B(u) = F\xi`,
      F the pivoted Cholesky factor (LAPACK ``dpstrf``) of the covariance at the distinct
      times, which also factors a covariance singular in double precision (times very close,
      or α near 2). Cost :math:`N^3/3 + 2nN^2` flops; memory :math:`8N^2` bytes.

    Grains are drawn in blocks, so the work arrays stay below a few
    :data:`GAUSSIAN_BLOCK_VALUES` values besides the output (a block is at least one FFT row,
    two grains: about :math:`40N'` bytes for very many times). With walls the reported position
    is the fold of y (module docstring): a reflected process whose one-time density is the
    Neumann heat kernel on [-L, L] at :math:`\theta = Kt^\alpha` (the fold of
    :math:`N(x_0, 2\theta)` is the image sum). Only this one-time law is claimed with walls:
    the folded path is not the solution of a reflection (Skorokhod) problem for fBm.
    """
    n = _validate.positive_int("n_particles", n_particles)
    alpha = _validate.in_interval("alpha", alpha, 0.0, 2.0)
    K = _validate.positive("K", K)
    t = _times(t)
    L = _half_length(L)
    x0 = _initial_positions(x0, n, L)
    u, col = _distinct_positive(t)
    theta = _clock("fbm", K, alpha, u, L)
    step = _grid_step(u)
    if u.size and step is None and u.size > FBM_MAX_CHOLESKY_TIMES:
        raise ValueError(f"fbm: t has {u.size} distinct positive times that are not equally spaced; the Cholesky factor "
                         f"of their covariance takes O(n_t^3) work and 8 n_t^2 bytes, and is limited to "
                         f"{FBM_MAX_CHOLESKY_TIMES} times. Use equally spaced times t_j = j h (Davies-Harte, any number "
                         "of them), or fewer times")
    size = 2 * _fast_length(u.size) if step is not None else 0
    if not u.size:
        seconds, work = 0.0, "no positive times"
    elif step is not None:
        seconds = 0.5 * n * size / DAVIES_HARTE_RATE
        work = (f"Davies-Harte embedding of size {size}: about {0.5 * n * size:.3g} complex values ({n} grains / 2 x "
                f"{size}) at the measured {DAVIES_HARTE_RATE:.0e}/s")
    else:
        flops = u.size**3 / 3.0 + 2.0 * n * u.size**2
        seconds = flops / CHOLESKY_FLOPS
        work = (f"Cholesky factor of {u.size} times: about {flops:.3g} flops ({u.size}^3/3 + 2 x {n} grains x "
                f"{u.size}^2) at the measured {CHOLESKY_FLOPS:.0e} flops/s")
    faster = ("Use fewer grains or fewer output times" if step is not None or not u.size else
              "Use fewer grains, fewer output times, or equally spaced times (Davies-Harte: O(n_t log n_t) per grain)")
    _check_gaussian_cost("fbm", n, t.size, seconds, work, faster)
    rng = _generator(seed)
    x = np.empty((t.size, n))
    if not u.size:
        x[:] = x0
    elif step is not None:
        _fbm_davies_harte(x, col, x0, L, alpha, theta, u.size, size, rng)
    else:
        _fbm_cholesky(x, col, x0, L, alpha, theta, u, rng)
    return _sample("fbm", t, x, x0, None, L, {"alpha": alpha, "K": K}, seed)


def sbm(n_particles, *, alpha, K, t, L=1.0, x0=0.0, seed=None) -> ParticleSample:
    r"""Scaled Brownian motion: Brownian motion on the clock :math:`\theta(t) = Kt^\alpha`.

    The unfolded coordinate is :math:`y(t) = x_0 + W(2Kt^\alpha)`, W a standard Wiener process:
    diffusivity :math:`D(t) = \alpha K t^{\alpha-1}` and

    .. math::

        \operatorname{Cov}(y(t), y(s)) = 2K\min(t, s)^\alpha,\qquad
        \langle (y-x_0)^2\rangle = 2Kt^\alpha,

    independent (non-stationary) increments, :math:`\alpha_2 = 0`. α = 1 is Brownian motion
    with diffusivity K. It has the one-time density of :func:`fbm` with the same α, K.

    Parameters
    ----------
    n_particles : int
        Number of grains (>= 1).
    alpha : float
        MSD exponent, in (0, 2).
    K : float
        Generalised diffusivity (> 0).
    t : float or 1-D array_like
        Output times, non-decreasing (repeats allowed), >= 0.
    L, x0, seed
        As in :func:`two_state`.

    Returns
    -------
    ParticleSample
        ``model="sbm"``, ``mobile=None``, ``params`` holds ``alpha, K``.

    Notes
    -----
    Exact at any times: between the distinct positive times :math:`u_{j-1} < u_j`
    (:math:`u_0 = 0`), :math:`y \mathrel{+}= \sqrt{2K(u_j^\alpha - u_{j-1}^\alpha)}\,\xi_j`, the
    clock step taken as :math:`u_{j-1}^\alpha\operatorname{expm1}(\alpha\operatorname{log1p}(
    (u_j - u_{j-1})/u_{j-1}))` (no cancellation for close times). Walls by the fold, as in
    :func:`fbm`: here y is a time-changed Brownian motion, so the folded process is exactly
    reflected Brownian motion on the same clock. Cost :math:`n N` normals.
    """
    n = _validate.positive_int("n_particles", n_particles)
    alpha = _validate.in_interval("alpha", alpha, 0.0, 2.0)
    K = _validate.positive("K", K)
    t = _times(t)
    L = _half_length(L)
    x0 = _initial_positions(x0, n, L)
    u, col = _distinct_positive(t)
    theta = _clock("sbm", K, alpha, u, L)
    seconds = n * u.size / SBM_RATE
    work = f"about {n * u.size:.3g} normals ({n} grains x {u.size} times) at the measured {SBM_RATE:.0e}/s"
    _check_gaussian_cost("sbm", n, t.size, seconds, work, "Use fewer grains or fewer output times")
    rng = _generator(seed)
    x = np.empty((t.size, n))
    if not u.size:
        x[:] = x0
        return _sample("sbm", t, x, x0, None, L, {"alpha": alpha, "K": K}, seed)
    v = u / u[-1]  # the clock in units of theta = K max(t)^alpha
    previous = np.concatenate([[0.0], v[:-1]])
    clock_step = np.empty(v.size)
    clock_step[0] = v[0] ** alpha
    clock_step[1:] = previous[1:] ** alpha * np.expm1(alpha * np.log1p((v[1:] - previous[1:]) / previous[1:]))
    std = np.sqrt(2.0 * theta * clock_step)[:, None]
    block = max(1, GAUSSIAN_BLOCK_VALUES // u.size)
    for lo in range(0, n, block):
        m = min(block, n - lo)
        walk = rng.standard_normal((u.size, m))
        walk *= std
        np.cumsum(walk, axis=0, out=walk)
        _place(x, lo, walk, col, x0, L)
    return _sample("sbm", t, x, x0, None, L, {"alpha": alpha, "K": K}, seed)


def _fbm_davies_harte(x, col, x0, L, alpha, theta, N, size, rng) -> None:
    """Fill ``x`` with fBm at the times ``j h`` (j = 1..N, h = max(t)/N), 2 grains per FFT row."""
    lam = _davies_harte_eigenvalues(alpha, size // 2)
    # fGn of the grid step h = u_N / N has variance 2 K h^alpha = 2 theta N^-alpha
    amplitude = np.sqrt(lam / size) * math.sqrt(2.0 * theta * float(N) ** -alpha)
    rows = max(1, GAUSSIAN_BLOCK_VALUES // (2 * size))
    n = x.shape[1]
    for lo in range(0, n, 2 * rows):
        m = min(2 * rows, n - lo)
        r = (m + 1) // 2
        noise = rng.standard_normal((r, 2 * size)).view(np.complex128)  # independent real and imaginary parts
        noise *= amplitude
        spectrum = np.fft.fft(noise, axis=1)
        del noise
        paths = np.empty((N, 2 * r))
        paths[:, 0::2] = spectrum.real[:, :N].T
        paths[:, 1::2] = spectrum.imag[:, :N].T
        del spectrum
        np.cumsum(paths, axis=0, out=paths)
        _place(x, lo, paths[:, :m], col, x0, L)


def _fbm_cholesky(x, col, x0, L, alpha, theta, u, rng) -> None:
    """Fill ``x`` with fBm at the distinct positive times ``u`` by a pivoted Cholesky factor."""
    from scipy.linalg import lapack

    v = u / u[-1]  # covariance in units of theta = K max(t)^alpha: entries in [0, 2]
    power = v**alpha
    cov = power[:, None] + power[None, :] - np.abs(v[:, None] - v[None, :]) ** alpha
    factor, piv, rank, info = lapack.dpstrf(cov, lower=1, overwrite_a=1, tol=-1.0)
    if info < 0:
        raise RuntimeError(f"fbm: LAPACK dpstrf failed with info = {info}")
    del cov
    for j in range(1, u.size):  # dpstrf leaves the upper triangle as it was
        factor[:j, j] = 0.0
    factor = factor[:, :rank]
    order = piv - 1  # row i of the factor belongs to time u[order[i]]
    scale = math.sqrt(theta)
    block = max(1, GAUSSIAN_BLOCK_VALUES // u.size)
    n = x.shape[1]
    for lo in range(0, n, block):
        m = min(block, n - lo)
        paths = np.empty((u.size, m))
        paths[order] = factor @ rng.standard_normal((rank, m))
        paths *= scale
        _place(x, lo, paths, col, x0, L)


def _fgn_autocovariance(alpha: float, k: np.ndarray) -> np.ndarray:
    r"""Autocovariance of unit-variance fractional Gaussian noise at integer lags k >= 0,

    .. math::

        \gamma(k) = \tfrac12(|k+1|^\alpha - 2|k|^\alpha + |k-1|^\alpha),\qquad
        \gamma(1) = 2^{\alpha-1} - 1,\qquad
        \gamma(k) = k^\alpha\sum_{m\ge1}\binom{\alpha}{2m}k^{-2m}\quad(k \ge 2),

    free of the cancellation that costs the direct sum up to :math:`\varepsilon k^2` of its
    value: γ(1) by ``expm1``, and the binomial series, whose terms all have one sign (α in
    (0, 2)) and fall by more than k² each, summed to 30 terms (below 4^-29 of the first)."""
    k = np.asarray(k, dtype=float)
    out = np.empty(k.shape)
    out[k == 0] = 1.0
    out[k == 1] = math.expm1((alpha - 1.0) * math.log(2.0))
    far = k >= 2
    kf = k[far]
    inv2 = kf**-2.0
    coeff = alpha * (alpha - 1.0) / 2.0  # binom(alpha, 2)
    power = inv2.copy()
    total = coeff * power
    for m in range(1, 30):
        coeff *= (alpha - 2.0 * m) * (alpha - 2.0 * m - 1.0) / ((2.0 * m + 1.0) * (2.0 * m + 2.0))
        power *= inv2
        total += coeff * power
    out[far] = kf**alpha * total
    return out


def _davies_harte_eigenvalues(alpha: float, N: int) -> np.ndarray:
    """Eigenvalues of the circulant embedding of size 2N of fractional Gaussian noise (unit
    variance): the FFT of its first row; RuntimeError if one is negative beyond rounding
    (1e-9 of the row's absolute sum), the rounding ones set to 0."""
    gamma = _fgn_autocovariance(alpha, np.arange(N + 1))
    row = np.concatenate([gamma, gamma[-2:0:-1]])
    lam = np.fft.fft(row).real
    tol = 1e-9 * float(np.abs(row).sum())
    if lam.min() < -tol:
        raise RuntimeError(f"fbm: the circulant embedding of size {row.size} for alpha = {alpha!r} has the eigenvalue "
                           f"{lam.min():.3g} < -{tol:.3g}; it is nonnegative definite in exact arithmetic for every "
                           "alpha in (0, 2), so this is a defect, not a limit: please report it")
    return np.maximum(lam, 0.0)


def _fast_length(n: int) -> int:
    """The smallest 5-smooth integer (2^a 3^b 5^c) >= n, a length the FFT takes fast."""
    best = 1 << max(0, (n - 1).bit_length())
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            p = p35 << max(0, (-(-n // p35) - 1).bit_length())  # the power of 2 that lifts p35 to >= n
            best = min(best, p)
            p35 *= 3
        p5 *= 5
    return best


def _distinct_positive(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct positive times u (increasing) and, per entry of t, its index in u (-1 for t = 0)."""
    u, col = np.unique(t, return_inverse=True)
    col = col.reshape(-1)
    if u[0] == 0.0:
        return u[1:], col - 1
    return u, col


def _grid_step(u: np.ndarray) -> float | None:
    """h if ``u_j = j h`` (j = 1..N) to within 1e-9 h (and rounding of u_j), else None."""
    if not u.size:
        return None
    h = float(u[-1]) / u.size
    grid = h * np.arange(1, u.size + 1)
    return h if np.all(np.abs(u - grid) <= 1e-9 * h + 64.0 * np.finfo(float).eps * u) else None


def _clock(name: str, K: float, alpha: float, u: np.ndarray, L: float) -> float:
    """theta = K max(t)^alpha, checked: 2 theta a finite double, and with walls its rms sqrt(2 theta) <= 1e6 L."""
    if not u.size:
        return 0.0
    t_max = float(u[-1])
    with np.errstate(over="ignore"):
        theta = float(K * np.power(t_max, alpha))
    if not math.isfinite(2.0 * theta):
        raise ValueError(f"{name}: 2 K max(t)^alpha = 2 x {K!r} x {t_max!r}^{alpha!r} overflows a double; choose K and t "
                         "with 2 K max(t)^alpha below 1e300")
    spread = math.sqrt(2.0 * theta)
    if math.isfinite(L) and not spread <= MAX_SPREAD_PER_INTERVAL * L:
        raise ValueError(f"{name}: the rms displacement by max(t) = {t_max:g} is sqrt(2 K max(t)^alpha) = {spread:.3g}, "
                         f"more than {MAX_SPREAD_PER_INTERVAL:g} L (L = {L:g}): every grain is spread uniformly over "
                         "[-L, L] long before, and its folded position would carry a rounding error above 1e-10 L. "
                         "Use earlier output times or a smaller K")
    return theta


def _place(x, lo, paths, col, x0, L) -> None:
    """``x[:, lo:lo+m]`` = the fold of x0 + paths at each output time (paths: (N, m) displacements at
    the distinct positive times; ``col`` the row of each output time in it, -1 for t = 0)."""
    m = paths.shape[1]
    start = x0[lo:lo + m]
    positive = col >= 0
    y = np.empty((col.size, m))
    y[positive] = paths[col[positive]]
    y[positive] += start
    y[~positive] = start
    x[:, lo:lo + m] = _fold(y, L)[0] if math.isfinite(L) else y


# -- argument checks ----------------------------------------------------------------


def _times(t) -> np.ndarray:
    return np.atleast_1d(_validate.nonnegative_times("t", t, increasing="weakly")).copy()


def _half_length(L) -> float:
    if isinstance(L, numbers.Real) and not isinstance(L, bool) and L == math.inf:
        return math.inf
    return _validate.positive("L", L)


def _initial_positions(x0, n: int, L: float) -> np.ndarray:
    x0 = _validate.real_array("x0", x0, ndim=(0, 1))
    if x0.ndim == 1 and x0.shape != (n,):
        raise ValueError(f"x0 must be a scalar or have shape ({n},), got shape {x0.shape}")
    if np.any(np.abs(x0) > L):
        bad = float(x0[np.abs(x0) > L].ravel()[0]) if x0.ndim else float(x0)
        raise ValueError(f"x0 must lie in [-L, L] = [{-L:g}, {L:g}], got {bad!r} in it")
    return np.array(np.broadcast_to(x0, (n,)), dtype=float)


def _initial_states(mobile0, n: int) -> np.ndarray:
    arr = np.asarray(mobile0)
    if arr.dtype != np.bool_:
        raise TypeError(f"mobile0 must be None, a bool or a bool array, got dtype {arr.dtype}")
    if arr.ndim not in (0, 1) or (arr.ndim == 1 and arr.shape != (n,)):
        raise ValueError(f"mobile0 must be a bool or have shape ({n},), got shape {arr.shape}")
    return np.array(np.broadcast_to(arr, (n,)))


def _generator(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        return np.random.default_rng()
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise TypeError(f"seed must be None, an integer >= 0 or a numpy.random.Generator, got {seed!r}")
    if seed < 0:
        raise ValueError(f"seed must be None, an integer >= 0 or a numpy.random.Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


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


def _seconds(events: float, rate: float) -> str:
    s = events / rate
    return f"{s:.2g} s" if s < 120 else (f"{s / 60:.2g} min" if s < 7200 else f"{s / 3600:.2g} h")


def _check_cost(name, events, per_grain, n, n_t, rate, warn_at, max_at, faster):
    """Refuse (ValueError) above ``max_at`` events, warn (RuntimeWarning) above ``warn_at``."""
    what = (f"{name}: about {events:.3g} events ({n} grains x ({per_grain:.3g} expected {'switches' if name == 'two_state' else 'jumps'} "
            f"+ {n_t} output times)), ~{_seconds(events, rate)} at the measured {rate:.0e} events/s")
    if not events <= max_at:
        raise ValueError(f"{what}; the limit is {max_at:.3g} events. {faster}")
    if events > warn_at:
        warnings.warn(f"{what}. {faster}", RuntimeWarning, stacklevel=4)  # the caller of two_state/ctrw


def _check_spread(name, spread, gap, L):
    if math.isfinite(L) and not spread <= MAX_SPREAD_PER_INTERVAL * L:
        raise ValueError(f"{name}: the rms displacement over the longest output interval ({gap:g}) is {spread:.3g}, more "
                         f"than {MAX_SPREAD_PER_INTERVAL:g} L (L = {L:g}): every grain is spread uniformly over [-L, L] "
                         "long before, and its folded position would carry a rounding error above 1e-10 L. Use output "
                         "times closer together or a smaller diffusivity")


def _longest_gap(t: np.ndarray) -> float:
    return float(np.max(np.diff(np.concatenate([[0.0], t]))))


def _check_two_state_cost(n, D, k, beta, t, L) -> None:
    """Expected switches per grain by max(t): the stationary switching rate 2kβ/(1+β) (two per
    cycle of mean length 1/k + 1/(kβ)) times max(t), plus at most one from the start."""
    t_max = float(t.max())
    p = beta / (1.0 + beta)
    per_grain = 2.0 * k * p * t_max + 1.0
    events = n * (per_grain + t.size)
    D_F = D * p
    if per_grain > t.size and k * t_max > 1e3:
        faster = (f"With k max(t) = {k * t_max:.3g} the grains are deep in the exchange limit: all of them spread as "
                  f"Fickian grains with D_F = D beta/(1+beta) = {D_F:.6g} (exactly, at every t: analysis.msd_two_state), and "
                  f"the field is memdiff.solve(kernels.Jeffreys(D, k, beta), ...) or, for k max(t) >> 1, "
                  f"kernels.Fickian({D_F:.6g}); or use fewer grains or a smaller k")
    elif per_grain > t.size:
        faster = "Use fewer grains or a smaller k"
    else:
        faster = "Use fewer grains or fewer output times"
    _check_cost("two_state", events, per_grain, n, t.size, TWO_STATE_RATE, TWO_STATE_WARN_EVENTS, TWO_STATE_MAX_EVENTS,
                faster)
    gap = _longest_gap(t)
    _check_spread("two_state", math.sqrt(2.0 * D * gap), gap, L)


def _check_ctrw_cost(n, alpha, D_alpha, tau, t, L) -> None:
    """Expected jumps per grain by max(t): E N(t) = (t/tau)^alpha/Gamma(1+alpha) exactly (renewal at 0)."""
    t_max = float(t.max())
    with np.errstate(over="ignore"):
        per_grain = (float(np.exp(alpha * (math.log(t_max) - math.log(tau)))) if t_max > 0 else 0.0) / math.gamma(1.0 + alpha)
    events = n * (per_grain + 1.0 + t.size)
    default = t_max * (EXPECTED_JUMPS * math.gamma(1.0 + alpha)) ** (-1.0 / alpha) if t_max > 0 else 1.0
    if per_grain > t.size:
        faster = (f"A coarser tau gives the same MSD exactly at every t, and the same fractional density as tau -> 0: "
                  f"tau=None chooses {EXPECTED_JUMPS} jumps by max(t) (tau = {default:.3g}); or use fewer grains")
    else:
        faster = "Use fewer grains or fewer output times"
    _check_cost("ctrw", events, per_grain, n, t.size, CTRW_RATE, CTRW_WARN_EVENTS, CTRW_MAX_EVENTS, faster)
    gap = _longest_gap(t)
    with np.errstate(over="ignore"):
        spread = math.sqrt(2.0 * D_alpha * float(np.power(gap, alpha)) / math.gamma(1.0 + alpha))
    _check_spread("ctrw", spread, gap, L)


def _check_renewal_cost(n, D, mean_f, mean_b, t, L) -> None:
    """Expected stays per grain by max(t): two per cycle of mean length τ̄_f + τ̄_b, plus the two
    it starts in; with an infinite-mean bed at most two per flowing stay, 2 (1 + max(t)/τ̄_f).
    The NumPy loop makes one pass per stay over the grains still running, so the time is
    ``events / RENEWAL_RATE`` plus ``RENEWAL_PASS_SECONDS`` per pass (the longest grain's stays)."""
    t_max = float(t.max())
    cycle = mean_f + mean_b
    per_grain = 2.0 + 2.0 * t_max / (cycle if math.isfinite(cycle) else mean_f)
    events = n * (per_grain + t.size)
    blocks = math.ceil(n / max(1, RENEWAL_BLOCK_PAIRS // t.size))
    passes = blocks * (per_grain + 6.0 * math.sqrt(per_grain) + 1.0)
    seconds = events / RENEWAL_RATE + passes * RENEWAL_PASS_SECONDS
    bound = "at most " if not math.isfinite(cycle) else ""
    what = (f"renewal: about {events:.3g} events ({n} grains x ({bound}{per_grain:.3g} expected stays + {t.size} output "
            f"times)) in {passes:.3g} NumPy passes, ~{_seconds(seconds, 1.0)} at the measured {RENEWAL_RATE:.0e} events/s "
            f"and {RENEWAL_PASS_SECONDS:.0e} s per pass")
    if per_grain > t.size and math.isfinite(cycle) and t_max > 1e3 * cycle:
        D_F = D * mean_f / cycle
        faster = (f"With max(t) = {t_max / cycle:.3g} mean cycles the grains are deep in the exchange limit: all of them "
                  f"spread as Fickian grains with D_F = D tau_f/(tau_f + tau_b) = {D_F:.6g}, and the per-mode answer is "
                  "memdiff.exact.renewal_modes; or use fewer grains or longer stays")
    elif per_grain > t.size:
        faster = "Use fewer grains or longer stays; memdiff.exact.renewal_modes gives the per-mode answer"
    else:
        faster = "Use fewer grains or fewer output times"
    if not seconds <= RENEWAL_MAX_SECONDS:
        raise ValueError(f"{what}; the limit is {_seconds(RENEWAL_MAX_SECONDS, 1.0)}. {faster}")
    if seconds > RENEWAL_WARN_SECONDS:
        warnings.warn(f"{what}. {faster}", RuntimeWarning, stacklevel=3)  # the caller of renewal
    gap = _longest_gap(t)
    _check_spread("renewal", math.sqrt(2.0 * D * gap), gap, L)


def _check_gaussian_cost(name, n, n_t, seconds, work, faster) -> None:
    """Refuse (ValueError) an output above GAUSSIAN_MAX_VALUES values or a run estimated above
    GAUSSIAN_MAX_SECONDS; warn (RuntimeWarning) above GAUSSIAN_WARN_SECONDS."""
    values = n * n_t
    if values > GAUSSIAN_MAX_VALUES:
        raise ValueError(f"{name}: the positions would be n_particles x n_t = {n} x {n_t} = {values:.3g} values "
                         f"({8e-9 * values:.3g} GB); the limit is {GAUSSIAN_MAX_VALUES:.3g} values. Use fewer grains or "
                         "fewer output times")
    what = f"{name}: {work}, ~{_seconds(seconds, 1.0)}"
    if not seconds <= GAUSSIAN_MAX_SECONDS:
        raise ValueError(f"{what}; the limit is {_seconds(GAUSSIAN_MAX_SECONDS, 1.0)}. {faster}")
    if seconds > GAUSSIAN_WARN_SECONDS:
        warnings.warn(f"{what}. {faster}", RuntimeWarning, stacklevel=3)  # the caller of fbm/sbm


def _fold(y: np.ndarray, L: float) -> tuple[np.ndarray, np.ndarray]:
    """The fold of the compiled loops for an array: the positions in [-L, L], and y reduced modulo
    4L into [-L, 3L) for the next step. A y already in [-L, 3L) is kept bit for bit, so a grain
    that stays in the bed keeps its position exactly."""
    reduced = np.where((-L <= y) & (y < 3.0 * L), y, np.mod(y + L, 4.0 * L) - L)
    return np.where(reduced > L, 2.0 * L - reduced, reduced), reduced


def _sample(model, t, x, x0, mobile, L, params, seed) -> ParticleSample:
    for a in (t, x, x0, mobile):
        if a is not None:
            a.setflags(write=False)
    return ParticleSample(model=model, t=t, x=x, x0=x0, mobile=mobile, L=L,
                          params=types.MappingProxyType(params), seed=seed)
