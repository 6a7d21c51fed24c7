"""Why fit_moments weights each observable by its own standard error: three ways to test a fit, measured.

For four truths of experiments/model_adequacy.py (Brownian grains, two-state grains all tracked, the
CTRW, fBm; 1000 grains, two decades, 10 times) and R replicates, the true model and a wrong one are
fitted to MSD and alpha2 with

- ``full`` + ``hotelling``: generalised least squares with the sample covariance, F-law p-value;
- ``full`` + ``bootstrap``: the same fit, the studentised bootstrap over grains (each resample whitened
  by its own covariance);
- ``diagonal`` + ``bootstrap``: each observable weighted by its own standard error, the studentised
  bootstrap (the default of memdiff.fit.fit_moments).

Reported: how often each p-value is below 0.01 (for the true model: the false-alarm rate, ideally 0.01;
for the wrong one: the power) and the KS test of the true model's p-values against U(0, 1).

Writes adequacy_weightings.json to --out (default experiments/output/model_adequacy/) and, unless
--quick, experiments/results/adequacy_weightings.json.

    python experiments/adequacy_weightings.py [--quick] [--replicates R] [--jobs J]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from scipy import stats

from memdiff.fit import fit_moments

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "experiments"))
from bench_solver import machine  # noqa: E402
from model_adequacy import OBSERVER, observe, window  # noqa: E402

CASES = {"brownian": ("fickian", "fractional"), "two_state_all": ("jeffreys", "fickian"),
         "ctrw": ("fractional", "gaussian_anomalous"), "fbm": ("gaussian_anomalous", "fractional")}
SETTINGS = (("full", "hotelling"), ("full", "bootstrap"), ("diagonal", "bootstrap"))


def one(job):
    truth, rep = job
    t = window(2.0)
    m = observe(truth, 1000, t, [17, list(CASES).index(truth), rep])
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for model in CASES[truth]:
            for weighting, method in SETTINGS:
                r = fit_moments(t, m, model=model, observer=OBSERVER.get(truth, "mobile"), weighting=weighting,
                                p_method=method, seed=rep)
                out[f"{model}|{weighting}|{method}"] = r.p_value
    return truth, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--replicates", type=int, default=60)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "experiments" / "output" / "model_adequacy")
    args = ap.parse_args(argv)
    reps = 3 if args.quick else args.replicates
    jobs = [(truth, rep) for truth in CASES for rep in range(reps)]
    start = time.perf_counter()
    with Pool(args.jobs) as pool:
        records = pool.map(one, jobs, chunksize=1)
    result = {"machine": machine(), "wall_seconds": time.perf_counter() - start, "replicates": reps, "rows": []}
    print("| truth | model | weighting | p-value | p < 0.01 | KS p (true model) |\n|---|---|---|---|---|---|")
    for truth, models in CASES.items():
        for i, model in enumerate(models):
            for weighting, method in SETTINGS:
                ps = np.array([r[f"{model}|{weighting}|{method}"] for tr, r in records if tr == truth])
                row = {"truth": truth, "model": model, "true_model": i == 0, "weighting": weighting,
                       "p_method": method, "rejected": float(np.mean(ps < 0.01))}
                ks = ""
                if i == 0:
                    row["ks_p"] = float(stats.kstest(ps, "uniform").pvalue)
                    ks = f"{row['ks_p']:.3g}"
                result["rows"].append(row)
                tag = "true" if i == 0 else "wrong"
                print(f"| {truth} | {model} ({tag}) | {weighting} | {method} | {row['rejected']:.2f} | {ks} |")
    print(f"wall {result['wall_seconds']:.0f} s")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "adequacy_weightings.json").write_text(json.dumps(result, indent=1))
    print(f"wrote {args.out / 'adequacy_weightings.json'}")
    if not args.quick:
        (ROOT / "experiments" / "results" / "adequacy_weightings.json").write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
