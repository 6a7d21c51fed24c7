r"""Numerical inverse Laplace transforms in double precision, vectorised over times and columns.

Both methods approximate the Bromwich integral

.. math:: f(t) = \frac{1}{2\pi i}\int_{\gamma - i\infty}^{\gamma + i\infty} e^{st} F(s)\,ds

by a trapezoidal rule, for a whole group of times at once: ``F`` is evaluated at the nodes of
a group once, for every column of its output (one column per mode μ, say), and the values at
all the group's times are a matrix product.

:func:`contour_inverse`
    The hyperbolic contour of Weideman & Trefethen (2007), optimised for a group of times
    :math:`t \in [t_0, \Lambda t_0]`. Valid when F is analytic in the plane cut along the negative
    real axis (its singularities on :math:`(-\infty, 0]`, or within the 44° the contour encloses
    about it). 48 nodes per group of ratio Λ = 10: measured absolute error <= 2e-15 on
    unit-scale transforms (e^{-t}, 1, erfc(1/(2√t)), the Jeffreys, power-law and Fickian modes of
    every μ in [0, 1e6]) for t from 1e-4 to 1e2; growing f: 1.3e-13 relative for f = t, 2e-11
    for f = t² (``tests/test_laplace_exact.py``).

:func:`bromwich_inverse`
    A Fourier series on the line Re s = γ (Dubner & Abate 1968; Crump 1976), summed with an
    exponential spectral filter (Vandeven 1991; Gottlieb & Shu 1997) and with the number of terms
    doubled until two sums agree. Valid when F is analytic for Re s > 0 and f does not grow
    exponentially -- in particular for transforms with factors :math:`e^{-s\tau}` that grow in the
    left half-plane (bed laws with atoms or bounded support), for which no contour that bends into
    the left half-plane is valid (their poles spread along :math:`\mathrm{Re}\,s \sim -\ln|s|/\tau`).

Why these two. For many times at once, a contour shared by a group beats per-time contours.
The fixed Talbot method (Abate & Valkó 2004) in doubles was measured at its best with M = 20
nodes *per time* (2e-13 for e^{-t}, erfc and the Jeffreys modes; more nodes lose digits to
rounding): 2000 evaluations of every column for 100 times. The hyperbola needs 48 per decade of t,
about 300 for t in [1e-4, 1e2], and reaches 2e-15. Its rate for one time is 3.2^{-N} in W&T's
count of N nodes on the whole contour (10^{-n} in the n evaluations used here, with conjugate
symmetry), below Talbot's optimised contour (3.89^{-N}, Trefethen, Weideman & Schmelzer 2006), but
sharing the nodes wins by a factor of seven. For the delayed transforms de Hoog, Knight & Stokes
(1982) (the Padé-accelerated Fourier series, one line per time) was measured first on the
deterministic bed: at best 2e-10 where f is smooth, but 4e-8 (equilibrium start) to 5e-7 (all
grains mobile at 0) within 0.3τ of t = nτ, where f is not smooth -- the Padé approximants in
:math:`e^{i\pi t/T}` cannot resolve the singularities these points put on the unit circle, and its
quotient-difference table loses digits as the order grows. The filtered series is not accelerated
but converges faster than any power of 1/K away from such points and has no table to lose digits
in. Measured for the deterministic bed (τ = 1.5, six modes, one time per call):

    ============  =============  ===============  ==============  =========
    n             t = nτ         t = nτ ± 0.001   t = nτ ± 0.01   ± 0.15
    ============  =============  ===============  ==============  =========
    1             4e-5           7e-6             4e-12           1e-15
    2             1e-8           6e-9             8e-12           6e-16
    3             2e-11          2e-11            7e-14           1e-15
    4             4e-14          1e-13            3e-15           2e-15
    ============  =============  ===============  ==============  =========

A RuntimeWarning names the times where the sums did not settle (the first three columns for
n <= 3 here). Over 185 times in [1e-4, 1e2] at least 0.1τ from every nτ, 12 modes: <= 1.4e-14.
It needs ~1000 nodes per group of ratio 2 where f is smooth and up to 16384 near those points:
it is some hundred times slower than the contour.

References
----------
J. A. C. Weideman and L. N. Trefethen, Parabolic and hyperbolic contours for computing the
Bromwich integral, Math. Comp. 76 (2007) 1341-1356.
J. Abate and P. P. Valkó, Multi-precision Laplace transform inversion, Int. J. Numer. Meth.
Engng 60 (2004) 979-993.
F. R. de Hoog, J. H. Knight and A. N. Stokes, An improved method for numerical inversion of
Laplace transforms, SIAM J. Sci. Stat. Comput. 3 (1982) 357-366.
H. Dubner and J. Abate, Numerical inversion of Laplace transforms by relating them to the
finite Fourier cosine transform, J. ACM 15 (1968) 115-123; K. S. Crump, J. ACM 23 (1976) 89-96.
H. Vandeven, Family of spectral filters for discontinuous problems, J. Sci. Comput. 6 (1991)
159-192; D. Gottlieb and C.-W. Shu, On the Gibbs phenomenon and its resolution, SIAM Rev. 39
(1997) 644-668.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

__all__ = ["Inversion", "contour_inverse", "bromwich_inverse"]

EPS = float(np.finfo(float).eps)

#: hyperbola: nodes per group and the ratio t_max/t_min a group may span
CONTOUR_NODES = 48
CONTOUR_RATIO = 10.0
#: the hyperbola is moved right by CONTOUR_SHIFT / t_1: a pole at s = 0 of order n (f growing
#: like t^(n-1): moments, mean-squared displacements) is then no longer on the edge of the strip
#: where the trapezoidal rule converges (f = t: 1e-11 relative at the group's first time without
#: the shift, 1e-13 with it; f = t^2: 5e-8 and 2e-11)
CONTOUR_SHIFT = 1.0
#: rounding-error estimate of a contour sum: this many ε times sum_k |w_k F_k| (the measured error
#: of the bounded test transforms stays below a tenth of it; the discretisation error is not in it:
#: it shows where F is so small at every node that the rounding estimate is far below 1e-16)
CONTOUR_ROUNDING = 64.0

#: Fourier series: a group spans t_max/t_min <= BROMWICH_RATIO; its half-period is
#: T = BROMWICH_PERIOD * t_max and the line is Re s = BROMWICH_DAMPING / T, so the aliased copies
#: f(t + 2jT) enter damped by e^(-2 j BROMWICH_DAMPING) = 2.3e-16 ** j, and rounding errors grow
#: at most by e^(BROMWICH_DAMPING / BROMWICH_PERIOD) = 90
BROMWICH_RATIO = 2.0
BROMWICH_PERIOD = 4.0
BROMWICH_DAMPING = 18.0
#: the filter sigma(k/K) = exp(-FILTER_STRENGTH (k/K)^FILTER_ORDER): sigma(1) = machine epsilon
FILTER_ORDER = 8
FILTER_STRENGTH = -math.log(EPS)
#: the numbers of terms tried: 256, 512, ..., 16384
BROMWICH_FIRST_TERMS = 256
BROMWICH_MAX_TERMS = 16384
BROMWICH_TOL = 1e-12
_BLOCK_ELEMENTS = 1 << 20  # values of F held for one matrix product (16 MB)
_CACHE_ELEMENTS = 1 << 15  # complex values of F per call of F: they stay in a core's cache (512 kB)
_MAX_BLOCK = 1024  # nodes per matrix product
_WINDOW = 4  # numbers of terms summed in one pass over the nodes (more levels: more rows in every product)
_PIECE = 1 << 18  # multiply-adds per matrix product: OpenBLAS runs products up to 2^18 on one thread


@dataclass(frozen=True)
class Inversion:
    """The inverse transform at the requested times.

    Attributes
    ----------
    values : ndarray, shape ``(n_t,) + tail``
        f(t), ``tail`` the trailing shape of F's output.
    error : ndarray, same shape
        Estimated absolute error of each value (rounding of the sum, plus for the Fourier series
        the change between the last two sums).
    unsettled : tuple of (t_min, t_max, relative change)
        Groups of times where the Fourier series did not settle to its tolerance with
        :data:`BROMWICH_MAX_TERMS` terms (empty for the contour, and when all settled).
    """

    values: np.ndarray
    error: np.ndarray
    unsettled: tuple = ()


def _product(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` in pieces of at most :data:`_PIECE` multiply-adds.

    OpenBLAS computes a product that small on one thread. On a machine whose cores are busy with
    other work, its threads wait for each other: measured on the 2 shared cores of the development
    machine at load 5, (17 x 96) @ (96 x 1000) took 16 ms of CPU whole and 0.3 ms in pieces, and
    (20 x 2048) @ (2048 x 1000) 54 ms and 6.5 ms (4.5 ms on one thread: pieces cost little).
    """
    m, k = A.shape
    n = B.shape[1]
    if m * n * k <= _PIECE:
        return A @ B
    if 8 * m * n <= _PIECE:  # split the inner dimension, pieces of >= 8 terms
        step = _PIECE // (m * n)
        out = A[:, :step] @ B[:step]
        for j in range(step, k, step):
            out += A[:, j:j + step] @ B[j:j + step]
        return out
    step = max(1, _PIECE // (m * k))
    out = np.empty((m, n))
    for j in range(0, n, step):
        np.matmul(A, B[:, j:j + step], out=out[:, j:j + step])
    return out


def _groups(t: np.ndarray, ratio: float):
    """Index arrays into the sorted times, each spanning t_max/t_min <= ratio."""
    order = np.argsort(t, kind="stable")
    ts = t[order]
    start = 0
    while start < ts.size:
        stop = int(np.searchsorted(ts, ratio * ts[start] * (1.0 + 4.0 * EPS), side="right"))
        yield order[start:stop], ts[start:stop]
        start = stop


def _evaluate(F, s: np.ndarray) -> tuple[np.ndarray, tuple]:
    """F at the nodes ``s``: a complex array of shape ``(s.size, n_columns)``, and F's trailing shape."""
    out = np.asarray(F(s))
    if out.shape[:1] != s.shape:
        raise ValueError(f"F(s) must return an array whose first axis runs over the {s.size} nodes s, got shape {out.shape}")
    tail = out.shape[1:]
    out = out.astype(complex, copy=False).reshape(s.size, -1)
    if not np.all(np.isfinite(out)):
        bad = np.flatnonzero(~np.all(np.isfinite(out), axis=1))[0]
        raise FloatingPointError(f"F(s) is not finite at s = {complex(s[bad])!r}: the transform must be finite at every node "
                                 "(Re s > 0, or the plane cut along the negative real axis for the contour)")
    return out, tail


@functools.lru_cache(maxsize=None)
def hyperbola(n_nodes: int, ratio: float) -> tuple[float, float, float]:
    r"""Parameters ``(alpha, h, mu_t1)`` of the hyperbola for ``n_nodes`` nodes and a group ratio Λ.

    The contour is :math:`s(u) = \mu(1 + \sin(iu - \alpha))`, u real, sampled at
    :math:`u_k = (k + \tfrac12)h`, k = 0..N-1 (the upper half; the lower is its mirror image), with
    :math:`\mu = \mu t_1 / t_1` for the group's largest time :math:`t_1 = \Lambda t_0`. Following
    W&T (2007, §4) the strip of analyticity of the integrand in u reaches from the degenerate
    hyperbola on the negative real axis (angle :math:`\alpha + d = \pi/2`) down to the vertical line
    (angle 0); balancing the two discretisation errors and the truncation error gives

    .. math::

        a(\alpha) = \cosh^{-1}\frac{(\pi - 2\alpha)\Lambda + 4\alpha - \pi}{(4\alpha - \pi)\sin\alpha},\quad
        h = \frac{a(\alpha)}{N},\quad \mu t_1 = \frac{(4\pi\alpha - \pi^2)}{h},

    error :math:`\sim e^{-(\pi^2 - 2\pi\alpha)/h}`. α in (π/4, π/2) minimises that error plus the
    rounding error :math:`\epsilon\,e^{\mu t_1}` (the largest :math:`|e^{st}|` on the contour bound).
    """

    def a_of(alpha):
        return math.acosh(((math.pi - 2 * alpha) * ratio + 4 * alpha - math.pi) / ((4 * alpha - math.pi) * math.sin(alpha)))

    def log_error(alpha):
        a = a_of(alpha)
        discretisation = -(math.pi**2 - 2 * math.pi * alpha) * n_nodes / a
        rounding = math.log(EPS) + (4 * math.pi * alpha - math.pi**2) * n_nodes / a
        return float(np.logaddexp(discretisation, rounding))

    best = minimize_scalar(log_error, bounds=(math.pi / 4 + 1e-6, math.pi / 2 - 1e-6), method="bounded",
                           options={"xatol": 1e-10})
    alpha = float(best.x)
    h = a_of(alpha) / n_nodes
    return alpha, h, (4 * math.pi * alpha - math.pi**2) / h


def contour_inverse(F, t, *, n_nodes: int = CONTOUR_NODES, ratio: float = CONTOUR_RATIO) -> Inversion:
    r"""Invert F on Weideman-Trefethen hyperbolas, one per group of times spanning ``ratio``.

    Parameters
    ----------
    F : callable
        ``F(s)`` for a 1-D complex array of nodes returns an array of shape ``s.shape + tail``
        (e.g. one column per mode). It must be analytic in the plane cut along the negative real
        axis, with :math:`F(\bar s) = \overline{F(s)}` (f real).
    t : ndarray, 1-D
        Times, > 0, any order.
    n_nodes, ratio : int, float
        Nodes per group (N) and the ratio t_max/t_min of a group (Λ).

    Returns
    -------
    Inversion
        ``values`` of shape ``(t.size,) + tail``, ``error`` the rounding estimate
        :data:`CONTOUR_ROUNDING` · ε · Σ_k |w_k(t) F(s_k)|.

    Notes
    -----
    With the nodes :math:`s_k = \mu(1 + \sin(iu_k - \alpha)) + \sigma`, :math:`\sigma` =
    :data:`CONTOUR_SHIFT`/:math:`t_1`, and :math:`s'_k = i\mu\cos(iu_k - \alpha)` (parameters from
    :func:`hyperbola`),

    .. math:: f(t) \approx \frac{h}{\pi}\sum_{k=0}^{N-1}\operatorname{Im}\big(e^{s_k t}F(s_k)\,s'_k\big).

    For N = 48, Λ = 10: α = 0.80, so the contour's asymptotes make 44° with the negative real axis
    (complex singularities closer to it than that are enclosed, but slow the convergence).
    Measured over t in [1e-4, 1e2] (100 times): <= 2e-15 absolute for e^{-t}, 1,
    erfc(1/(2√t)) and the Jeffreys, power-law and Fickian modes of every μ in [0, 1e6];
    1.3e-13 relative for f = t and 2e-11 for f = t² (at the first time of a group).
    """
    alpha, h, mu_t1 = hyperbola(int(n_nodes), float(ratio))
    u = (np.arange(n_nodes) + 0.5) * h
    values = errors = None
    tail = ()
    for where, tg in _groups(t, ratio):
        t1 = ratio * tg[0]
        mu = mu_t1 / t1
        s = mu * (1.0 + np.sin(1j * u - alpha)) + CONTOUR_SHIFT / t1
        ds = 1j * mu * np.cos(1j * u - alpha)
        Fs, tail = _evaluate(F, s)
        if values is None:
            values = np.empty((t.size, Fs.shape[1]))
            errors = np.empty((t.size, Fs.shape[1]))
        with np.errstate(under="ignore"):
            w = (h / np.pi) * np.exp(np.outer(tg, s)) * ds  # (n_tg, N)
        parts = np.concatenate([Fs.imag, Fs.real])  # Im(w F) = Re w Im F + Im w Re F, one product
        values[where] = _product(np.concatenate([w.real, w.imag], axis=1), parts)
        np.abs(parts, out=parts)
        errors[where] = (CONTOUR_ROUNDING * EPS) * _product(np.concatenate([np.abs(w), np.abs(w)], axis=1), parts)
    return Inversion(values.reshape(t.shape + tail), errors.reshape(t.shape + tail))


def bromwich_inverse(F, t, *, scale=None, tol: float = BROMWICH_TOL, ratio: float = BROMWICH_RATIO,
                     max_terms: int = BROMWICH_MAX_TERMS) -> Inversion:
    r"""Invert F by a filtered Fourier series on a Bromwich line, one line per group of times.

    Parameters
    ----------
    F : callable
        As for :func:`contour_inverse`, but only needed for Re s > 0: F analytic there, f(t)
        growing at most polynomially.
    t : ndarray, 1-D
        Times, > 0, any order.
    scale : array_like, optional
        A lower bound of each column's size (broadcast against the trailing shape) for the
        stopping test; e.g. 1 when F is the transform of f - g for a known g of size 1 taken out
        to make f smoother (the change of the sums is then measured against 1, not against the
        small remainder).
    tol : float
        The series stops when doubling the number of terms changes no value by more than ``tol``
        times the largest value of its column in the group (or ``scale``, if larger).
    ratio : float
        The ratio t_max/t_min of a group.
    max_terms : int
        The most terms K tried (powers of 2 from :data:`BROMWICH_FIRST_TERMS`).

    Returns
    -------
    Inversion
        ``error`` is the change between the last two sums plus a rounding estimate;
        ``unsettled`` lists the groups that reached ``max_terms`` first.

    Notes
    -----
    For a group with largest time :math:`t_1`, :math:`T = 4t_1`, :math:`\gamma = 18/T` and
    :math:`s_k = \gamma + i\pi k/T`,

    .. math::

        f(t) \approx \frac{e^{\gamma t}}{T}\sum_{k=0}^{K-1}{}' \sigma(k/K)\,
            \operatorname{Re}\big(F(s_k)\,e^{i\pi k t/T}\big),\qquad
        \sigma(\eta) = e^{-36\eta^8},

    the prime halving the k = 0 term. The unfiltered sum is the trapezoidal rule on the line,
    exact up to the aliased copies :math:`\sum_{j\ge1} e^{-2j\gamma T} f(t + 2jT)` (here
    :math:`e^{-36}` each); the filter makes the truncation at K smooth, so away from points where
    f is not smooth the error falls faster than any power of 1/K. Sums for up to four numbers of
    terms (K = 256, 512, 1024, 2048, then 4096 ... 16384) are accumulated in one pass over the
    nodes, so F is evaluated about once per node.

    A jump of f at t = 0 (f(0+) != 0: the periodic extension jumps there) costs terms; taking out
    a known part with the same start, as :func:`memdiff.exact.laplace_modes` does with
    :math:`e^{-\mu D_\text{loc}t}`, saves about half of them.

    Measured (``tests/test_laplace_exact.py``; modes of a deterministic bed time τ, exact series):
    <= 2e-13 for t in [1e-4, 1e2] away from t = nτ, <= 3e-11 within 1e-3 of t = 2τ, 3τ, ...;
    at t = τ itself (f'' jumps there, f' for a start out of equilibrium) 1e-5 (listed in
    ``unsettled``). Smooth transforms (Jeffreys, power law): <= 1e-13.
    """
    levels = [BROMWICH_FIRST_TERMS]
    while levels[-1] * 2 <= max_terms:
        levels.append(levels[-1] * 2)
    values = errors = None
    tail = ()
    unsettled = []
    for where, tg in _groups(t, ratio):
        group = _FourierGroup(F, tg, scale)
        f, err, settled = group.sum(levels, tol)
        if values is None:
            tail = group.tail
            values = np.empty((t.size, f.shape[1]))
            errors = np.empty((t.size, f.shape[1]))
        if not settled:
            unsettled.append((float(tg[0]), float(tg[-1]), group.relative_change))
        values[where] = f
        errors[where] = err
    return Inversion(values.reshape(t.shape + tail), errors.reshape(t.shape + tail), tuple(unsettled))


class _FourierGroup:
    """The filtered Fourier sums of one group of times, for several numbers of terms at once."""

    def __init__(self, F, tg, scale):
        self.F, self.tg = F, tg
        self.T = BROMWICH_PERIOD * tg[-1]
        self.gamma = BROMWICH_DAMPING / self.T
        self.factor = np.exp(self.gamma * tg) / self.T
        self.scale = scale
        self.floor = None
        self.tail = ()
        self.block = 16  # nodes per matrix product, and per call of F (sub): 16 until the columns are known
        self.sub = 16
        self.relative_change = 0.0

    def _nodes(self, k0: int, k1: int, sigma_top: np.ndarray):
        """F at s_k, k0 <= k < k1, as the (2B, n_cols) stack [Re F; Im F], and
        sum_k sigma_top(k) (|Re F_k| + |Im F_k|). F is called on sub-blocks that fit in a cache."""
        kk = np.arange(k0, k1, dtype=float)
        s = self.gamma + 1j * np.pi * kk / self.T
        n = kk.size
        GG = absum = None
        for a in range(0, n, self.sub):
            b = min(a + self.sub, n)
            G, self.tail = _evaluate(self.F, s[a:b])
            if GG is None:
                GG = np.empty((2 * n, G.shape[1]))
                absum = np.zeros(G.shape[1])
            GG[a:b] = G.real
            GG[n + a:n + b] = G.imag
            absum += _product(sigma_top[None, a:b], np.abs(GG[a:b]) + np.abs(GG[n + a:n + b]))[0]
        if self.floor is None:
            cols = GG.shape[1]
            self.floor = np.zeros(cols) if self.scale is None else \
                np.abs(np.broadcast_to(np.asarray(self.scale, dtype=float), self.tail).reshape(-1))
            self.block = int(min(_MAX_BLOCK, max(16, _pow2_floor(_BLOCK_ELEMENTS // cols))))
            self.sub = int(min(self.block, max(1, _pow2_floor(_CACHE_ELEMENTS // cols))))
        return kk, GG, absum

    def sum(self, levels, tol):
        """``(f, error, settled)``: the first sum over K = levels[j] terms within ``tol`` of the sum
        over levels[j-1] terms. Up to :data:`_WINDOW` levels are summed in one pass over the nodes;
        when none of them settles, the next levels are summed in a new pass."""
        previous = None
        first = 0
        n_t = self.tg.size
        while True:
            window = levels[first:first + _WINDOW]
            Ks = np.array(window, dtype=float)
            acc = absacc = None
            k = 0
            done = 0  # levels of the window completed
            while done < len(window):
                stop = min(k + self.block, window[done])
                kk = np.arange(k, stop, dtype=float)
                live = Ks[done:]
                sigma = np.exp(-FILTER_STRENGTH * (kk[None, :] / live[:, None]) ** FILTER_ORDER)
                if k == 0:
                    sigma[:, 0] *= 0.5  # the trapezoidal rule's half weight at s = gamma
                kk, GG, top = self._nodes(k, stop, sigma[-1])
                phase = np.pi * np.outer(self.tg, kk) / self.T
                W = np.concatenate([sigma[:, None, :] * np.cos(phase)[None], -sigma[:, None, :] * np.sin(phase)[None]],
                                   axis=2).reshape(live.size * n_t, 2 * kk.size)
                part = _product(W, GG).reshape(live.size, n_t, -1)
                if acc is None:
                    acc = np.zeros((len(window), n_t, GG.shape[1]))
                    absacc = np.zeros(GG.shape[1])
                acc[done:] += part
                absacc += top
                k = stop
                while done < len(window) and k == window[done]:
                    current = acc[done] * self.factor[:, None]
                    j = first + done
                    done += 1
                    if previous is not None:
                        # rounding: the terms are summed with relative error ~ eps each; absacc is
                        # sum_k sigma_top(k) (|Re F_k| + |Im F_k|) of the widest level in the window.
                        # A change within it is noise: a column that has decayed far below its terms
                        # (e^-t at t = 100) settles at the rounding level, not at tol times itself
                        rounding = (16.0 * EPS) * self.factor[:, None] * absacc[None, :]
                        change = np.abs(current - previous)
                        size = np.maximum(np.max(np.abs(current), axis=0), self.floor)
                        excess = np.max(change - rounding, axis=0)
                        self.relative_change = float(np.max(excess / np.where(size > 0, size, 1.0)))
                        settled = bool(np.all(excess <= tol * size))
                        if settled or j == len(levels) - 1:
                            return current, change + rounding, settled
                    elif j == len(levels) - 1:
                        return current, np.full(current.shape, np.inf), False
                    previous = current
            first += len(window)


def _pow2_floor(n: int) -> int:
    return 1 << max(0, int(n).bit_length() - 1)
