r"""Fitting the MSD and the non-Gaussian parameter of tracked grains together, and testing the fit.

The observables are :math:`y = (\mathrm{MSD}(t_1), \dots, \mathrm{MSD}(t_n), \alpha_2(t_1), \dots,
\alpha_2(t_n))`, estimated from the same grains at every time, with their joint covariance Σ
(:func:`memdiff.analysis.displacement_moments` with ``covariance=True``). A model predicts both
from its kernel (:func:`memdiff.analysis.kernel_moments`, for the chosen observer).

The MSD alone cannot tell a Gaussian process with MSD ∝ t^α (fractional or scaled Brownian
motion, α₂ = 0) from fractional diffusion (α₂ = 2Γ(1+α)²/Γ(1+2α) − 1 > 0); α₂ can, and the fit's
p-value says whether any candidate describes the data at all.

**Weighting.** ``"full"`` is generalised least squares, :math:`\chi^2 = r^T\Sigma^{-1}r`,
:math:`r = y - f(\theta)`. ``"diagonal"`` (the default) weights each observable by its own
standard error, :math:`\chi^2 = \sum_i r_i^2/\sigma_i^2`, and takes the correlations into account
through the bootstrap instead. Why the default is not GLS: the α₂ block of Σ involves
:math:`\langle d^8\rangle` and is estimated with a relative error of ~40 % from 1000 Gaussian
grains (more for heavy-tailed ones: ~150 % for a CTRW with α = 1/2), and inverting a 20 × 20 matrix
that noisy inflates :math:`\chi^2` (by 23 % on Brownian grains) and makes its null law heavy-tailed:
measured over replicates (docs/model-adequacy.md), GLS is either miscalibrated (Hotelling) or, with
a bootstrap, loses its power; the diagonal weighting with the bootstrap is both calibrated and
powerful.

**Adequacy** (``FitResult.p_value``, ``p_method``):

- ``"bootstrap"`` (the default whenever the grains are at hand): the null law of the fit's
  :math:`\chi^2` from resampling the grains. Each resample's deviation from the data,
  :math:`\delta^* = y^* - y`, stands for the data's deviation from the truth; it is whitened by the
  resample's own standard errors (``"diagonal"``) or covariance (``"full"``) -- the studentised
  bootstrap, which puts the noise of the estimated errors into the null law -- and the refit is
  linearised at the fit (:math:`\chi^{2*} = |e|^2 - |Q^Te|^2`, e the whitened δ*, Q spanning the
  whitened Jacobian). :math:`p = (1 + \#\{\chi^{2*} \ge \chi^2\})/(B + 1)`. It needs no simulator
  of the model and keeps the data's own correlations across times. With ``"diagonal"`` the
  parameters' covariance is that of the linearised refits too (the weights ignore the
  correlations, so the fit's own would be too small).
- ``"hotelling"`` (``"full"`` only): Σ estimated from the same n grains makes the minimum
  :math:`\chi^2` Hotelling's :math:`T^2`, :math:`\frac{n-d}{d(n-1)}T^2 \sim F(d, n-d)`, d = m − p,
  for Gaussian observables; accurate from ~10⁴ grains, anti-conservative below (the observables'
  tails).
- ``"chi2"`` (``"full"`` only): Σ taken as known, :math:`\chi^2_{d}`.

With ``weighting="full"`` and fewer than ``BOOTSTRAP_BELOW`` grains per observable, or a singular Σ,
the fit falls back to the diagonal weighting, with a warning.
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

__all__ = ["BOOTSTRAP_BELOW", "OBSERVABLES", "P_METHODS", "WEIGHTINGS", "fit_moments"]

OBSERVABLES = ("msd", "alpha2")
P_METHODS = ("auto", "hotelling", "chi2", "bootstrap")
WEIGHTINGS = ("diagonal", "full")
OBSERVERS = ("mobile", "all")
#: below this many grains per observable the estimated covariance is not trusted: bootstrap
BOOTSTRAP_BELOW = 5


def fit_moments(t, moments, *, model, observer="mobile", observables=OBSERVABLES, alpha2_times=None,
                weighting="diagonal", p0=None, fixed=None, p_method="auto", n_bootstrap=999, seed=None,
                max_nfev=None) -> FitResult:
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
    alpha2_times : int or array_like, optional
        Fit α₂ at only some times: a count (spread evenly over the rows, first and last
        included) or times of ``t``. Default: all.
    weighting : {"diagonal", "full"}
        Each observable weighted by its own standard error (default), or generalised least
        squares with the joint covariance (module docstring: why the default is not GLS).
    p_method : {"auto", "bootstrap", "hotelling", "chi2"}
        How the adequacy p-value is computed (module docstring); ``"auto"`` is ``"bootstrap"``
        when the moments carry their displacements, else ``"hotelling"`` (``weighting="full"``).
    n_bootstrap : int
        Resamples of the bootstrap (default 999: p-values resolve 0.001).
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
    >>> fit_moments(t, m, model="fractional", seed=1).p_value < 0.01   # fractional predicts alpha2 = 0.57
    True
    >>> fit_moments(t, m, model="gaussian_anomalous", seed=1).p_value > 0.01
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
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting must be one of {', '.join(map(repr, WEIGHTINGS))}, got {weighting!r}")
    n_bootstrap = _validate.positive_int("n_bootstrap", n_bootstrap)
    if max_nfev is not None:
        max_nfev = _validate.positive_int("max_nfev", max_nfev)
    mod = resolve(model, p0)

    n_t = t.size
    blocks = {"msd": np.arange(n_t), "alpha2": n_t + _alpha2_rows(t, alpha2_times)}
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
    has_grains = moments.displacements is not None
    if p_method == "auto":
        p_method = "bootstrap" if has_grains else "hotelling"
    if p_method == "bootstrap" and not has_grains:
        raise ValueError("p_method='bootstrap' needs the displacements: compute the moments with covariance=True")
    if weighting == "diagonal" and p_method in ("hotelling", "chi2"):
        raise ValueError(f"p_method={p_method!r} tests a generalised least-squares fit: use weighting='full' with it "
                         "(the diagonal weighting's chi2 has no closed-form law; its p-value is the bootstrap's)")
    diagonal = weighting == "diagonal"
    if not diagonal and p_method == "bootstrap" and not (n_grains >= BOOTSTRAP_BELOW * m and _regular(cov)):
        why = (f"{n_grains} grains for {m} observables (fewer than {BOOTSTRAP_BELOW} per observable)"
               if n_grains < BOOTSTRAP_BELOW * m else "a singular covariance")
        warnings.warn(f"fit_moments: {why}: the covariance of the moments cannot be inverted reliably, so the fit "
                      "weights each observable by its own standard error (weighting='diagonal'), and its p-value and "
                      f"parameter errors come from the bootstrap over grains ({n_bootstrap} resamples)",
                      RuntimeWarning, stacklevel=2)
        diagonal = True
    elif diagonal and n_grains < m:
        warnings.warn(f"fit_moments: {n_grains} grains for {m} observables: too few for their covariance; the fit "
                      f"weights each observable by its own standard error and its p-value comes from a bootstrap over "
                      f"so few grains, which is approximate (conservative at 100 grains: docs/model-adequacy.md)",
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
        return _bootstrap(fit, mod, forward, moments, sel, y, diagonal, n_bootstrap, seed)
    return fit


def _alpha2_rows(t, alpha2_times):
    """Which times' alpha2 enter the fit: all, ``k`` of them spread evenly over the rows (first and
    last included), or the given times (each one of ``t``)."""
    n_t = t.size
    if alpha2_times is None:
        return np.arange(n_t)
    if isinstance(alpha2_times, (int, np.integer)) and not isinstance(alpha2_times, bool):
        k = int(alpha2_times)
        if not 1 <= k <= n_t:
            raise ValueError(f"alpha2_times must be a count in [1, {n_t}] or times of t, got {alpha2_times!r}")
        return np.unique(np.round(np.linspace(0, n_t - 1, k)).astype(int)) if k > 1 else np.array([n_t - 1])
    want = _validate.real_array("alpha2_times", alpha2_times, ndim=(0, 1)).ravel()
    rows = np.searchsorted(t, want)
    ok = (rows < n_t) & (t[np.minimum(rows, n_t - 1)] == want)
    if not np.all(ok) or want.size == 0:
        raise ValueError(f"alpha2_times must be times of t (or a count), got {want[~ok][:3].tolist() if want.size else []}")
    return np.unique(rows)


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


def _data_key(d: np.ndarray) -> tuple:
    """What the resamples of displacements ``d`` depend on: shape, dtype and every byte (a digest).
    Not the array's ``id``: a new array can take a freed one's address, e.g. the same tracks with
    one grain edited, in a loop."""
    import hashlib

    data = np.ascontiguousarray(d)
    return d.shape, str(d.dtype), hashlib.blake2b(data.view(np.uint8).ravel(), digest_size=16).hexdigest()


def _resamples(moments, sel, y, full, n_bootstrap, seed):
    """``(delta, scale, whiten)`` of the resamples of the grains: ``delta[b] = y*_b - y``, ``scale[b]`` the
    resample's own standard errors of the observables, and with ``full`` ``whiten[b]`` the inverse
    Cholesky factor of its own covariance (else None)."""
    from ..analysis import displacement_moments
    from ..analysis.displacements import resampled_moments

    d = np.asarray(moments.displacements)
    key = (_data_key(d), tuple(sel), full, n_bootstrap, seed)
    if key in _RESAMPLES:
        return _RESAMPLES[key]
    n = d.shape[1]
    rng = np.random.default_rng(seed)
    deltas, scales, whiten = [], [], []
    if not full:  # the moments of every resample at once, from power sums
        for block in range(0, n_bootstrap, 256):
            counts = rng.multinomial(n, np.full(n, 1.0 / n), size=min(256, n_bootstrap - block))
            msd, msd_se, a2, a2_se = resampled_moments(d, counts)
            delta = np.concatenate([msd, a2], axis=1)[:, sel] - y
            scale = np.concatenate([msd_se, a2_se], axis=1)[:, sel]
            good = np.all(np.isfinite(delta), axis=1) & np.all(np.isfinite(scale) & (scale > 0), axis=1)
            deltas += list(delta[good])
            scales += list(scale[good])
    for _ in range(n_bootstrap if full else 0):
        idx = rng.integers(0, n, n)
        try:
            with np.errstate(all="ignore"):
                mb = displacement_moments(d[:, idx], covariance=True)
        except ValueError:
            continue  # a resample with fewer than 2 grains seen at some time
        delta = np.concatenate([mb.msd, mb.alpha2])[sel] - y
        scale = np.concatenate([mb.msd_stderr, mb.alpha2_stderr])[sel]
        if not (np.all(np.isfinite(delta)) and np.all(scale > 0) and np.all(np.isfinite(scale))):
            continue
        try:
            low = np.linalg.cholesky(np.asarray(mb.cov)[np.ix_(sel, sel)])
        except np.linalg.LinAlgError:
            continue
        whiten.append(solve_triangular(low, np.eye(low.shape[0]), lower=True))
        deltas.append(delta)
        scales.append(scale)
    if len(deltas) < max(19, n_bootstrap // 2):
        raise ValueError(f"bootstrap: only {len(deltas)} of {n_bootstrap} resamples of the {n} grains gave finite "
                         "moments and standard errors; too few grains are seen at some time")
    out = (np.asarray(deltas), np.asarray(scales), np.asarray(whiten) if full else None)
    _RESAMPLES.clear()
    _RESAMPLES[key] = out
    return out


def _bootstrap(fit, mod, forward, moments, sel, y, diagonal, n_bootstrap, seed):
    """The bootstrap over grains of the fit's chi2 (module docstring). Each resample's deviation
    from the data, delta = y* - y, stands for the data's deviation from the truth; the refit is
    linearised (chi2* = |e|^2 - |Q^T e|^2 with e the whitened delta and Q spanning the whitened
    Jacobian). Each resample is whitened by its own errors (the studentised bootstrap: the noise of
    the estimated errors, large for alpha2, whose variance involves <d^8>, is in the null law): its
    standard errors with ``diagonal``, else its full covariance."""
    if seed is None:
        seed = int(np.random.SeedSequence().entropy % 2**63)
    deltas, scales, whiten = _resamples(moments, sel, y, not diagonal, n_bootstrap, seed)
    J, dtheta = _jacobian(mod, forward, fit)
    if diagonal:
        e = deltas / scales
        A = J[None, :, :] / scales[:, :, None]
    else:
        e = np.einsum("bij,bj->bi", whiten, deltas)
        A = np.einsum("bij,jk->bik", whiten, J)
    q, rr = np.linalg.qr(A)
    qe = np.einsum("bij,bi->bj", q, e)
    stats = np.einsum("bi,bi->b", e, e) - np.einsum("bj,bj->b", qe, qe)
    p = float((1 + np.count_nonzero(stats >= fit.chi2)) / (stats.size + 1))
    floor = 1.0 / (stats.size + 1)
    if not diagonal:
        return dataclasses.replace(fit, p_value=p, p_method="bootstrap", p_resolution=floor)
    # the weights ignore the correlations: the parameters' covariance is that of the resampled fits
    steps = np.einsum("bij,bj->bi", np.linalg.pinv(rr), qe)
    cov_u = np.atleast_2d(np.cov(steps, rowvar=False))
    cov = cov_u * np.outer(dtheta, dtheta)
    cov.setflags(write=False)
    stderr = dict(fit.stderr)
    stderr.update({nm: float(math.sqrt(max(cov[i, i], 0.0))) for i, nm in enumerate(fit.free)})
    return dataclasses.replace(fit, p_value=p, p_method="bootstrap", cov=cov, stderr=frozen_mapping(stderr),
                               p_resolution=floor)
