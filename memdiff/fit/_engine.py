r"""The least-squares engine shared by :func:`fit_msd` and :func:`fit_profiles`.

With data y, model f(θ) and Gaussian errors of covariance Σ (``sigma``), the fit minimises
:math:`\|L^{-1}(y - f(\theta))\|^2`, :math:`\Sigma = LL^T`. Without ``sigma`` the errors are
taken independent with one unknown level, estimated by maximum likelihood. In
``scale="log"`` the residuals are :math:`\log y - \log f` and Σ is carried over by the
delta method (:math:`\Sigma_{ij}/(y_iy_j)`); the log-likelihood reported is still that of
y itself (the Jacobian :math:`-\sum\log y_i` is included), so AIC and BIC compare across
scales. The optimiser works in unbounded variables (log for positive parameters, logit
for intervals); the covariance is carried back by the chain rule.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.linalg import cho_factor, solve_triangular
from scipy.optimize import least_squares

from ._models import Model, check_start, to_internal, to_natural
from ._result import FitResult, frozen_mapping, information

SCALES = ("linear", "log")


class _Whitener:
    """Applies :math:`L^{-1}` for the error model; ``logdet`` is :math:`\\log\\det\\Sigma`."""

    def __init__(self, sigma, y, scale, labels=None):
        n = y.size
        self.known = sigma is not None
        self.std = None  # the marginal standard errors in the fitted scale, for z-scores
        if sigma is None:
            self.apply = lambda r: r
            self.logdet = 0.0
            return
        s = np.asarray(sigma, dtype=float)
        if not np.all(np.isfinite(s)):
            raise ValueError("sigma must be finite")
        if y.ndim == 1 and s.ndim == 2 and s.shape == (n, n) and n > 1:
            cov = s / np.outer(y, y) if scale == "log" else s
            # decided on the correlation matrix: the blocks of a joint covariance carry different units
            # (an MSD in m^2 beside a dimensionless alpha2), which must not make either look singular
            d = np.sqrt(np.abs(np.diag(cov)))
            if not np.all(d > 0):
                raise ValueError(f"sigma, given as a covariance matrix, has a zero variance at "
                                 f"{_names(labels, np.flatnonzero(~(d > 0)))}: that point cannot be weighted")
            corr = cov / np.outer(d, d)
            try:
                low, _ = cho_factor(corr, lower=True)
                # a pivot this small is a direction without variance that rounding let through
                if float(np.min(np.diag(low))) ** 2 < SINGULAR_BELOW:
                    raise np.linalg.LinAlgError
            except np.linalg.LinAlgError:
                low = _regularised_factor(corr, labels)
            low = np.tril(low) * d[:, None]
            self.std = np.sqrt(np.diag(cov))
            self.apply = lambda r: solve_triangular(low, r, lower=True)
            self.logdet = 2.0 * float(np.log(np.diag(low)).sum())
            return
        try:
            s = np.broadcast_to(s, y.shape).astype(float).ravel()
        except ValueError:
            raise ValueError(f"sigma must be a scalar, an array of the data's shape {y.shape} or a "
                             f"({n}, {n}) covariance matrix, got shape {np.shape(sigma)}") from None
        if np.any(s <= 0):
            raise ValueError(f"sigma must be > 0, got {float(s[s <= 0][0])!r}")
        if scale == "log":
            s = s / np.abs(y).ravel()
        self.std = s
        inv = 1.0 / s
        self.apply = lambda r: r * inv
        self.logdet = 2.0 * float(np.log(s).sum())


#: with more starts than this, each is screened by SCREEN_NFEV iterations and the best SCREEN_KEEP are refined
SCREEN_ABOVE, SCREEN_NFEV, SCREEN_KEEP = 3, 8, 2

#: eigenvalues of a covariance below this fraction of the largest are raised to it (with a warning)
SINGULAR_BELOW = 1e-12


def _regularised_factor(cov, labels):
    """A Cholesky factor of ``cov`` after raising its eigenvalues below ``SINGULAR_BELOW`` times the
    largest to that level, with a warning naming the data points of the lost directions; a matrix
    that is not symmetric, or clearly indefinite, is refused."""
    n = cov.shape[0]
    if not np.allclose(cov, cov.T, rtol=1e-10, atol=0.0):
        raise ValueError("sigma, given as a covariance matrix, must be symmetric positive definite (it is not symmetric)")
    lam, vec = np.linalg.eigh(0.5 * (cov + cov.T))
    top = float(lam[-1])
    if not top > 0.0:
        raise ValueError("sigma, given as a covariance matrix, must be symmetric positive definite (it is zero or "
                         "negative definite)")
    if lam[0] < -1e-8 * top:
        raise ValueError(f"sigma, given as a covariance matrix, must be symmetric positive definite (smallest "
                         f"eigenvalue {lam[0]:.3g}, largest {top:.3g})")
    floor = SINGULAR_BELOW * top
    weak = lam < floor
    involved = np.any(np.abs(vec[:, weak]) > 0.3 / math.sqrt(max(int(weak.sum()), 1)), axis=1)
    shown = _names(labels, np.flatnonzero(involved))
    warnings.warn(f"sigma is singular ({int(weak.sum())} of {n} directions carry no variance) at {shown}: "
                  f"regularised by raising the eigenvalues of its correlation matrix below {SINGULAR_BELOW:g} x the "
                  "largest to that level; "
                  "the fit's chi2 and p-value then treat those directions as known to that precision",
                  RuntimeWarning, stacklevel=4)
    fixed = (vec * np.maximum(lam, floor)) @ vec.T
    return np.linalg.cholesky(0.5 * (fixed + fixed.T))


def _names(labels, rows) -> str:
    names = [labels[i] if labels is not None else f"point {i}" for i in rows]
    return ", ".join(names[:8]) + (f" and {len(names) - 8} more" if len(names) > 8 else "")


def p_value_chi2(chi2: float, dof: int) -> float:
    r""":math:`P(\chi^2_{dof} \ge \chi^2)`: the chance of a fit this poor if the model is true and the
    covariance is known (NaN without degrees of freedom)."""
    from scipy.stats import chi2 as chi2_law

    if dof <= 0 or not math.isfinite(chi2):
        return math.nan if dof <= 0 else 0.0
    return float(chi2_law.sf(chi2, dof))


def least_squares_fit(model: Model, forward, y, *, kind, sigma, scale, fixed, starts, max_nfev=None,
                      labels=None, diff_step=None) -> FitResult:
    r"""Fit ``forward(theta: dict) -> array like y`` to ``y`` from each of ``starts`` (dicts); keep the best.

    With ``sigma`` the fit's :math:`\chi^2` is tested against :math:`\chi^2_{n-p}` (``p_method``
    ``"chi2"``, the covariance taken as known); without it the noise level is estimated from the
    residuals and nothing is left to test (``p_value`` NaN, ``p_method`` ``"none"``). ``labels``
    name the data points (flattened order) in warnings and verdicts. ``diff_step`` is the relative
    step of the finite-difference Jacobian (scipy's default, ~1.5e-8, when None): a forward model
    that is smooth only to a tolerance (a fitted sum of exponentials) needs a step well above it."""
    if scale not in SCALES:
        raise ValueError(f"scale must be one of {', '.join(map(repr, SCALES))}, got {scale!r}")
    shape = y.shape
    yf = y.ravel()
    if scale == "log" and np.any(yf <= 0):
        raise ValueError("scale='log' needs data > 0 (drop t = 0 points, or use scale='linear')")
    data = np.log(yf) if scale == "log" else yf
    white = _Whitener(sigma, y, scale, labels)
    fixed = dict(fixed or {})
    unknown = sorted(set(fixed) - set(model.names))
    if unknown:
        raise ValueError(f"fixed has unknown parameters {unknown}; model {model.name!r} has {list(model.names)}")
    check_start(model, fixed)
    free = tuple(n for n in model.names if n not in fixed)
    if not free:
        raise ValueError("fixed holds every parameter; nothing is left to fit")
    bounds = dict(zip(model.names, model.bounds))
    if yf.size < len(free) + (0 if white.known else 1):
        raise ValueError(f"{yf.size} data points cannot determine {len(free)} parameters")

    def theta_of(u):
        theta, dtheta = dict(fixed), []
        for n, ui in zip(free, u):
            v, d = to_natural(float(ui), bounds[n])
            theta[n] = v
            dtheta.append(d)
        return theta, np.array(dtheta)

    def residual(u):
        theta, _ = theta_of(u)
        try:
            f = np.asarray(forward(theta), dtype=float).ravel()
        except (ValueError, FloatingPointError, ArithmeticError):
            # a trial point where the model is undefined (e.g. overflowing rates): reject it
            return np.full(yf.size, 1e150)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.log(f) if scale == "log" else f
        diff = data - g
        if not np.all(np.isfinite(diff)):
            return np.full(yf.size, 1e150)  # the model is 0, negative or overflowing there: reject
        r = white.apply(diff)
        return np.where(np.isfinite(r), r, 1e150)

    points = []
    for start in starts:
        start = {**start, **fixed}
        check_start(model, start)
        missing = [n for n in free if n not in start]
        if missing:
            raise ValueError(f"p0 must give a starting value for {missing} (model {model.name!r})")
        points.append(np.array([to_internal(start[n], bounds[n]) for n in free]))
    if len(points) > SCREEN_ABOVE:
        # many starts (the basins of Jeffreys' surface): a few iterations from each, then the best
        # two to convergence; a flat valley (non-identifiable data) no longer costs every start in full
        screened = [least_squares(residual, u0, method="trf", x_scale="jac", max_nfev=SCREEN_NFEV * (len(free) + 1),
                                  diff_step=diff_step)
                    for u0 in points]
        points = [r.x for r in sorted(screened, key=lambda r: r.cost)[:SCREEN_KEEP]]
    best = None
    for u0 in points:
        res = least_squares(residual, u0, method="trf", x_scale="jac", max_nfev=max_nfev, diff_step=diff_step)
        if best is None or res.cost < best.cost:
            best = res
    theta, dtheta = theta_of(best.x)
    r = best.fun
    chi2 = float(r @ r)
    n = yf.size
    p = len(free)
    jac = best.jac
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    keep = sv > sv[0] * 1e-12 * max(jac.shape)
    cov_u = (vt[keep].T / sv[keep] ** 2) @ vt[keep]
    # a direction the data do not constrain at all: infinite variance for the parameters in it
    lost = np.any(np.abs(vt[~keep]) > 1e-8, axis=0)
    cov_u[lost, :] = cov_u[:, lost] = np.inf
    if white.known:
        sigma_hat = None
        loglike = -0.5 * chi2 - 0.5 * (n * math.log(2.0 * math.pi) + white.logdet)
    else:
        sigma_hat = math.sqrt(chi2 / n)
        cov_u = cov_u * (chi2 / (n - p) if n > p else math.inf)
        loglike = -0.5 * n * (math.log(2.0 * math.pi * max(chi2, 1e-300) / n) + 1.0)
    if scale == "log":
        loglike -= float(np.log(yf).sum())
    cov = cov_u * np.outer(dtheta, dtheta)
    stderr = {nm: 0.0 for nm in model.names}
    stderr.update({nm: float(math.sqrt(max(cov[i, i], 0.0))) for i, nm in enumerate(free)})
    f = np.asarray(forward(theta), dtype=float).reshape(shape)
    k = p + (0 if white.known else 1)
    aic, aicc, bic = information(loglike, k, n)
    cov.setflags(write=False)
    f.setflags(write=False)
    resid = y - f
    resid.setflags(write=False)
    dof = int(n - k)
    if white.known:
        p_value, p_method = p_value_chi2(chi2, dof), "chi2"
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.log(f.ravel()) if scale == "log" else f.ravel()
            z = (data - g) / white.std
        z.setflags(write=False)
    else:
        p_value, p_method, z = math.nan, "none", None
    return FitResult(
        model=model.name, kind=kind, params=frozen_mapping({nm: theta[nm] for nm in model.names}),
        stderr=frozen_mapping(stderr), cov=cov, free=free, fixed=tuple(fixed), fitted=f, residuals=resid,
        chi2=chi2, loglike=float(loglike), n_data=int(n), n_params=int(k), aic=aic, aicc=aicc, bic=bic,
        sigma_hat=sigma_hat, scale=scale, success=bool(best.success), message=str(best.message),
        nfev=int(best.nfev), kernel_class=model.cls, constants=frozen_mapping(dict(model.constants)),
        dof=dof, p_value=p_value, p_method=p_method, z_scores=z, labels=None if labels is None else tuple(labels),
    )
