r"""Fitting the MSD and the non-Gaussian parameter of tracked grains together, and testing the fit.

The observables are :math:`y = (\mathrm{MSD}(t_1), \dots, \mathrm{MSD}(t_n), \alpha_2(t_1), \dots,
\alpha_2(t_n))` with their joint covariance Σ across times (the same grains are seen at every
time; :func:`memdiff.analysis.displacement_moments` with ``covariance=True``). A model predicts
both from its kernel (:func:`memdiff.analysis.kernel_moments`, for the chosen observer), and the
fit minimises the generalised least-squares :math:`\chi^2 = r^T\Sigma^{-1}r`, :math:`r = y - f(\theta)`.

The MSD alone cannot tell a Gaussian process with MSD ∝ t^α (fractional or scaled Brownian
motion, α₂ = 0) from fractional diffusion (α₂ = 2Γ(1+α)²/Γ(1+2α) − 1 > 0); α₂ can, and the fit's
p-value says whether any candidate describes the data at all.

Adequacy (``FitResult.p_value``):

- ``"hotelling"`` (default with enough grains): Σ is estimated from the same n grains, so the
  minimum :math:`\chi^2` is Hotelling's :math:`T^2`, :math:`\frac{n-d}{d(n-1)}T^2 \sim F(d, n-d)`
  with d = m − p the residual degrees of freedom (→ :math:`\chi^2_d` as n → ∞);
- ``"chi2"``: Σ taken as known;
- ``"bootstrap"`` (automatic when n < ``BOOTSTRAP_BELOW`` × m, i.e. too few grains for Σ; always
  when Σ is singular): the fit weights each observable by its own standard error (Σ's diagonal),
  and the null distribution of its :math:`\chi^2` comes from resampling the grains, each
  resample recentred on the fitted model, :math:`y^* - y + f(\hat\theta)`, and refitted with the
  same weights (a
  bootstrap over grains: it keeps the data's own correlations across times and needs no
  simulator of the model); p = (1 + #{T* ≥ T})/(B + 1), and the parameters' covariance is that
  of the refitted θ*.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
from scipy.linalg import solve_triangular

from .. import _validate
from ._common import starts_from_data
from ._engine import least_squares_fit
from ._models import resolve, to_internal, to_natural
from ._result import FitResult, frozen_mapping

__all__ = ["BOOTSTRAP_BELOW", "OBSERVABLES", "P_METHODS", "fit_moments"]

OBSERVABLES = ("msd", "alpha2")
P_METHODS = ("auto", "hotelling", "chi2", "bootstrap")
OBSERVERS = ("mobile", "all")
#: below this many grains per observable the estimated covariance is not trusted: bootstrap
BOOTSTRAP_BELOW = 5


def fit_moments(t, moments, *, model, observer="mobile", observables=OBSERVABLES, p0=None, fixed=None,
                p_method="auto", n_bootstrap=199, seed=None, max_nfev=None) -> FitResult:
    r"""Fit a model's MSD and non-Gaussian parameter to tracked grains' moments, and test it.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Strictly increasing observation times, > 0 (α₂ is undefined at t = 0).
    moments : DisplacementMoments
        From :func:`memdiff.analysis.displacement_moments` (or ``ParticleSample.moments``) with
        ``covariance=True``, at the times ``t``.
    model : str, kernel class or kernel instance
        As for :func:`fit_msd`; ``"gaussian_anomalous"`` (aliases ``"sbm"``, ``"fbm"``) is the
        Gaussian process with MSD 2K t^α and α₂ = 0.
    observer : {"mobile", "all"}
        Whose grains were tracked (:func:`memdiff.analysis.kernel_moments`): ``"mobile"`` the
        flowing layer's (the memory field), ``"all"`` every tagged grain. Single-population
        models (Fickian, fractional, Gaussian anomalous) predict the same for both.
    observables : tuple
        ``("msd", "alpha2")`` (default), or one of them alone.
    p0, fixed, max_nfev
        As for :func:`fit_msd`.
    p_method : {"auto", "hotelling", "chi2", "bootstrap"}
        How the adequacy p-value is computed (module docstring); ``"auto"`` is ``"hotelling"``
        with at least ``BOOTSTRAP_BELOW`` grains per observable and a regular covariance, else
        ``"bootstrap"``.
    n_bootstrap : int
        Resamples of the bootstrap (default 199).
    seed : int or numpy.random.Generator, optional
        For the bootstrap's resampling.

    Returns
    -------
    FitResult
        ``kind="moments"``; ``fitted``, ``residuals`` and ``z_scores`` in the order of the
        observables (MSD block, then α₂), ``labels`` naming each (``"alpha2 at t = 0.5"``).

    Examples
    --------
    >>> import math, numpy as np, memdiff
    >>> t = np.geomspace(0.1, 10.0, 8)
    >>> grains = memdiff.particles.fbm(2000, alpha=0.5, K=1.0, t=t, L=math.inf, seed=1)
    >>> m = grains.moments(covariance=True)
    >>> fit_moments(t, m, model="fractional").p_value < 1e-6     # fractional predicts alpha2 = 0.57
    True
    >>> fit_moments(t, m, model="gaussian_anomalous").p_value > 0.01
    True
    """
    from ..analysis import DisplacementMoments, kernel_moments

    t = _validate.nonnegative_times("t", t, ndim=(1,), increasing="strictly")
    if not isinstance(moments, DisplacementMoments):
        raise TypeError(f"moments must be a memdiff.analysis.DisplacementMoments, got {type(moments).__name__}")
    if moments.cov is None:
        raise ValueError("moments must carry the joint covariance: compute them with covariance=True")
    if moments.msd.shape != t.shape:
        raise ValueError(f"moments must be at the times t: {t.size} times, got moments of shape {moments.msd.shape}")
    if np.any(t <= 0):
        raise ValueError(f"t must be > 0 (alpha2 is 0/0 at t = 0), got t[0] = {t[0]!r}; drop the t = 0 row")
    if observer not in OBSERVERS:
        raise ValueError(f"observer must be one of {', '.join(map(repr, OBSERVERS))}, got {observer!r}")
    if isinstance(observables, str):
        observables = (observables,)
    observables = tuple(observables)
    if not observables or any(o not in OBSERVABLES for o in observables) or len(set(observables)) != len(observables):
        raise ValueError(f"observables must be distinct names from {OBSERVABLES}, got {observables!r}")
    if p_method not in P_METHODS:
        raise ValueError(f"p_method must be one of {', '.join(map(repr, P_METHODS))}, got {p_method!r}")
    n_bootstrap = _validate.positive_int("n_bootstrap", n_bootstrap)
    if max_nfev is not None:
        max_nfev = _validate.positive_int("max_nfev", max_nfev)
    mod = resolve(model, p0)

    n_t = t.size
    blocks = {"msd": np.arange(n_t), "alpha2": np.arange(n_t, 2 * n_t)}
    sel = np.concatenate([blocks[o] for o in observables])
    everything = np.concatenate([moments.msd, moments.alpha2])
    y = everything[sel]
    cov = np.asarray(moments.cov)[np.ix_(sel, sel)]
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(cov))):
        bad = [_labels(t)[i] for i in sel[~np.isfinite(y) | ~np.all(np.isfinite(cov), axis=1)]]
        raise ValueError(f"moments are not finite at {', '.join(bad[:5])}: too few grains seen, or none moved")
    labels = [_labels(t)[i] for i in sel]
    n_grains = moments.n_grains
    m = y.size
    if p_method == "auto":
        p_method = "bootstrap" if moments.displacements is not None else "hotelling"
    if p_method == "bootstrap" and moments.displacements is None:
        raise ValueError("p_method='bootstrap' needs the displacements: compute the moments with covariance=True")
    diagonal = p_method == "bootstrap" and not (n_grains >= BOOTSTRAP_BELOW * m and _regular(cov))
    if diagonal:
        why = (f"{n_grains} grains for {m} observables (fewer than {BOOTSTRAP_BELOW} per observable)"
               if n_grains < BOOTSTRAP_BELOW * m else "a singular covariance")
        warnings.warn(f"fit_moments: {why}: the covariance of the moments cannot be trusted, so the fit weights "
                      f"each observable by its own standard error (ignoring their correlations), and its p-value "
                      f"and parameter errors come from a bootstrap over grains ({n_bootstrap} resamples)",
                      RuntimeWarning, stacklevel=2)

    def forward(theta):
        msd, a2 = kernel_moments(mod.cls(**mod.constants, **theta), t, observer=observer)
        return np.concatenate([np.asarray(msd, dtype=float), np.asarray(a2, dtype=float)])[sel]

    if mod.p0 is not None and all(n in mod.p0 for n in mod.names):
        starts = [mod.p0]
    else:
        starts = [{**s, **(mod.p0 or {})} for s in _starts(mod, t, moments, observer)]
    sigma = np.sqrt(np.diag(cov)) if diagonal else cov
    fit = least_squares_fit(mod, forward, y, kind="moments", sigma=sigma, scale="linear", fixed=fixed,
                            starts=starts, max_nfev=max_nfev, labels=labels)
    fit = dataclasses.replace(fit, observer=observer)
    if p_method == "hotelling":
        d = fit.dof
        if n_grains - d <= 0:
            raise ValueError(f"p_method='hotelling' needs more grains ({n_grains}) than residual degrees of freedom "
                             f"({d}); use p_method='bootstrap'")
        from scipy.stats import f as f_law

        p = float(f_law.sf(fit.chi2 * (n_grains - d) / (d * (n_grains - 1.0)), d, n_grains - d)) if d > 0 else math.nan
        return dataclasses.replace(fit, p_value=p, p_method="hotelling")
    if p_method == "bootstrap":
        return _bootstrap(fit, mod, forward, moments, sel, y, sigma if diagonal else None, n_bootstrap, seed)
    return fit


def _labels(t):
    return [f"msd at t = {ti:.4g}" for ti in t] + [f"alpha2 at t = {ti:.4g}" for ti in t]


def _regular(cov) -> bool:
    d = np.sqrt(np.diag(cov))
    if not np.all(d > 0):
        return False
    corr = cov / np.outer(d, d)
    return bool(np.linalg.eigvalsh(0.5 * (corr + corr.T))[0] > 1e-10)


def _starts(mod, t, moments, observer):
    """Starting points: those of :func:`fit_msd` from the MSD, except for Jeffreys seen by every grain,
    whose MSD is 2 D_F t whatever k and β: β from α₂ ≈ 1/β at early times, rates over the window."""
    msd = np.asarray(moments.msd, dtype=float)
    if observer == "all" and set(mod.names) == {"D", "k", "beta"}:
        DF = float(np.median(msd / (2.0 * t)))
        a2 = float(moments.alpha2[0])
        betas = [1.0 / a2, 0.3 / a2] if a2 > 0.05 else [1.0, 10.0]
        rates = np.geomspace(0.3 / t[-1], 3.0 / t[0], 5)
        return [{"D": DF * (1.0 + b) / b, "beta": b, "k": float(a / (1.0 + b))} for b in betas for a in rates]
    return starts_from_data(mod, t, msd)


def _jacobian(mod, forward, fit):
    """d forward / d u at the fit, u the optimiser's unbounded variables of the free parameters (the
    projection below depends only on the column space, so the parametrisation is immaterial)."""
    bounds = dict(zip(mod.names, mod.bounds))
    u0 = np.array([to_internal(fit.params[nm], bounds[nm]) for nm in fit.free])
    cols = []
    for i, nm in enumerate(fit.free):
        h = 1e-5 * max(1.0, abs(u0[i]))
        vals = []
        for sign in (1.0, -1.0):
            theta = dict(fit.params)
            theta[nm] = to_natural(float(u0[i] + sign * h), bounds[nm])[0]
            vals.append(np.asarray(forward(theta), dtype=float))
        cols.append((vals[0] - vals[1]) / (2.0 * h))
    dtheta = np.array([to_natural(float(u), bounds[nm])[1] for u, nm in zip(u0, fit.free)])
    return np.stack(cols, axis=1), dtheta


#: the last data set's resamples: every model of a comparison is tested on the same ones
_RESAMPLES: dict = {}


def _resamples(moments, sel, y, weights, n_bootstrap, seed):
    """``(delta, whiten)`` of the resamples of the grains: ``delta[b] = y*_b - y`` and ``whiten[b]`` the
    inverse Cholesky factor of resample b's own covariance (None with fixed ``weights``)."""
    from ..analysis import displacement_moments

    d = np.asarray(moments.displacements)
    key = (id(d), d.shape, float(np.nansum(d[:, :: max(1, d.shape[1] // 97)])), tuple(sel), weights is None,
           n_bootstrap, seed)
    if key in _RESAMPLES:
        return _RESAMPLES[key]
    n = d.shape[1]
    rng = np.random.default_rng(seed)
    deltas, whiten = [], []
    for _ in range(n_bootstrap):
        idx = rng.integers(0, n, n)
        try:
            with np.errstate(all="ignore"):
                mb = displacement_moments(d[:, idx], covariance=weights is None)
        except ValueError:
            continue  # a resample with fewer than 2 grains seen at some time
        delta = np.concatenate([mb.msd, mb.alpha2])[sel] - y
        if not np.all(np.isfinite(delta)):
            continue
        if weights is None:
            try:
                low = np.linalg.cholesky(np.asarray(mb.cov)[np.ix_(sel, sel)])
            except np.linalg.LinAlgError:
                continue
            whiten.append(solve_triangular(low, np.eye(low.shape[0]), lower=True))
        deltas.append(delta)
    if len(deltas) < max(19, n_bootstrap // 2):
        raise ValueError(f"bootstrap: only {len(deltas)} of {n_bootstrap} resamples of the {n} grains gave finite "
                         "moments and covariances; too few grains are seen at some time")
    out = (np.asarray(deltas), np.asarray(whiten) if weights is None else None)
    _RESAMPLES.clear()
    _RESAMPLES[key] = out
    return out


def _bootstrap(fit, mod, forward, moments, sel, y, weights, n_bootstrap, seed):
    """The bootstrap over grains of the fit's chi2 (module docstring). Each resample's deviation
    from the data, delta = y* - y, stands for the data's deviation from the truth; the refit is
    linearised (chi2* = |e|^2 - |Q^T e|^2 with e the whitened delta and Q spanning the whitened
    Jacobian), and with ``weights=None`` each resample is whitened by its own covariance (the
    studentised bootstrap: the noise of the estimated covariance, large for alpha2, whose variance
    involves <d^8>, is in the null distribution), else by the fixed ``weights``."""
    if seed is None:
        seed = int(np.random.SeedSequence().entropy % 2**63)
    deltas, whiten = _resamples(moments, sel, y, weights, n_bootstrap, seed)
    J, dtheta = _jacobian(mod, forward, fit)
    if whiten is None:
        e = deltas / weights
        A = np.broadcast_to(J / weights[:, None], (deltas.shape[0],) + J.shape)
    else:
        e = np.einsum("bij,bj->bi", whiten, deltas)
        A = np.einsum("bij,jk->bik", whiten, J)
    q, rr = np.linalg.qr(A)
    qe = np.einsum("bij,bi->bj", q, e)
    stats = np.einsum("bi,bi->b", e, e) - np.einsum("bj,bj->b", qe, qe)
    p = float((1 + np.count_nonzero(stats >= fit.chi2)) / (stats.size + 1))
    if whiten is not None:
        return dataclasses.replace(fit, p_value=p, p_method="bootstrap")
    # the weights ignore the correlations: the parameters' covariance is that of the resampled fits
    steps = np.linalg.solve(rr, qe[..., None])[..., 0]
    cov_u = np.atleast_2d(np.cov(steps, rowvar=False))
    cov = cov_u * np.outer(dtheta, dtheta)
    cov.setflags(write=False)
    stderr = dict(fit.stderr)
    stderr.update({nm: float(math.sqrt(max(cov[i, i], 0.0))) for i, nm in enumerate(fit.free)})
    return dataclasses.replace(fit, p_value=p, p_method="bootstrap", cov=cov, stderr=frozen_mapping(stderr))
