"""The two Gaussian grain models of :mod:`memdiff.particles`, anomalous truths that no
memory-flux model describes: :func:`fbm` (Davies-Harte on equally spaced times, a pivoted Cholesky
factor otherwise) and :func:`sbm`, exact in distribution, in NumPy blocks of grains."""

from __future__ import annotations

import math

import numpy as np

from .. import _validate
from . import _costs
from ._common import fold, generator, half_length, initial_positions, make_sample, output_times
from .sample import ParticleSample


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
    is the fold of y (the package docstring): a reflected process whose one-time density is the
    Neumann heat kernel on [-L, L] at :math:`\theta = Kt^\alpha` (the fold of
    :math:`N(x_0, 2\theta)` is the image sum). Only this one-time law is claimed with walls:
    the folded path is not the solution of a reflection (Skorokhod) problem for fBm.
    """
    n = _validate.positive_int("n_particles", n_particles)
    alpha = _validate.in_interval("alpha", alpha, 0.0, 2.0)
    K = _validate.positive("K", K)
    t = output_times(t)
    L = half_length(L)
    x0 = initial_positions(x0, n, L)
    u, col = _distinct_positive(t)
    theta = _clock("fbm", K, alpha, u, L)
    step = _grid_step(u)
    if u.size and step is None and u.size > _costs.FBM_MAX_CHOLESKY_TIMES:
        raise ValueError(f"fbm: t has {u.size} distinct positive times that are not equally spaced; the Cholesky factor "
                         f"of their covariance takes O(n_t^3) work and 8 n_t^2 bytes, and is limited to "
                         f"{_costs.FBM_MAX_CHOLESKY_TIMES} times. Use equally spaced times t_j = j h (Davies-Harte, any number "
                         "of them), or fewer times")
    size = 2 * _fast_length(u.size) if step is not None else 0
    if not u.size:
        seconds, work = 0.0, "no positive times"
    elif step is not None:
        seconds = 0.5 * n * size / _costs.DAVIES_HARTE_RATE
        work = (f"Davies-Harte embedding of size {size}: about {0.5 * n * size:.3g} complex values ({n} grains / 2 x "
                f"{size}) at the measured {_costs.DAVIES_HARTE_RATE:.0e}/s")
    else:
        flops = u.size**3 / 3.0 + 2.0 * n * u.size**2
        seconds = flops / _costs.CHOLESKY_FLOPS
        work = (f"Cholesky factor of {u.size} times: about {flops:.3g} flops ({u.size}^3/3 + 2 x {n} grains x "
                f"{u.size}^2) at the measured {_costs.CHOLESKY_FLOPS:.0e} flops/s")
    faster = ("Use fewer grains or fewer output times" if step is not None or not u.size else
              "Use fewer grains, fewer output times, or equally spaced times (Davies-Harte: O(n_t log n_t) per grain)")
    _costs.check_gaussian_cost("fbm", n, t.size, seconds, work, faster)
    rng = generator(seed)
    x = np.empty((t.size, n))
    if not u.size:
        x[:] = x0
    elif step is not None:
        _fbm_davies_harte(x, col, x0, L, alpha, theta, u.size, size, rng)
    else:
        _fbm_cholesky(x, col, x0, L, alpha, theta, u, rng)
    return make_sample("fbm", t, x, x0, None, L, {"alpha": alpha, "K": K}, seed)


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
    t = output_times(t)
    L = half_length(L)
    x0 = initial_positions(x0, n, L)
    u, col = _distinct_positive(t)
    theta = _clock("sbm", K, alpha, u, L)
    seconds = n * u.size / _costs.SBM_RATE
    work = f"about {n * u.size:.3g} normals ({n} grains x {u.size} times) at the measured {_costs.SBM_RATE:.0e}/s"
    _costs.check_gaussian_cost("sbm", n, t.size, seconds, work, "Use fewer grains or fewer output times")
    rng = generator(seed)
    x = np.empty((t.size, n))
    if not u.size:
        x[:] = x0
        return make_sample("sbm", t, x, x0, None, L, {"alpha": alpha, "K": K}, seed)
    v = u / u[-1]  # the clock in units of theta = K max(t)^alpha
    previous = np.concatenate([[0.0], v[:-1]])
    clock_step = np.empty(v.size)
    clock_step[0] = v[0] ** alpha
    clock_step[1:] = previous[1:] ** alpha * np.expm1(alpha * np.log1p((v[1:] - previous[1:]) / previous[1:]))
    std = np.sqrt(2.0 * theta * clock_step)[:, None]
    block = max(1, _costs.GAUSSIAN_BLOCK_VALUES // u.size)
    for lo in range(0, n, block):
        m = min(block, n - lo)
        walk = rng.standard_normal((u.size, m))
        walk *= std
        np.cumsum(walk, axis=0, out=walk)
        _place(x, lo, walk, col, x0, L)
    return make_sample("sbm", t, x, x0, None, L, {"alpha": alpha, "K": K}, seed)


def _fbm_davies_harte(x, col, x0, L, alpha, theta, N, size, rng) -> None:
    """Fill ``x`` with fBm at the times ``j h`` (j = 1..N, h = max(t)/N), 2 grains per FFT row."""
    lam = _davies_harte_eigenvalues(alpha, size // 2)
    # fGn of the grid step h = u_N / N has variance 2 K h^alpha = 2 theta N^-alpha
    amplitude = np.sqrt(lam / size) * math.sqrt(2.0 * theta * float(N) ** -alpha)
    rows = max(1, _costs.GAUSSIAN_BLOCK_VALUES // (2 * size))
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
    block = max(1, _costs.GAUSSIAN_BLOCK_VALUES // u.size)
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
    if math.isfinite(L) and not spread <= _costs.MAX_SPREAD_PER_INTERVAL * L:
        raise ValueError(f"{name}: the rms displacement by max(t) = {t_max:g} is sqrt(2 K max(t)^alpha) = {spread:.3g}, "
                         f"more than {_costs.MAX_SPREAD_PER_INTERVAL:g} L (L = {L:g}): every grain is spread uniformly over "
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
    x[:, lo:lo + m] = fold(y, L)[0] if math.isfinite(L) else y
