"""``memdiff fit``: tracked grains from a CSV file to a verdict (MSD and α₂ fitted by every candidate)."""

from __future__ import annotations

import argparse
import math
import sys

from .._text import one_line

def names(roles: tuple[str, ...]):
    """An argparse type: ``a,b,...`` as len(roles) non-empty names."""

    def parse(text: str) -> tuple[str, ...]:
        names = tuple(n.strip() for n in text.split(","))
        if len(names) != len(roles) or not all(names):
            raise argparse.ArgumentTypeError(f"takes {len(roles)} comma-separated names {','.join(roles)}, got {text!r}")
        return names

    return parse


#: the units of the fitted parameters, from the file's length L and time T ("" is dimensionless)
_PARAMETER_UNITS = {"D": "{L}^2/{T}", "k": "1/{T}", "beta": "", "D_alpha": "{L}^2/{T}^alpha", "K": "{L}^2/{T}^alpha",
                    "alpha": ""}


def _parameter_unit(name: str, units: tuple[str, str]) -> str | None:
    """``name``'s unit in the file's units, "" for a pure number, None for a parameter it does not know."""
    form = _PARAMETER_UNITS.get(name)
    return None if form is None else form.format(L=units[0], T=units[1])


def _fit_models(names) -> tuple[str, ...]:
    """``--models``, checked before the file is read: each name one that :func:`memdiff.fit.compare`
    can fit, none twice."""
    from .. import kernels
    from ..fit import CANDIDATES
    from ..fit._models import resolve

    if names is None:
        return CANDIDATES
    names = tuple(n.strip() for n in names.split(","))
    if not all(names):
        raise ValueError(f"--models takes comma-separated model names, got {','.join(names)!r}")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"--models names {', '.join(map(repr, twice))} twice")
    for name in names:
        try:
            resolve(name)
        except ValueError as exc:
            if name in kernels.available():
                raise ValueError(f"--models: {exc}") from None
            fittable = []
            for other in kernels.available():
                try:
                    resolve(other)
                except ValueError:
                    continue
                fittable.append(other)
            allowed = [*CANDIDATES, *(k for k in fittable if k not in CANDIDATES)]
            raise ValueError(f"--models: unknown model {name!r}; choose from {', '.join(allowed)}") from None
    return names


def _finite(value):
    """``value`` for JSON: numpy numbers as Python ones, NaN and inf as None, containers walked."""
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _finite(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _fit_report(tracks, moments, comparison, args, seed) -> dict:
    """Everything ``memdiff fit --json`` prints, in plain Python types (NaN still in). A model's
    ``units`` maps each parameter to its unit in the file's units, "" for a pure number and None
    for a parameter whose dimension memdiff does not know."""
    adequate = set(comparison.adequate)
    models = {}
    for r, delta, weight in zip(comparison.results, comparison.delta, comparison.weights):
        models[r.model] = {
            "params": dict(r.params), "stderr": dict(r.stderr),
            "units": {n: _parameter_unit(n, args.units) for n in r.params},
            "chi2": r.chi2, "dof": r.dof, "p_value": r.p_value, "p_resolution": r.p_resolution,
            "p_method": r.p_method, "bic": r.bic,
            "delta": float(delta), "weight": float(weight), "adequate": r.model in adequate,
            "converged": bool(r.success), "undetermined": list(r.undetermined),
        }
    return {
        "file": str(args.path), "columns": dict(zip(("grain", "t", "z"), args.columns)), "grains": tracks.n_grains,
        "t0": tracks.t0, "times": tracks.t, "n": moments.n, "msd": moments.msd, "msd_stderr": moments.msd_stderr,
        "alpha2": moments.alpha2, "alpha2_stderr": moments.alpha2_stderr, "observer": args.observer,
        "units": {"length": args.units[0], "time": args.units[1]}, "criterion": comparison.criterion,
        "alpha": comparison.alpha, "seed": seed, "ranking": list(comparison.ranking), "models": models,
        "adequate": list(comparison.adequate), "verdict": comparison.verdict,
        "caveats": {"model": comparison.caveats.model,
                    "fickian_within_errors": comparison.caveats.fickian_within_errors,
                    "undetermined": list(comparison.caveats.undetermined)},
    }


_OBSERVERS = {"mobile": "grains seen only while in the flowing layer", "all": "every tagged grain, at every time"}


def command(args: argparse.Namespace) -> int:
    import json
    import warnings

    import numpy as np

    models = _fit_models(args.models)
    if not 0.0 < args.alpha < 1.0:
        raise ValueError(f"--alpha must be a number in (0, 1), got {args.alpha:g}")
    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {args.seed}")
    from ..fit import compare
    from ..tracks import read_tracks

    seed = int(np.random.SeedSequence().entropy % 2**63) if args.seed is None else args.seed
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tracks = read_tracks(args.path, columns=args.columns)
        moments = tracks.moments(covariance=True)
        comparison = compare(tracks.t, moments, models=models, observer=args.observer, alpha=args.alpha, seed=seed)
    for message in dict.fromkeys(one_line(w.message) for w in caught):  # each model's fit warns alike: once
        print(f"memdiff fit: warning: {message}", file=sys.stderr)
    report = _fit_report(tracks, moments, comparison, args, seed)
    if args.json:
        print(json.dumps(_finite(report), allow_nan=False))
        return 0
    length, time = args.units
    t = tracks.t
    print(f"{args.path}: {tracks.n_grains} grains tagged at t0 = {tracks.t0:g} {time}, seen at {t.size} times after it; "
          f"window t - t0 = {t[0]:.4g} .. {t[-1]:.4g} {time}")
    print(f"observer: {args.observer} ({_OBSERVERS[args.observer]}); units: length {length}, time {time} "
          "(labels: values are not converted); bootstrap seed " + (f"{seed}" if args.seed is not None else
                                                                    f"{seed} (random; --seed {seed} repeats this run)"))
    print()
    print("moments of the displacements x(t) - x(t0), +- standard error:")
    print(f"{'t - t0 [' + time + ']':>14s}  {'seen':>6s}  {'MSD [' + length + '^2]':>14s}  {'+- s.e.':>10s}  "
          f"{'alpha2':>10s}  {'+- s.e.':>10s}")
    for row in zip(t, moments.n, moments.msd, moments.msd_stderr, moments.alpha2, moments.alpha2_stderr):
        print("{:14.6g}  {:6d}  {:14.6g}  {:10.3g}  {:10.4f}  {:10.3g}".format(*row))
    print()
    print(f"models fitted to MSD and alpha2 together, ranked by {comparison.criterion.upper()}:")
    print(comparison)
    print()
    print("parameters, +- standard error:")
    for name, model in report["models"].items():
        status = "adequate" if model["adequate"] else "not adequate"
        if not model["converged"]:
            status += "; the optimiser did not converge"
        print(f"  {name} ({status}):")
        width = max(len(p) for p in model["params"])
        for p, value in model["params"].items():
            unit = model["units"][p]
            tail = "" if unit is None else f"  {unit}" if unit else "  (dimensionless)"
            if p in model["undetermined"]:
                tail += "  (not determined by these data)"
            print(f"    {p:<{width}s} = {value:.6g} +- {model['stderr'][p]:.2g}{tail}")
    return 0
