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
from .base import ConvolutionRule

__all__ = ["SOEApproximation", "soe_approximation", "SumOfExponentialsL1", "SOEPlan"]

_FIT_POINTS = 3000
_CHECK_POINTS = 8000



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


def soe_approximation(alpha, dt, t_final, tol=1e-10) -> SOEApproximation:
    r"""Sum of exponentials for the RL kernel :math:`t^{\alpha-1}/\Gamma(\alpha)` on ``[dt, t_final]``.

    Parameters
    ----------
    alpha : float
        In (0, 1).
    dt, t_final : float
        The range, ``0 < dt < t_final``.
    tol : float
        Maximum relative error, in (0, 1); default 1e-10. Below about 1e-14 round-off
        in the exponentials is the limit.

    Returns
    -------
    SOEApproximation
        With its measured ``max_rel_error`` (<= ``tol``).
    """
    # validated here, built (and cached: sweeps reuse the same grids) below
    alpha = _validate.in_interval("alpha", alpha, 0.0, 1.0)
    dt = _validate.positive("dt", dt)
    t_final = _validate.positive("t_final", t_final)
    tol = _validate.in_interval("tol", tol, 0.0, 1.0)
    if not dt < t_final:
        raise ValueError(f"dt must be < t_final = {t_final:g}, got {dt!r}")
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
    """Build the SOE (cached); see :func:`soe_approximation`."""
    s, w = _trapezoid_sum(alpha, dt, t_final, 0.1 * tol)
    thin = _compress(alpha, dt, t_final, tol, *_thin_slow_tail(s, w, t_final))
    if thin is not None:
        return thin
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
        if n_steps < 2 or not dt < t_final:  # one step: no history at all
            soe = SOEApproximation(np.zeros(0), np.zeros(0), 1.0 - a, dt, t_final, tol, 0.0)
        else:
            soe = soe_approximation(1.0 - a, dt, t_final, tol)
        return SOEPlan(alpha=a, D_alpha=rl.D_alpha, soe=soe)
