"""Ranking fitted models by AIC, AICc or BIC."""

from __future__ import annotations

import numpy as np

from ._models import MODELS
from ._result import CRITERIA, Comparison, FitResult


def compare(*args, models=MODELS, criterion="bic", **kwargs) -> Comparison:
    r"""Rank models, best first.

    Three forms:

    - ``compare(fit1, fit2, ...)`` or ``compare([fit1, fit2, ...])``: rank given
      :class:`FitResult` objects (all fitted to the same data);
    - ``compare(t, msd, models=..., **fit_msd_kwargs)``: fit each model with :func:`fit_msd`;
    - ``compare(z, t, c, models=..., **fit_profiles_kwargs)``: fit each with :func:`fit_profiles`.

    ``criterion`` is ``"bic"`` (default; consistent: it picks the true model with
    probability → 1 as data grow), ``"aic"`` or ``"aicc"``. The weights
    :math:`w_i \propto e^{-\Delta_i/2}` are the relative support within the set.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {', '.join(map(repr, CRITERIA))}, got {criterion!r}")
    if len(args) == 1 and not isinstance(args[0], FitResult):
        args = tuple(args[0])
    if args and all(isinstance(a, FitResult) for a in args):
        if kwargs:
            raise TypeError(f"compare() of FitResults takes only criterion=, got {sorted(kwargs)}")
        fits = list(args)
        if len({(f.kind, f.n_data) for f in fits}) > 1:
            raise ValueError("compare: the FitResults were fitted to different data (kind or number of points differ)")
    elif len(args) in (2, 3):
        from .msd import fit_msd
        from .profiles import fit_profiles

        if isinstance(models, str):
            models = (models,)
        if len(models) == 0:
            raise ValueError("models must name at least one model")
        fitter = fit_msd if len(args) == 2 else fit_profiles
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
    return Comparison(results=tuple(fits[i] for i in order), criterion=criterion, delta=delta, weights=w)
