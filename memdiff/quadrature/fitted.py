r"""Fitted exponential sums: the fast history of kernels known by their Laplace transform.

A kernel with :meth:`~memdiff.kernels.MemoryKernel.laplace` but no exact exponential sum (the
residence-time kernels of :mod:`memdiff.kernels.renewal`) runs through the ``"exponential"``
scheme when its regular part is close, on the run's lags, to a short sum of real exponentials,

.. math:: K_\text{reg}(t) \approx \sum_{i=1}^M w_i e^{-a_i t},\qquad a_i \ge 0.

Such sums exist to any accuracy when :math:`-K_\text{reg}` is completely monotone, as for every
bed law with a completely monotone survival (exponential, Mittag-Leffler, tempered
Mittag-Leffler, Gamma of shape <= 1: :math:`\hat\Phi_b` is then a Stieltjes function, and so is
:math:`k\hat\Phi_b/(1 + k\hat\Phi_b)`). The kernels of other laws say ``laplace_delayed``: atoms
or bounded support (:math:`K_\text{reg}` has kinks at multiples of the delay) or Gamma shape > 1
(complex poles: the compiled loop takes real rates only). They are refused before any try, and
run through ``"product"``.

**The error norm.** What the sum changes is the memory flux
:math:`\int_0^t \Delta K(u)\,g(t-u)\,du`, :math:`\Delta K = K_\text{reg} - \sum_i w_i e^{-a_i t}`,
which for gradients :math:`|g| \le G` is at most :math:`G\int_0^t|\Delta K|`. The error is measured as

.. math:: \varepsilon = \max_{t}\ \frac{t\,|\Delta K(t)|}{D_s},\qquad
          D_s = D_\text{loc} + \int_0^{t_\text{max}}|K_\text{reg}|\,dt,

over a logarithmic grid of :math:`[t_\text{low}, t_\text{max}]` (200 points per decade) that
shares only its two ends with the fitting grid. :math:`D_s` is the largest flux per unit gradient the
kernel can carry up to :math:`t_\text{max}` (between D and 2D for the renewal kernels), and
:math:`t|\Delta K|` is the error per unit of :math:`\ln t`, so

.. math:: \Big|\int_{t_\text{low}}^t \Delta K(u)\,g(t-u)\,du\Big| \le \varepsilon\,D_s\,G\,\ln(t/t_\text{low}):

the flux error relative to the largest flux is ε times a logarithm (30 for 13 decades). The
window starts at :math:`t_\text{low} \le t_\text{min}`, the first power of ten below ``t_min``
where :math:`2t|K_\text{reg}(t)| \le \text{tol}\,D_s`: on :math:`[0, t_\text{low}]`, where
:math:`|K_\text{reg}|` and a same-signed sum fitting it are both about :math:`|K_\text{reg}(0^+)|`,
the lags inside the first step add at most about tol·D_s·G more. (The smallest step alone is not
enough: :math:`\int_0^{\Delta t}|K_\text{reg}| \approx Dk\Delta t` is 2e-4 D for k = 200,
Δt = 1e-6.) This costs 10-20 % more terms. A relative error :math:`|\Delta K|/|K_\text{reg}|`
(the convention of :func:`~memdiff.quadrature.soe_approximation`, whose kernel has no scale) is
not used: it weighs exponentially small tails that change no flux, and no inversion resolves
them. :math:`K_\text{reg}` comes from the kernel's :meth:`~memdiff.kernels.MemoryKernel.regular`
(:func:`memdiff.exact.invert_laplace` for the renewal kernels: absolute error about 1e-15 of
:math:`|K_\text{reg}(0)|`, so ε is measured to about 1e-15).

**Method.** Two tries; the first sum that meets tol is kept:

1. ``"aaa"``: a rational approximation of :math:`\hat K_\text{reg}(i\omega)` on the imaginary axis
   (``scipy.interpolate.AAA``), ω over :math:`[0.1/t_\text{max}, 10/t_\text{low}]`. When
   :math:`\hat K_\text{reg}` is rational with real poles <= 0 (an exponential bed: one pole, the
   Jeffreys exponential, recovered to 1e-15) AAA finds it exactly, and its poles and residues are
   the rates and weights. On the imaginary axis the approximation error is the time-domain L2
   error (Plancherel); on the positive real axis AAA's poles gave time-domain errors no better
   than 1e-6 for a Mittag-Leffler bed (measured). For a transform with a branch cut
   (Mittag-Leffler, tempered, Gamma) its poles are complex and this try is dropped.
2. ``"nnls+varpro"``: :math:`K_\text{reg}(t)` on 30 points per decade; a pool of rates
   log-spaced over :math:`[0.03/t_\text{max}, 10/t_\text{low}]`, together with the real negative
   poles of AAA on the positive real axis (where the spectral measure has sharp peaks: a rate of
   leaving the layer k = 1e4 against a bed law spread over decades stalled the log-spaced pools
   at 8e-4); non-negative least squares in the t-weighted norm (weights of the sign of
   :math:`K_\text{reg}`: a completely monotone fit, no cancellation), on pools of 2, 2.5, ... 10
   rates per decade in turn. Once the NNLS sum is within a factor 300 of tol, its rates are refined
   by variable projection (Golub & Pereyra 1973: Gauss-Newton on :math:`\ln a_i`, the weights
   eliminated by linear least squares, Kaufman's Jacobian), and then the least important terms are
   dropped, each drop refitted, while tol holds. The refined weights may change sign in places
   (measured :math:`\sum|w_i|/|\sum w_i| \le 4` over the table below: less than a digit of
   cancellation in the history sum). For the tempered kernel below at tol 1e-8: 23
   terms, where NNLS alone needed 50 and pivoted-QR selection from an 8-per-decade pool (how
   :mod:`memdiff.quadrature.soe` compresses) 43.

The fit runs with OpenBLAS on one thread (restored afterwards): it makes thousands of LAPACK calls
on matrices of about 500 x 30, and threading them on a busy machine was measured 12-30 times
slower (84 s against 6.9 s for one fit, 2 cores at load 5); one thread also makes the fit the
same in every process, so a resumed checkpoint rebuilds the same sum.

Measured (D = 1; ``error`` on the checking grid; "mpmath": the same norm at 5 random points
against 30-digit ``mpmath.invertlaplace`` of the closed-form transform; fit times on a 2-core Xeon
at load 3-4, about half that on an idle one):

===============================================  ==========  =====  =====  =======  =======  ======
kernel                                           lags        tol    terms  error    mpmath   fit
===============================================  ==========  =====  =====  =======  =======  ======
MobileImmobile(1, 2, Exponential(1/0.6))         [1e-6, 10]  1e-8   1      8.2e-16  1.5e-17  0.04 s
Tempered(1, 200, 0.6, 1e-3, 1)                   [1e-6, 1]   1e-6   15     5.6e-07  2.9e-07  3.0 s
Tempered(1, 200, 0.6, 1e-3, 1)                   [1e-6, 1]   1e-8   23     8.2e-09  8.0e-09  3.3 s
Tempered(1, 200, 0.6, 1e-3, 1)                   [1e-6, 1]   1e-10  61     6.1e-11  6.4e-12  1.1 s
HeavyTailed(1, 10, 0.3, 1)                       [1e-6, 1]   1e-8   18     7.9e-09  3.8e-09  2.0 s
HeavyTailed(1, 10, 0.5, 0.1)                     [1e-4, 1e2] 1e-8   24     9.8e-09  8.0e-09  4.3 s
HeavyTailed(1, 10, 0.5, 0.1)                     [1e-4, 1e2] 1e-10  49     8.4e-11  4.6e-11  1.9 s
HeavyTailed(1, 1e4, 0.9, 1e-2)                   [1e-5, 1]   1e-8   21     8.7e-09  6.5e-09  2.1 s
HeavyTailed(1, 1e4, 0.9, 1e-2)                   [1e-5, 1]   1e-10  refused (no sum of <= 100 terms)
MobileImmobile(1, 50, Gamma(0.5, 0.05))          [1e-6, 1]   1e-8   17     8.9e-09  7.6e-09  2.0 s
MobileImmobile(1, 50, Gamma(0.5, 0.05))          [1e-6, 1]   1e-10  37     2.9e-11  8.7e-12  0.5 s
MobileImmobile(1, 1e6, MittagLeffler(0.2, 1e-6)) [1e-3, 1]   1e-8   33     9.7e-09  4.4e-09  7.8 s
===============================================  ==========  =====  =====  =======  =======  ======

In the solver (``tests/test_fitted_sums.py``): second order (1.81, 1.85 on 50-200 steps) against
the exact semi-discrete solution, and the solution changes by about 0.1 tol max|c0| with tol.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.interpolate import AAA
from scipy.optimize import least_squares, nnls

from .. import _validate
from ..kernels import ExponentialSum, MemoryKernel

__all__ = ["FittedSum", "fit_exponential_sum", "fittable", "refusal", "DEFAULT_TOL", "MAX_TERMS"]

#: default tolerance of the error ε (see the module docstring)
DEFAULT_TOL = 1e-8
#: default largest number of terms
MAX_TERMS = 100
#: fitting points per decade of t, and independent checking points per decade
_FIT_PER_DECADE = 30
_CHECK_PER_DECADE = 200
#: decades below t_min searched for t_low
_MAX_DECADES_BELOW = 14
#: rates of the pool, per decade, tried in turn
_POOL_DENSITIES = (2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 8.0, 10.0)
#: the pool's rates span [_POOL_LOW / t_max, _POOL_HIGH / t_low]
_POOL_LOW = 0.03
_POOL_HIGH = 10.0
#: refine the rates by variable projection when the NNLS error is within this factor of tol
_VARPRO_WITHIN = 300.0
_VARPRO_EVALUATIONS = 200
#: then drop terms (at most this many refits), each refit with at most this many evaluations
_PRUNE_STEPS = 24
_PRUNE_EVALUATIONS = 60
#: AAA: sampling points per decade of ω, most support points, relative tolerance, and how real
#: a pole must be (|Im p| <= this * |p|) to be taken as a rate
_AAA_PER_DECADE = 100
_AAA_MAX_TERMS = 24
_AAA_RTOL = 1e-13
_AAA_REAL = 1e-8
#: AAA on the positive real axis, for extra rates of the pools: relative tolerances and most support points
_AAA_REAL_AXIS_RTOLS = (1e-8, 1e-10, 1e-12)
_AAA_REAL_AXIS_TERMS = 60
#: NNLS sums of up to this many times max_terms are refined and pruned (the result must have <= max_terms)
_PRUNABLE = 2


@dataclass(frozen=True)
class FittedSum:
    r"""A fitted exponential sum :math:`K_\text{reg}(t) \approx \sum_i w_i e^{-a_i t}` on ``[t_min, t_max]``.

    Attributes
    ----------
    sum : ExponentialSum
        The weights :math:`w_i` and rates :math:`a_i \ge 0` (ascending), read-only.
    error : float
        The measured :math:`\max_t t|\Delta K(t)|/D_s` over an independent log grid of
        ``[t_low, t_max]`` (200 points per decade), <= ``tol`` (module docstring).
    t_min, t_max : float
        The window asked for (lags of the run: smallest step, end time).
    tol : float
        The tolerance asked for.
    method : str
        ``"aaa"`` (exact rational transform), ``"nnls"`` or ``"nnls+varpro"``; ``"none"`` for a
        kernel without regular part.
    t_low : float
        Where the fitted and checked window starts (<= ``t_min``).
    scale : float
        :math:`D_s = D_\text{loc} + \int_0^{t_\text{max}}|K_\text{reg}|`.
    """

    sum: ExponentialSum
    error: float
    t_min: float
    t_max: float
    tol: float
    method: str
    t_low: float
    scale: float

    @property
    def n_terms(self) -> int:
        return int(self.sum.weights.size)

    @property
    def weights(self) -> np.ndarray:
        return self.sum.weights

    @property
    def rates(self) -> np.ndarray:
        return self.sum.rates

    def __call__(self, t) -> np.ndarray:
        return self.sum(t)


def fittable(kernel) -> bool:
    """Whether :func:`fit_exponential_sum` takes ``kernel``: it has a Laplace transform, no exact
    exponential sum, no Riemann-Liouville form, a regular part integrable at 0, and a transform
    that is not delayed (``laplace_delayed``: bed laws that are not completely monotone)."""
    return (isinstance(kernel, MemoryKernel) and kernel.has_laplace and kernel.exponential_sum() is None
            and kernel.riemann_liouville is None and bool(kernel.integrable)
            and not bool(getattr(kernel, "laplace_delayed", False)))


def fit_exponential_sum(kernel, t_min, t_max, *, tol=DEFAULT_TOL, max_terms=MAX_TERMS) -> FittedSum:
    r"""A short sum of real exponentials for the regular part of ``kernel`` on the lags ``[t_min, t_max]``.

    Parameters
    ----------
    kernel : MemoryKernel
        With :meth:`~memdiff.kernels.MemoryKernel.laplace` and no exact exponential sum, not
        ``laplace_delayed`` (:func:`fittable`); its :meth:`~memdiff.kernels.MemoryKernel.regular`
        (numerical inversion for the renewal kernels) is the reference the sum is checked against.
    t_min, t_max : float
        The lags, ``0 < t_min < t_max``: the smallest step and the end of a run.
    tol : float
        Largest error ε, in (0, 1); default 1e-8. ε is :math:`\max_t t|\Delta K(t)|/D_s`, so the
        memory flux changes by at most ε(1 + ln(t/t_low)) of the largest flux (module docstring).
    max_terms : int
        Largest number of terms (default 100).

    Returns
    -------
    FittedSum
        With the measured ``error`` <= ``tol`` (cached: the same arguments return the same object).

    Raises
    ------
    ValueError
        Bad arguments; a kernel that :func:`fittable` refuses; or no sum of at most ``max_terms``
        real exponentials meets ``tol`` (the message says so and names scheme ``"product"``).

    Examples
    --------
    >>> from memdiff import kernels, residence
    >>> fit = fit_exponential_sum(kernels.MobileImmobile(1.0, 2.0, residence.Exponential(1 / 0.6)), 1e-4, 10.0)
    >>> fit.method, fit.n_terms, [round(float(x), 10) for x in (fit.weights[0], fit.rates[0])]
    ('aaa', 1, [-2.0, 2.6])
    """
    if not isinstance(kernel, MemoryKernel):
        raise TypeError(f"kernel must be a memdiff.kernels.MemoryKernel, got {kernel!r}")
    t_min = _validate.positive("t_min", t_min)
    t_max = _validate.positive("t_max", t_max)
    if not t_min < t_max:
        raise ValueError(f"t_min must be < t_max = {t_max:g}, got {t_min!r}")
    tol = _validate.in_interval("tol", tol, 0.0, 1.0)
    max_terms = _validate.positive_int("max_terms", max_terms)
    why = refusal(kernel)
    if why is not None:
        raise ValueError(why)
    try:
        hash(kernel)
    except TypeError:  # a kernel holding arrays (e.g. an empirical law): fitted afresh every time
        with _one_blas_thread():
            return _fit(kernel, t_min, t_max, tol, max_terms)
    return _fit_cached(kernel, t_min, t_max, tol, max_terms)


def refusal(kernel) -> str | None:
    """Why :func:`fit_exponential_sum` refuses ``kernel`` before trying (None: it tries)."""
    if fittable(kernel):
        return None
    if not isinstance(kernel, MemoryKernel):
        return f"{kernel!r} is not a memdiff.kernels.MemoryKernel"
    if kernel.exponential_sum() is not None:
        return f"kernel {kernel!r} has an exact exponential sum (kernel.exponential_sum()): nothing to fit"
    if kernel.riemann_liouville is not None:
        return (f"kernel {kernel!r} is a Riemann-Liouville power law: use scheme 'soe' (its own sum of exponentials) "
                "or 'l1'")
    if not kernel.has_laplace:
        return (f"kernel {type(kernel).__name__} has no Laplace transform (MemoryKernel.laplace): sums are fitted to "
                "kernels known by their transform; use scheme 'product'")
    if not kernel.integrable:
        return (f"kernel {kernel!r}: its regular part is not integrable at 0, so no bounded sum of exponentials "
                "approximates it")
    return (f"kernel {kernel!r} has a delayed transform (laplace_delayed: a bed law that is not completely monotone, "
            "with atoms or bounded support or of Gamma shape > 1): its regular part has kinks at multiples of a delay "
            "or oscillates (complex poles), which no short sum of real exponentials follows; use scheme 'product'")


@lru_cache(maxsize=64)
def _fit_cached(kernel, t_min, t_max, tol, max_terms) -> FittedSum:
    with _one_blas_thread():
        return _fit(kernel, t_min, t_max, tol, max_terms)


def _one_blas_thread():
    """BLAS on one thread while the fit runs (``threadpoolctl``; previous limits restored on exit).

    The fit makes a few thousand LAPACK calls on matrices of about 700 x 30, and OpenBLAS threads
    them: measured 84 s against 6.9 s on one thread for the same fit (Tempered kernel, tol 1e-8,
    2 cores with a load of 5). One thread also makes the fit the same in every process, which a
    checkpointed run's resume relies on."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def _log_grid(lo: float, hi: float, per_decade: int, offset: float = 0.0) -> np.ndarray:
    """``per_decade`` points per decade on [lo, hi], both ends included; ``offset`` (a fraction of
    the spacing) moves the interior points, so that a checking grid shares none with the fitting grid."""
    decades = math.log10(hi / lo)
    n = max(int(math.ceil(per_decade * decades)), 8)
    x = np.linspace(math.log10(lo), math.log10(hi), n + 1)
    x[1:-1] += offset * (x[1] - x[0])
    return 10.0**x


def _regular(kernel, t: np.ndarray) -> np.ndarray:
    values = np.asarray(kernel.regular(t), dtype=float)
    if values.shape != t.shape or not np.all(np.isfinite(values)):
        raise ValueError(f"kernel {kernel!r}: regular(t) is not finite on [{t.min():g}, {t.max():g}]")
    return values


def _transform(kernel):
    """:math:`\\hat K_\\text{reg}(s)`: the kernel's ``laplace_regular`` if it has one, else laplace(s) - D_loc."""
    own = getattr(kernel, "laplace_regular", None)
    if callable(own):
        return own
    local = float(kernel.local_diffusivity)
    return lambda s: np.asarray(kernel.laplace(s), dtype=complex) - local


def _scale(kernel, t: np.ndarray, y: np.ndarray) -> float:
    """D_loc + the integral of |K_reg| over [0, t[-1]]: trapezoids in ln t, and t[0]|K(t[0])| below."""
    f = t * np.abs(y)
    integral = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(np.log(t)))) + float(f[0])
    return abs(float(kernel.local_diffusivity)) + integral


def _window(kernel, t_min: float, t_max: float, tol: float) -> tuple[float, float]:
    """``(t_low, D_s)``: t_low is t_min times the first power of ten 10^-j (j >= 0) at which
    2 t |K_reg(t)| <= tol D_s."""
    coarse = _log_grid(t_min, t_max, 10)
    scale = _scale(kernel, coarse, _regular(kernel, coarse))
    if scale == 0.0:
        return t_min, 0.0
    below = t_min * 10.0 ** -np.arange(_MAX_DECADES_BELOW + 1)
    below = below[below >= 1e-100]  # the inversions' time range
    k_below = _regular(kernel, below)
    ok = np.flatnonzero(2.0 * below * np.abs(k_below) <= tol * scale)
    t_low = float(below[ok[0]]) if ok.size else float(below[-1])
    return t_low, scale


def _fit(kernel, t_min: float, t_max: float, tol: float, max_terms: int) -> FittedSum:
    t_low, scale = _window(kernel, t_min, t_max, tol)
    t = _log_grid(t_low, t_max, _FIT_PER_DECADE)
    t_check = _log_grid(t_low, t_max, _CHECK_PER_DECADE, offset=0.5 * (math.sqrt(5.0) - 1.0))
    y, y_check = _regular(kernel, t), _regular(kernel, t_check)
    scale = _scale(kernel, t, y)
    if scale == 0.0 or not np.any(y):
        return _result(np.zeros(0), np.zeros(0), 0.0, t_min, t_max, tol, "none", t_low, max(scale, 0.0))

    def error(rates, weights):
        fit = np.exp(-np.multiply.outer(t_check, rates)) @ weights
        return float(np.max(t_check * np.abs(fit - y_check))) / scale

    tries = []
    aaa = _aaa_sum(_transform(kernel), t_low, t_max, max_terms)
    if aaa is not None:
        tries.append((*aaa, error(*aaa), "aaa"))
        if tries[-1][2] <= tol:
            return _result(*tries[-1], t_min, t_max, tol, t_low, scale)
    found = _nnls_sum(t, y, error, tol, max_terms, t_low, t_max, tries,
                      _real_axis_poles(_transform(kernel), t_low, t_max))
    if found is not None:
        return _result(*found, t_min, t_max, tol, t_low, scale)
    best = min(tries, key=lambda x: x[2]) if tries else None
    detail = "no try stayed within the term limit"
    if best is not None:
        n = best[0].size
        detail = f"the closest, {n} term{'' if n == 1 else 's'} ({best[3]}), has error {best[2]:.2g}"
    raise ValueError(
        f"no sum of at most {max_terms} real exponentials meets tol={tol:g} for kernel {kernel!r} on the lags "
        f"[{t_min:g}, {t_max:g}] ({detail}): short sums exist when -K_reg is completely monotone (completely "
        "monotone bed laws), and this regular part is not, or needs more terms (complex poles, oscillation, or "
        "a tol below what its values resolve). Use scheme 'product', or a larger tol or max_terms")


def _result(rates, weights, err, method, t_min, t_max, tol, t_low, scale) -> FittedSum:
    order = np.argsort(rates, kind="stable")
    es = ExponentialSum(np.asarray(weights, dtype=float)[order], np.asarray(rates, dtype=float)[order])
    es.weights.setflags(write=False)  # instances are cached and shared
    es.rates.setflags(write=False)
    return FittedSum(es, float(err), t_min, t_max, tol, method, t_low, float(scale))


def _aaa_sum(F, t_low: float, t_max: float, max_terms: int):
    """Rates and weights from AAA on the imaginary axis, if all its poles are real and <= 0; else None."""
    omega = _log_grid(0.1 / t_max, 10.0 / t_low, _AAA_PER_DECADE)
    z = np.concatenate([1j * omega, -1j * omega])
    values = np.asarray(F(z), dtype=complex)
    if values.shape != z.shape or not np.all(np.isfinite(values)):
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "rtol not achieved": a transform that is not rational, dropped below
        try:
            r = AAA(z, values, rtol=_AAA_RTOL, max_terms=min(max_terms, _AAA_MAX_TERMS) + 1)
        except (ValueError, np.linalg.LinAlgError):
            return None
        if r.errors[-1] > 1e3 * _AAA_RTOL * np.max(np.abs(values)):
            return None  # did not converge: not a low-degree rational function
        poles, residues = r.poles(), r.residues()
    if poles.size == 0 or poles.size > max_terms:
        return None
    real = np.abs(poles.imag) <= _AAA_REAL * np.abs(poles)
    if not np.all(real & (poles.real <= 0.0)):
        return None
    return -poles.real, residues.real


def _nnls_sum(t, y, error, tol, max_terms, t_low, t_max, tries, extra_rates):
    """Non-negative least squares on pools of log-spaced rates (and ``extra_rates``), refined by
    variable projection and pruned; the first sum of at most ``max_terms`` terms that meets tol, or None."""
    big = np.argmax(t * np.abs(y))
    sign = 1.0 if y[big] > 0 else -1.0
    b = sign * t * y
    lo, hi = _POOL_LOW / t_max, _POOL_HIGH / t_low
    decades = math.log10(hi / lo)
    extra = extra_rates[(extra_rates > lo / 3.0) & (extra_rates < 3.0 * hi)]
    for density in _POOL_DENSITIES:
        pool = np.union1d(np.logspace(math.log10(lo), math.log10(hi), int(math.ceil(density * decades)) + 1), extra)
        A = np.exp(-np.multiply.outer(t, pool)) * t[:, None]
        try:  # (unit columns were tried: the same sums, and no convergence in maxiter for pools of 8 per decade)
            w, _ = nnls(A, b, maxiter=50 * pool.size)
        except RuntimeError:  # no convergence in maxiter: try the next pool
            continue
        keep = w > 0
        if keep.sum() > _PRUNABLE * max_terms:
            break
        rates, weights = pool[keep], sign * w[keep]
        err = error(rates, weights)
        found = None
        tries.append((rates, weights, err, "nnls"))
        if err <= tol:
            found = _prune(t, y, tries[-1], error, tol, lo / 3.0, hi * 3.0)
        elif err <= _VARPRO_WITHIN * tol:
            vp = _varpro(t, y, rates, lo / 3.0, hi * 3.0)
            if vp is not None:
                tries.append((*vp, error(*vp), "nnls+varpro"))
                if tries[-1][2] <= tol:
                    found = _prune(t, y, tries[-1], error, tol, lo / 3.0, hi * 3.0)
        if found is not None:
            if found[0].size <= max_terms:
                return found
            tries.append(found)
    return None


def _real_axis_poles(F, t_low: float, t_max: float) -> np.ndarray:
    r"""The real negative poles, as rates, of AAA on :math:`\hat K_\text{reg}` sampled on the positive real
    axis: where the kernel's spectral measure has atoms or sharp peaks (a rate of leaving the layer
    k = 1e4 against a bed law spread over decades), which a log-spaced pool resolves only with
    thousands of rates. Added to every pool: for HeavyTailed(1, 1e4, 0.9, 1e-2) on [1e-5, 1] NNLS
    then reaches 7e-9 with 47 terms where the pool alone stalls at 8e-4."""
    s = _log_grid(0.1 / t_max, 10.0 / t_low, _AAA_PER_DECADE)
    values = np.asarray(F(s.astype(complex)), dtype=complex).real
    if values.shape != s.shape or not np.all(np.isfinite(values)):
        return np.zeros(0)
    rates = []
    for rtol in _AAA_REAL_AXIS_RTOLS:  # approximants of several degrees put their poles at different rates
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                poles = AAA(s, values, rtol=rtol, max_terms=_AAA_REAL_AXIS_TERMS).poles()
            except (ValueError, np.linalg.LinAlgError):
                continue
        keep = (np.abs(poles.imag) <= 1e-6 * np.abs(poles)) & (poles.real < 0.0)
        rates.append(-poles.real[keep])
    return np.unique(np.concatenate(rates)) if rates else np.zeros(0)


def _prune(t, y, found, error, tol, lo, hi):
    """Drop the terms of least weight in the t-weighted norm, refit by variable projection, while tol holds.

    The pool's densities step by 25-50 %, and variable projection gains up to a factor 300, so the
    first sum that meets tol is often 10-100 times below it: measured 34 -> 17 terms (HeavyTailed(1,
    10, 0.3, 1), tol 1e-8, t in [1e-6, 1]). The number dropped at once doubles after each success
    and halves after each failure, so a sum of n terms takes about 2 log2(n) refits."""
    rates, weights, err, method = found
    drop = 1
    for _ in range(_PRUNE_STEPS):
        drop = min(drop, rates.size - 1)
        if drop < 1:
            break
        peak = np.clip(1.0 / rates, t[0], t[-1])
        importance = peak * np.abs(weights) * np.exp(-rates * peak)
        fewer = np.delete(rates, np.argsort(importance, kind="stable")[:drop])
        vp = _varpro(t, y, fewer, lo, hi, evaluations=_PRUNE_EVALUATIONS)
        e = error(*vp) if vp is not None else math.inf
        if e <= tol:
            rates, weights, err, method = vp[0], vp[1], e, "nnls+varpro"
            drop *= 2
        else:
            drop //= 2
    return rates, weights, err, method


def _varpro(t, y, rates, lo, hi, evaluations=None):
    r"""Rates and weights minimising :math:`\|t(\sum_i w_i e^{-a_i t} - y)\|_2` over :math:`x = \ln a`,
    the weights eliminated by linear least squares, from ``rates``; Kaufman's Jacobian."""
    b = t * y
    last = {}

    def solve(x):
        if last.get("x") is not None and np.array_equal(last["x"], x):
            return last["value"]  # least_squares asks for the residual and the Jacobian at the same x
        a = np.exp(x)
        A = np.exp(-np.multiply.outer(t, a)) * t[:, None]
        Q, R = np.linalg.qr(A)
        w = np.linalg.lstsq(R, Q.T @ b, rcond=None)[0]
        last["x"], last["value"] = x.copy(), (a, A, Q, w)
        return a, A, Q, w

    def residual(x):
        _, A, _, w = solve(x)
        return A @ w - b

    def jacobian(x):
        a, A, Q, w = solve(x)
        V = -A * np.multiply.outer(t, a) * w  # d(A w)/d ln a_i
        return V - Q @ (Q.T @ V)

    lb, ub = math.log(lo), math.log(hi)
    x0 = np.clip(np.log(rates), lb + 1e-9, ub - 1e-9)
    with np.errstate(all="ignore"):
        try:
            res = least_squares(residual, x0, jac=jacobian, bounds=(lb, ub), method="trf", x_scale="jac",
                                max_nfev=evaluations or _VARPRO_EVALUATIONS, xtol=1e-12, ftol=1e-14, gtol=1e-14)
        except (ValueError, np.linalg.LinAlgError):
            return None
        a, _, _, w = solve(res.x)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(w))):
        return None
    return a, w
