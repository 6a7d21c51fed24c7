"""Ranking fitted models by AIC, AICc or BIC."""

from __future__ import annotations

import numpy as np

from .. import _validate
from ._models import CANDIDATES, MODELS
from ._result import CRITERIA, Comparison, FitResult


def compare(*args, models=None, criterion="bic", alpha=0.01, **kwargs) -> Comparison:
    r"""Rank models, best first, and test each for adequacy.

    Four forms:

    - ``compare(fit1, fit2, ...)`` or ``compare([fit1, fit2, ...])``: rank given
      :class:`FitResult` objects (all fitted to the same data);
    - ``compare(t, moments, models=..., **fit_moments_kwargs)`` with a
      :class:`~memdiff.analysis.DisplacementMoments` (``covariance=True``): fit each model's MSD
      and α₂ together with :func:`fit_moments` (default models: :data:`CANDIDATES`, the paper's
      three and ``"gaussian_anomalous"``);
    - ``compare(t, msd, models=..., **fit_msd_kwargs)``: fit each model with :func:`fit_msd`
      (default models: :data:`MODELS`);
    - ``compare(z, t, c, models=..., **fit_profiles_kwargs)``: fit each with :func:`fit_profiles`.

    ``criterion`` is ``"bic"`` (default; consistent: it picks the true model with
    probability → 1 as data grow), ``"aic"`` or ``"aicc"``. The weights
    :math:`w_i \propto e^{-\Delta_i/2}` are the relative support *within the set* and always sum
    to 1; whether any model describes the data is :attr:`Comparison.adequate` (``p_value >=
    alpha``) and :attr:`Comparison.verdict` says it in one sentence.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {', '.join(map(repr, CRITERIA))}, got {criterion!r}")
    alpha = _validate.in_interval("alpha", alpha, 0.0, 1.0)
    if len(args) == 1 and not isinstance(args[0], FitResult):
        args = tuple(args[0])
    if args and all(isinstance(a, FitResult) for a in args):
        if kwargs:
            raise TypeError(f"compare() of FitResults takes only criterion=, got {sorted(kwargs)}")
        fits = list(args)
        if len({(f.kind, f.n_data) for f in fits}) > 1:
            raise ValueError("compare: the FitResults were fitted to different data (kind or number of points differ)")
    elif len(args) in (2, 3):
        from ..analysis import DisplacementMoments
        from .moments import fit_moments
        from .msd import fit_msd
        from .profiles import fit_profiles

        joint = len(args) == 2 and isinstance(args[1], DisplacementMoments)
        if models is None:
            models = CANDIDATES if joint else MODELS
        if isinstance(models, str):
            models = (models,)
        if len(models) == 0:
            raise ValueError("models must name at least one model")
        fitter = fit_moments if joint else fit_msd if len(args) == 2 else fit_profiles
        if joint and kwargs.get("seed") is None:  # one set of resamples for every model's bootstrap
            kwargs["seed"] = int(np.random.SeedSequence().entropy % 2**63)
        fits = [fitter(*args, model=m, **kwargs) for m in models]
    else:
        raise TypeError("compare() takes FitResults, or (t, msd), or (z, t, c) with models=")
    if not fits:
        raise ValueError("compare needs at least one fit")
    values = np.array([f.criterion(criterion) for f in fits])
    order = np.argsort(values, kind="stable")
    values = values[order]
    delta = values - values[0]
    w = np.exp(-0.5 * delta)
    w /= w.sum()
    return Comparison(results=tuple(fits[i] for i in order), criterion=criterion, delta=delta, weights=w, alpha=alpha)
