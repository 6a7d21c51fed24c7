r"""Scaling analysis of MSD curves: local exponents, power-law fits, and the closed forms
of the three models on the infinite line (DESIGN §4):

.. math::

    \text{Fickian: } 2Dt,\qquad
    \text{Jeffreys (mobile species): } 2D_F t + 2(D - D_F)\frac{1-e^{-at}}{a},\ a = k(1+\beta),
    \ D_F = \frac{D\beta}{1+\beta},\qquad
    \text{fractional: } \frac{2D_\alpha t^\alpha}{\Gamma(1+\alpha)}.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from .. import _validate
from ._closed import E1, FH, rate_times

__all__ = ["PowerLawFit", "fit_power_law", "fit_spreading", "wall_time", "local_exponent", "msd_fickian", "msd_fractional", "msd_jeffreys",
           "local_exponent_jeffreys", "msd_kernel"]


def msd_fickian(t, *, D) -> np.ndarray:
    """:math:`2Dt`."""
    with np.errstate(over="ignore"):  # an MSD beyond the double range is inf
        return 2.0 * _validate.positive("D", D) * _validate.nonnegative_times("t", t)


def msd_fractional(t, *, D_alpha, alpha) -> np.ndarray:
    r""":math:`2D_\alpha t^\alpha/\Gamma(1+\alpha)`, the MSD of Eq. (25) (``tfrac_de``) from a point source."""
    D_alpha = _validate.positive("D_alpha", D_alpha)
    alpha = _validate.in_interval("alpha", alpha, 0.0, 1.0, closed="right")
    with np.errstate(over="ignore", under="ignore"):  # an MSD beyond the double range is inf
        return 2.0 * D_alpha * (_validate.nonnegative_times("t", t) ** alpha / math.gamma(1.0 + alpha))


def msd_jeffreys(t, *, D, k, beta) -> np.ndarray:
    r"""MSD of the diffusing species for a point source tagged in equilibrium partition:
    :math:`2D_F t + 2(D-D_F)(1-e^{-at})/a`, :math:`a = k(1+\beta)`. It starts as :math:`2Dt` and
    ends as :math:`2D_F t + 2(D-D_F)/a`. The MSD of all tagged grains is exactly :math:`2D_F t`."""
    D, t, x, p, q = _jeffreys_args(t, D, k, beta)
    with np.errstate(over="ignore"):  # an MSD beyond the double range is inf
        return 2.0 * D * (t * (p + q * E1(x)))


def _jeffreys_args(t, D, k, beta):
    """Validated ``(D, t, x, p, q)``: x = k(1+β)t (inf where it overflows, 0 at t = 0),
    p = β/(1+β), q = 1/(1+β). In these terms MSD = 2Dt(p + q E1(x)): nothing cancels or
    overflows unless the MSD itself does."""
    D = _validate.positive("D", D)
    k = _validate.positive("k", k)
    beta = _validate.positive("beta", beta)
    t = _validate.nonnegative_times("t", t)
    return D, t, rate_times(k * (1.0 + beta), t), beta / (1.0 + beta), 1.0 / (1.0 + beta)


def msd_kernel(kernel, t) -> np.ndarray:
    r"""MSD from a point source on the infinite line under any memory kernel.

    Multiplying the conservation law by z² and integrating by parts twice gives
    :math:`d\,\mathrm{MSD}/dt = 2\int_0^t K`, with half the delta inside [0, t], so

    .. math::

        \mathrm{MSD}(t) = 2D_\text{loc}\,t + 2\int_0^t (t-s)\,K_\text{reg}(s)\,ds .

    Closed forms for exponential sums (:math:`\sum_i w_i t^2 F(a_i t)`,
    :math:`F(x) = (x-1+e^{-x})/x^2`) and Riemann-Liouville kernels
    (:func:`msd_fractional`); the numerical inverse Laplace transform of :math:`2\hat K(s)/s^2`
    for kernels with :meth:`~memdiff.kernels.MemoryKernel.laplace` (the renewal kernels of
    :mod:`memdiff.kernels.renewal`: the MSD of the mobile grains at equilibrium); adaptive
    quadrature (``scipy.integrate.quad``) otherwise.
    For :class:`~memdiff.kernels.Jeffreys` it is :func:`msd_jeffreys`. A kernel with a
    ``time_change`` :math:`\theta(t)` (the heat equation of unit diffusivity on the clock θ)
    has :math:`\mathrm{MSD} = 2\theta(t)`, checked first.
    """
    from scipy.integrate import quad

    from ..kernels import Fickian, Jeffreys, MemoryKernel

    if not isinstance(kernel, MemoryKernel):
        raise TypeError(f"kernel must be a MemoryKernel, got {kernel!r}")
    t = _validate.nonnegative_times("t", t)
    clock = getattr(kernel, "time_change", None)  # first: such a kernel's other methods do not describe its flux
    if clock is not None:
        with np.errstate(over="ignore"):  # an MSD beyond the double range is inf
            return 2.0 * np.broadcast_to(np.asarray(clock(t), dtype=float), t.shape).copy()
    if type(kernel) is Jeffreys:  # D_loc + sum w/a = D_F cancels for small beta: use the closed form
        return msd_jeffreys(t, D=kernel.D, k=kernel.k, beta=kernel.beta)
    if type(kernel) is Fickian:
        return msd_fickian(t, D=kernel.D)
    rl = kernel.riemann_liouville
    if rl is not None:
        return msd_fractional(t, D_alpha=rl.D_alpha, alpha=rl.alpha)
    out = 2.0 * kernel.local_diffusivity * t
    es = kernel.exponential_sum()
    if es is not None:
        # t^2 F(a t) = t phi0 with phi0 = (1 - 1/x)/a once x = a t > 700 (x may overflow to inf)
        x = rate_times(es.rates, np.asarray(t, dtype=float)[..., None])
        F, _ = FH(x)
        big = x > 700.0
        a = np.where(big, es.rates, 1.0)
        tF = np.where(big, (1.0 - 1.0 / np.where(big, x, 1.0)) / a, np.asarray(t, dtype=float)[..., None] * F)
        with np.errstate(over="ignore"):
            return out + 2.0 * t * (tF @ es.weights)
    if kernel.has_laplace:
        # the inverse transform of 2 K^(s)/s^2 (memdiff.exact.invert_laplace); MSD(0) = 0
        from ..exact import invert_laplace

        flat = np.atleast_1d(t).ravel()
        msd = np.zeros(flat.shape)
        pos = flat > 0
        if np.any(pos):
            msd[pos] = invert_laplace(lambda s: 2.0 * kernel.laplace(s) / s**2, flat[pos],
                                      delayed=getattr(kernel, "laplace_delayed", False))
        return msd.reshape(t.shape)
    if not kernel.integrable:
        raise ValueError(f"kernel {kernel!r} is neither integrable at 0 nor a Riemann-Liouville kernel")
    flat = np.atleast_1d(t)
    mem = np.array([quad(lambda s, ti=ti: (ti - s) * float(kernel.regular(s)), 0.0, ti, limit=200)[0]
                    for ti in flat.ravel()]).reshape(flat.shape)
    return out + 2.0 * mem.reshape(t.shape)


def local_exponent_jeffreys(t, *, D, k, beta) -> np.ndarray:
    r"""The exact :math:`d\ln\mathrm{MSD}/d\ln t` of :func:`msd_jeffreys`."""
    _, t, x, p, q = _jeffreys_args(t, D, k, beta)
    # t MSD'(t) / MSD(t) = (p + q e^{-x}) / (p + q E1(x)): 1 at t = 0, no 0/0 or inf/inf
    return (p + q * np.exp(-x)) / (p + q * E1(x))


def local_exponent(t, msd, *, window=5) -> np.ndarray:
    r""":math:`d\ln\mathrm{MSD}/d\ln t` by local least squares in log-log space.

    Each point's slope is the least-squares line through the ``window`` nearest points
    (by index; shrinking at the ends), so uniform and log-spaced t both work and
    noise is averaged. ``window=3`` is the centred difference on a non-uniform grid.
    Points with t <= 0 or MSD <= 0 give NaN.
    """
    t = _validate.real_array("t", t, ndim=(1,))
    m = _validate.real_array("msd", msd, ndim=(1,))
    if t.shape != m.shape:
        raise ValueError(f"t and msd must have the same shape, got {t.shape} and {m.shape}")
    window = _validate.positive_int("window", window, minimum=3)
    ok = (t > 0) & (m > 0)
    out = np.full(t.shape, np.nan)
    x = np.log(t[ok])
    y = np.log(m[ok])
    n = x.size
    h = window // 2
    for i in range(n):
        lo, hi = max(0, i - h), min(n, i + h + 1)
        if hi - lo < 2:
            continue
        xs, ys = x[lo:hi], y[lo:hi]
        xm = xs - xs.mean()
        out[np.flatnonzero(ok)[i]] = (xm @ (ys - ys.mean())) / (xm @ xm)
    return out


@dataclass(frozen=True)
class PowerLawFit:
    r"""``quantity`` ≈ ``prefactor`` · t^``exponent`` over [``t_min``, ``t_max``] (least squares in log-log).

    ``stderr`` is the standard error of the exponent from the residuals (it assumes
    independent log-errors of equal size); ``n_points`` the points used; ``quantity``
    what was fitted: ``"spreading"`` (:math:`\sigma^2(t)-\sigma^2(0)`, the quantity a tracer
    experiment reports) or ``"msd"`` (whatever curve was handed to :func:`fit_power_law`);
    ``weighting`` how samples count: ``"log-time"`` (by their share of ln t: every decade of the
    window counts equally) or ``"points"`` (each sample once).
    """

    exponent: float
    prefactor: float
    stderr: float
    n_points: int
    t_min: float
    t_max: float
    quantity: str = "msd"
    weighting: str = "points"

    def __call__(self, t) -> np.ndarray:
        return self.prefactor * np.asarray(t, dtype=float) ** self.exponent

    def __iter__(self):
        """Unpacks as ``exponent, stderr``."""
        return iter((self.exponent, self.stderr))

    def __str__(self) -> str:
        return (f"{self.quantity} ~ t^{self.exponent:.4f} +- {self.stderr:.4f} over [{self.t_min:g}, {self.t_max:g}] "
                f"({self.n_points} points, prefactor {self.prefactor:.6g})")


def _window(t, y, name, t_min, t_max):
    t = _validate.real_array("t", t, ndim=(1,))
    y = _validate.real_array(name, y, ndim=(1,))
    if t.shape != y.shape:
        raise ValueError(f"t and {name} must have the same shape, got {t.shape} and {y.shape}")
    t_min = _validate.positive("t_min", t_min)
    t_max = _validate.positive("t_max", t_max)
    if not t_min < t_max:
        raise ValueError(f"t_min must be < t_max = {t_max:g}, got {t_min!r}")
    sel = (t >= t_min) & (t <= t_max)
    if sel.sum() < 3:
        raise ValueError(f"the window [{t_min:g}, {t_max:g}] holds {int(sel.sum())} points; at least 3 are needed")
    if np.any(y[sel] <= 0):
        raise ValueError(f"{name} must be > 0 in the fit window [{t_min:g}, {t_max:g}] (a power law is fitted in log-log)")
    return t, y, t_min, t_max, sel


WEIGHTINGS = ("log-time", "points")


def _loglog_fit(t, y, sel, t_min, t_max, quantity, weighting="points") -> PowerLawFit:
    """Least squares of ln y on ln t. ``"points"``: every sample counts once. ``"log-time"``:
    each sample counts by its share of ln t (trapezoid weights), so every decade of the window
    counts equally however densely it was sampled (the continuous fit over [ln t_min, ln t_max])."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting must be one of {', '.join(map(repr, WEIGHTINGS))}, got {weighting!r}")
    x, y = np.log(t[sel]), np.log(y[sel])
    n = x.size
    if weighting == "points":
        w = np.ones(n)
    else:
        gaps = np.diff(x)
        w = np.r_[gaps[0], gaps[:-1] + gaps[1:], gaps[-1]] / 2.0
    xm = x - (w @ x) / w.sum()
    sxx = float(w @ xm**2)
    slope = float((w * xm) @ y) / sxx
    intercept = float(w @ (y - slope * x)) / w.sum()
    resid = y - (slope * x + intercept)
    # residual variance per sample, and the variance of the weighted slope for i.i.d. log-errors
    s2 = float(w @ resid**2) / w.sum() * n / (n - 2) if n > 2 else 0.0
    var = s2 * float((w * xm) @ (w * xm)) / sxx**2
    return PowerLawFit(exponent=slope, prefactor=float(np.exp(intercept)), stderr=math.sqrt(var),
                       n_points=int(n), t_min=t_min, t_max=t_max, quantity=quantity, weighting=weighting)


def fit_power_law(t, msd, *, t_min, t_max, weighting="points") -> PowerLawFit:
    """Fit ``msd = A t^γ`` on the window ``t_min <= t <= t_max``, as handed in.

    ``weighting="points"`` (ordinary least squares in log-log) or ``"log-time"`` (see
    :func:`fit_spreading`).

    This fits the curve it is given. For the exponent of a band's spreading use
    :func:`fit_spreading`: the raw variance of a band of half-width ℓ contains its initial
    variance ℓ²/3 (which flattens the early exponent) and saturates at the walls.
    """
    t, m, t_min, t_max, sel = _window(t, msd, "msd", t_min, t_max)
    return _loglog_fit(t, m, sel, t_min, t_max, "msd", weighting)


#: The walls take over where the spreading exceeds this fraction of the uniform variance L²/3.
WALL_FRACTION = 0.1
#: The spreading σ²(t) − σ²(0) is trusted where it exceeds this many ulps of σ²(0).
ROUNDING_ULPS = 1e4


def wall_time(t, spreading, *, L) -> float | None:
    r"""The first time at which ``spreading`` exceeds :data:`WALL_FRACTION` · L²/3 (log-log
    interpolation between samples, linear from t = 0), or None if it never does: from there on the walls, not the
    memory, set the shape of the curve."""
    t = _validate.real_array("t", t, ndim=(1,))
    s = _validate.real_array("spreading", spreading, ndim=(1,))
    L = _validate.positive("L", L)
    level = WALL_FRACTION * L**2 / 3.0
    above = np.flatnonzero(s > level)
    if above.size == 0:
        return None
    i = int(above[0])
    if i == 0:
        return float(t[0])
    if s[i - 1] <= 0 or t[i - 1] <= 0:  # from the start (spreading 0 at t = 0): linear
        return float(t[i - 1] + (level - s[i - 1]) / (s[i] - s[i - 1]) * (t[i] - t[i - 1]))
    w = (math.log(level) - math.log(s[i - 1])) / (math.log(s[i]) - math.log(s[i - 1]))
    return float(math.exp(math.log(t[i - 1]) + w * (math.log(t[i]) - math.log(t[i - 1]))))


def fit_spreading(t, spreading, *, t_min, t_max, L=None, initial_variance=None, weighting="log-time") -> PowerLawFit:
    r"""The spreading exponent: fit :math:`\sigma^2(t)-\sigma^2(0) = A t^\gamma` on [``t_min``, ``t_max``].

    Parameters
    ----------
    t, spreading : array_like, shape (n_t,)
        Times and the spreading :math:`\sigma^2(t)-\sigma^2(0)` (e.g. ``Solution.spreading()``).
    t_min, t_max : float
        The observation window, 0 < t_min < t_max.
    L : float, optional
        Half-length of the tumbler. When given, a window that reaches the walls (spreading above
        0.1·L²/3 at its end) warns, naming the time where the walls take over.
    initial_variance : float, optional
        :math:`\sigma^2(0)`. When given, a window that starts where the spreading is within
        rounding of it (below 10⁴ ulps of σ²(0): the difference then carries a relative
        rounding error above about 10⁻⁴) warns.

    Returns
    -------
    PowerLawFit
        With ``quantity == "spreading"``.

    Warns
    -----
    RuntimeWarning
        Once per call, for either condition above.
    """
    t, s, t_min, t_max, sel = _window(t, spreading, "spreading", t_min, t_max)
    problems = []
    if L is not None:
        L = _validate.positive("L", L)
        t_w = wall_time(t, s, L=L)
        end = float(s[sel][-1])
        if end > WALL_FRACTION * L**2 / 3.0:
            problems.append(f"the fit window [{t_min:g}, {t_max:g}] reaches the walls: the spreading passes "
                            f"{WALL_FRACTION:g}*L^2/3 = {WALL_FRACTION * L**2 / 3.0:.4g} at t = {t_w:.4g}, where the walls take over")
    if initial_variance is not None:
        v0 = _validate.real_scalar("initial_variance", initial_variance)
        floor = ROUNDING_ULPS * np.spacing(abs(v0))
        start = float(s[sel][0])
        if start < floor:
            problems.append(f"the fit window starts at t = {float(t[sel][0]):.4g}, where the spreading {start:.3g} is within "
                            f"rounding of the initial variance {v0:.6g} (below {floor:.3g})")
    if problems:
        warnings.warn("; ".join(problems), RuntimeWarning, stacklevel=2)
    return _loglog_fit(t, s, sel, t_min, t_max, "spreading", weighting)
