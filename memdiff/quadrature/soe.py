r"""Sum-of-exponentials (SOE) history for power-law memory: the ``"soe"`` rule.

The Riemann-Liouville kernel is completely monotone,

.. math:: \frac{t^{a-1}}{\Gamma(a)} = \frac{\sin\pi a}{\pi}\int_{-\infty}^{\infty} e^{(1-a)x}\,e^{-e^x t}\,dx,
          \qquad 0 < a < 1,

and the trapezoidal rule in x gives a sum of exponentials :math:`\sum_j w_j e^{-s_j t}` with
positive weights, exponentially convergent on :math:`[\Delta t, T]` (Beylkin & Monzón 2010;
Jiang, Zhang, Zhang & Zhang, Commun. Comput. Phys. 2017, use Gauss quadrature on dyadic
intervals instead; a Gauss-Legendre/Jacobi variant was tried here and compressed less well).
The sum is then compressed: a column-pivoted QR of the relative-error matrix on a
dense log grid picks the fewest exponentials whose least-squares refit still meets
the tolerance. At tol = 1e-9 and T/Δt = 1e6 this leaves about 45 terms for any a in [0.1, 0.9].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import lstsq, qr

from .. import _validate
from ..kernels import MemoryKernel
from ..timegrid import check_memory, format_bytes
from .base import ConvolutionRule

__all__ = ["SOEApproximation", "soe_approximation", "SumOfExponentialsL1", "SOEPlan", "SOE_MAX_NODES", "SOE_MAX_RANGE",
           "SOE_MIN_ALPHA", "SOE_MIN_TOL", "check_soe_size", "soe_terms_bound", "trapezoid_nodes"]

_FIT_POINTS = 3000
_CHECK_POINTS = 8000

#: The smallest tolerance: in double precision the sum meets 1e-14 (measured max relative error
#: 3e-15 .. 1e-14 for alpha = 0.1 .. 0.99999 and t_final/dt = 1e2 .. 1e9, 0.1 .. 11 s), and not less:
#: tol = 1e-15 searched for 107 s before failing, 1e-30 did not finish in 580 s. Refused below it.
SOE_MIN_TOL = 1e-14
#: The widest range t_final / dt. The sum's terms grow like log(t_final/dt) and its build with their
#: square: measured (one BLAS thread) 1.4 s at 1e30, 4-14 s at 1e60, 10 s (tol 1e-10) to 48 s (1e-14)
#: at 1e100, minutes beyond. Graded grids reach far: 4000 steps graded with r = 5 span 1e18, with
#: r = (2 - alpha)/alpha = 27 (alpha = 0.07) 1e97. Refused above it.
SOE_MAX_RANGE = 1e100
#: The most trapezoid nodes the sum may start from (several arrays of 8 bytes a node before
#: compression): 1 - alpha = SOE_MIN_ALPHA needs at most 1.84e7 (tol = 1e-14, range 1e100; 2.8 s).
SOE_MAX_NODES = 2 * 10**7
#: The smallest power-law alpha of scheme ``"soe"`` (its sum is of t^(-alpha), whose trapezoid rule
#: needs ~1/alpha nodes): measured build time 2.8 s at alpha = 1e-5, 17 s at 3e-6, 34 s at 1e-6,
#: 127 s at 3e-7, and 98 GiB at 1e-8 (1.13 PiB at 1e-12; below 1e-16, 1 - alpha rounds to 1).
SOE_MIN_ALPHA = 1e-5



@dataclass(frozen=True)
class SOEApproximation:
    r""":math:`t^{\alpha-1}/\Gamma(\alpha) \approx \sum_j w_j e^{-s_j t}` on ``[dt, t_final]``.

    Attributes
    ----------
    rates, weights : ndarray
        :math:`s_j` (ascending) and :math:`w_j`.
    alpha, dt, t_final, tol : float
        What was asked for.
    max_rel_error : float
        The maximum relative error measured on 8000 log-spaced points of ``[dt, t_final]``.
    """

    rates: np.ndarray
    weights: np.ndarray
    alpha: float
    dt: float
    t_final: float
    tol: float
    max_rel_error: float

    def __post_init__(self) -> None:
        for name in ("rates", "weights"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)  # instances are cached and shared
            object.__setattr__(self, name, arr)

    @property
    def n_terms(self) -> int:
        return self.rates.size

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.exp(-np.multiply.outer(t, self.rates)) @ self.weights

    def exact(self, t) -> np.ndarray:
        """The kernel being approximated, :math:`t^{\\alpha-1}/\\Gamma(\\alpha)`."""
        return np.asarray(t, dtype=float) ** (self.alpha - 1.0) / math.gamma(self.alpha)

    def relative_error(self, t) -> np.ndarray:
        return self(t) / self.exact(t) - 1.0


def _log_grid(dt: float, t_final: float, n: int) -> np.ndarray:
    return np.logspace(math.log10(dt), math.log10(t_final), n)


def _trapezoid_sum(a: float, dt: float, t_final: float, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Uncompressed SOE: the trapezoidal rule in x = log s, truncated where the tails fall below tol.

    The integrand is analytic in |Im x| < pi/2, so the step h = pi^2/(log(1/tol) + 3) gives
    an error ~ tol. Its lower tail decays like e^{(1-a)x}, so for a near 1 the rule needs many
    nodes (about 800 at a = 0.9, tol = 1e-9): the compression removes them.
    """
    c = math.sin(math.pi * a) / math.pi
    L = math.log(1.0 / tol)
    h = math.pi**2 / (L + 3.0)
    x_min = (math.log(tol) + math.log(1.0 - a) - 2.3) / (1.0 - a) - math.log(t_final)
    x_max = math.log((L + 5.0) / dt)
    x = np.arange(x_min, x_max + h, h)
    return np.exp(x), c * h * np.exp((1.0 - a) * x)


def _nodes(one_minus_alpha: float, dt: float, t_final: float, tol: float) -> float:
    """The length of :func:`_trapezoid_sum`'s rule for ``1 - alpha`` and tolerance ``tol``, without building it."""
    L = math.log(1.0 / tol)
    h = math.pi**2 / (L + 3.0)
    x_min = (math.log(tol) + math.log(one_minus_alpha) - 2.3) / one_minus_alpha - math.log(t_final)
    x_max = math.log((L + 5.0) / dt)
    return max(math.ceil((x_max + h - x_min) / h), 0)


def trapezoid_nodes(alpha, dt, t_final, tol=1e-10) -> float:
    r"""How many trapezoid nodes :func:`soe_approximation` starts from (before compression), computed
    without building them: about :math:`\log(1/\mathrm{tol})^2/(\pi^2 (1-\alpha))`, from its lower
    tail, which decays like :math:`e^{(1-\alpha)x}`."""
    return _nodes(1.0 - float(alpha), float(dt), float(t_final), 0.1 * float(tol))


def soe_terms_bound(alpha, dt, t_final, tol=1e-10) -> int:
    """An upper bound of the terms M of :func:`soe_approximation` (computed without building it): the
    trapezoid nodes left after the slow tail is thinned, which the compression only removes
    (measured M = 28-95 for bounds of 70-180 at tol = 1e-14 .. 1e-10, t_final/dt = 1e2 .. 1e9).
    When the thinned sum misses tol the full rule is compressed instead, and may keep more."""
    tol = 0.1 * float(tol)
    L = math.log(1.0 / tol)
    h = math.pi**2 / (L + 3.0)
    one_minus = 1.0 - float(alpha)
    x_min = (math.log(tol) + math.log(one_minus) - 2.3) / one_minus - math.log(t_final)
    x_max = math.log((L + 5.0) / dt)
    x_slow = math.log(_SLOW / t_final)  # nodes below it form the slow tail, thinned to _TAIL_NODES
    upper = math.ceil((x_max - max(x_min, x_slow)) / h) + 1
    tail = math.ceil(max(x_slow - x_min, 0.0) / h)
    return max(upper, 0) + min(tail, _TAIL_NODES + 1)


def check_soe_size(alpha: float, dt: float, t_final: float, tol: float) -> None:
    """Refuse (``ValueError``) a sum of exponentials that double precision cannot meet or that would
    take minutes or gigabytes to build: ``tol`` below :data:`SOE_MIN_TOL`, ``t_final / dt`` above
    :data:`SOE_MAX_RANGE`, more than :data:`SOE_MAX_NODES` trapezoid nodes. Arguments already valid."""
    if tol < SOE_MIN_TOL:
        raise ValueError(f"tol must be >= {SOE_MIN_TOL:g} for a sum of exponentials, got {tol!r}: in double precision "
                         f"its relative error stops at about 1e-14 (tol = 1e-15 searched for 107 s and failed); use "
                         f"{SOE_MIN_TOL:g} <= tol < 1")
    if t_final / dt > SOE_MAX_RANGE:
        raise ValueError(f"dt must be >= t_final / {SOE_MAX_RANGE:g} = {t_final / SOE_MAX_RANGE:g} for a sum of "
                         f"exponentials, got {dt!r} (t_final / dt = {t_final / dt:.3g}; the build takes 10-48 s at 1e100 and minutes "
                         "beyond); "
                         "use a larger smallest step or a milder grading")
    nodes = trapezoid_nodes(alpha, dt, t_final, tol)
    if nodes > SOE_MAX_NODES:
        raise ValueError(f"alpha = {alpha!r}: the sum of exponentials of t^(alpha-1) starts from {nodes:.3g} trapezoid "
                         f"nodes ({format_bytes(8.0 * nodes)}), above {SOE_MAX_NODES:.0e}: its lower tail decays like "
                         f"e^((1-alpha) x), so it needs ~1/(1 - alpha) nodes; 1 - alpha >= {SOE_MIN_ALPHA:g} always "
                         f"fits (at most 1.84e7 nodes, at tol = {SOE_MIN_TOL:g})")


def soe_approximation(alpha, dt, t_final, tol=1e-10) -> SOEApproximation:
    r"""Sum of exponentials for the RL kernel :math:`t^{\alpha-1}/\Gamma(\alpha)` on ``[dt, t_final]``.

    Parameters
    ----------
    alpha : float
        In (0, 1).
    dt, t_final : float
        The range, ``0 < dt < t_final``.
    tol : float
        Maximum relative error, in [1e-14, 1) (:data:`SOE_MIN_TOL`: below it round-off in the
        exponentials is the limit); default 1e-10.

    Returns
    -------
    SOEApproximation
        With its measured ``max_rel_error`` (<= ``tol``).

    Raises
    ------
    ValueError
        Before anything is built, for a sum that cannot be met or would take minutes or
        gigabytes (:func:`check_soe_size`): tol < 1e-14, t_final / dt > 1e100, more than 2e7
        trapezoid nodes (1 - alpha below about 1e-5).
    """
    # validated here, built (and cached: sweeps reuse the same grids) below
    alpha = _validate.in_interval("alpha", alpha, 0.0, 1.0)
    dt = _validate.positive("dt", dt)
    t_final = _validate.positive("t_final", t_final)
    tol = _validate.in_interval("tol", tol, 0.0, 1.0)
    if not dt < t_final:
        raise ValueError(f"dt must be < t_final = {t_final:g}, got {dt!r}")
    check_soe_size(alpha, dt, t_final, tol)
    return _build(alpha, dt, t_final, tol)


#: at most this many trapezoid nodes are kept in the slow tail s·t_final < _SLOW before compression
_TAIL_NODES = 64
_SLOW = 1e-2


def _thin_slow_tail(s: np.ndarray, w: np.ndarray, t_final: float):
    """Coarsen the trapezoid rule where s·t_final < 1e-2.

    There e^{-st} is a slowly varying function of t on the whole window. Those columns are
    nearly collinear, and for a near 1 there are thousands of them (the lower tail decays only
    like e^{(1-a)x}): they made the pivoted QR cost O(n_nodes²) and 10-150 s. A rule with
    ``stride`` times the step, and weights times ``stride``, integrates the same smooth tail.
    The compression then refits every weight, and the result is checked against tol as before.
    """
    tail = np.flatnonzero(s * t_final < _SLOW)
    if tail.size <= _TAIL_NODES:
        return s, w
    stride = math.ceil(tail.size / _TAIL_NODES)
    keep = np.ones(s.size, dtype=bool)
    # keep every stride-th node counted from the top of the tail, so the tail joins the rest on the grid
    offset = (tail.size - 1) % stride
    keep[tail[(np.arange(tail.size) - offset) % stride != 0]] = False
    w = w * np.where(keep & (s * t_final < _SLOW), float(stride), 1.0)
    return s[keep], w[keep]


@lru_cache(maxsize=64)
def _build(alpha: float, dt: float, t_final: float, tol: float) -> SOEApproximation:
    """Build the SOE (cached); see :func:`soe_approximation`. BLAS runs on one thread (threadpoolctl):
    the compression's many small least-squares solves were up to 30x slower threaded on a loaded
    2-core machine, and one thread makes the sum the same in every process."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _build_on_one_thread(alpha, dt, t_final, tol)


def _build_on_one_thread(alpha: float, dt: float, t_final: float, tol: float) -> SOEApproximation:
    s, w = _trapezoid_sum(alpha, dt, t_final, 0.1 * tol)
    thin = _compress(alpha, dt, t_final, tol, *_thin_slow_tail(s, w, t_final))
    if thin is not None:
        return thin
    # the full rule's compression holds ~4 matrices of (fit or check points) x nodes
    check_memory(f"tol = {tol:g}, alpha = {alpha!r}: the sum with its slow tail thinned does not meet tol, and "
                 f"compressing the full rule of {s.size} nodes", 8.0 * (3 * _FIT_POINTS + _CHECK_POINTS) * s.size,
                 "use a larger tol")
    full = _compress(alpha, dt, t_final, tol, s, w)  # the thinned tail was not enough: the full rule
    if full is None:
        raise ValueError(f"tol = {tol:g} cannot be met; use tol >= 1e-14")
    return full


def _compress(alpha, dt, t_final, tol, s, w) -> SOEApproximation | None:
    """Pivoted-QR compression of the sum (s, w) to the fewest terms meeting tol, or None."""
    t = _log_grid(dt, t_final, _FIT_POINTS)
    t_check = _log_grid(dt, t_final, _CHECK_POINTS)
    k = t ** (alpha - 1.0) / math.gamma(alpha)
    k_check = t_check ** (alpha - 1.0) / math.gamma(alpha)
    A = np.exp(-np.outer(t, s)) * w / k[:, None]
    _, R, order = qr(A, mode="economic", pivoting=True)
    ones = np.ones(t.size)

    def fit(r):
        sel = np.sort(order[:r])
        coef = lstsq(A[:, sel], ones)[0]
        rates, weights = s[sel], w[sel] * coef
        err = np.abs(np.exp(-np.outer(t_check, rates)) @ weights / k_check - 1.0).max()
        return rates, weights, err

    # the fewest pivoted columns that meet tol (the error is not monotone in r: scan up)
    best = None
    # columns beyond those with |R_rr| > tol |R_00| add less than tol: start a little below that
    r_start = max(1, int(np.sum(np.abs(np.diag(R)) > tol * abs(R[0, 0]))) - 12)
    for r in range(r_start, s.size + 1):
        cand = fit(r)
        if cand[2] <= tol:
            best = cand
            break
    if best is None:  # the uncompressed sum is the fallback
        err = np.abs(np.exp(-np.outer(t_check, s)) @ w / k_check - 1.0).max()
        best = (s, w, err)
    rates, weights, err = best
    if err > tol:
        return None
    return SOEApproximation(rates, weights, alpha, dt, t_final, tol, float(err))


@dataclass(frozen=True)
class SOEPlan:
    r"""Fast L1 on any step times: the SOE of the L1 history kernel
    :math:`\tau^{-\alpha}/\Gamma(1-\alpha)` on [smallest step, T], and the power law's parameters.
    The solver advances M exponential modes per face (see ``memdiff._numba.run_soe``)."""

    alpha: float
    D_alpha: float
    soe: SOEApproximation


class SumOfExponentialsL1(ConvolutionRule):
    r"""The L1 scheme with its history evaluated by a sum of exponentials ("fast L1").

    L1's history :math:`\sum_{k<n} a_{n,k} F^k` is the convolution of the piecewise-constant
    flux rate with :math:`\tau^{-\alpha}/\Gamma(1-\alpha)`, the RL kernel of order 1-α, over lags
    τ in [τ_n, t_n]. Replacing that kernel by its SOE on [min τ, T] gives the same scheme as
    ``"l1"`` up to the SOE tolerance, at O(M) work and memory per face and step instead
    of O(n), on uniform and graded time grids. The last step is treated exactly (it is
    the implicit weight).
    """

    name = "soe"
    order = "as l1: 2-alpha (smooth in time or graded grid); 1 (non-smooth data, uniform grid)"
    default_tol = 1e-10

    @classmethod
    def supports(cls, kernel: MemoryKernel) -> bool:
        return kernel.riemann_liouville is not None

    @classmethod
    def plan(cls, kernel: MemoryKernel, dt: float, n_steps: int, tol: float | None = None,
             t_final: float | None = None) -> SOEPlan:
        """``dt`` is the smallest step, ``t_final`` the end (default ``dt * n_steps``)."""
        rl = kernel.riemann_liouville
        a = rl.alpha
        tol = cls.default_tol if tol is None else tol
        t_final = dt * n_steps if t_final is None else t_final
        if not a >= SOE_MIN_ALPHA:  # named by the kernel's alpha: 1 - alpha rounds to 1 below 1e-16
            nodes = _nodes(a, dt, max(t_final, 2.0 * dt), 0.1 * tol)
            raise ValueError(f"scheme 'soe' needs alpha >= {SOE_MIN_ALPHA:g}, got alpha={a!r}: the sum of exponentials "
                             f"of its history kernel t^(-alpha) needs ~1/alpha trapezoid nodes ({nodes:.3g} here, "
                             f"{format_bytes(8.0 * nodes)}); use scheme='l1', which is accurate down to alpha = 1e-300")
        if n_steps < 2 or not dt < t_final:  # one step: no history at all
            soe = SOEApproximation(np.zeros(0), np.zeros(0), 1.0 - a, dt, t_final, tol, 0.0)
        else:
            soe = soe_approximation(1.0 - a, dt, t_final, tol)
        return SOEPlan(alpha=a, D_alpha=rl.D_alpha, soe=soe)
