"""What the verdicts of the model-adequacy study say beyond the model they name.

On the replicates of ``experiments/model_adequacy.py``'s main case (1000 grains seen per time, two
decades, the same truths and the same seeds), ``memdiff.fit.compare``'s verdict is read for its two
caveats:

* "within 2σ of 1": the model named is a power law in time (fractional, Gaussian anomalous) whose
  α is within 2 standard errors of 1, with Fickian also adequate, so the data do not tell the
  spreading from Fickian;
* "do not determine": a parameter of the model named has a standard error above its value.

Reported per truth: the verdicts (the model named, or "none"), and how many carry each caveat, by
the model named. A verdict that names the truth's model without a caveat is what a careful reader
can take at face value; on Brownian grains, a caveat says why the model named is not evidence
against Fickian.

Writes verdict_clauses.json to --out (default experiments/output/verdict_clauses/) and, unless
--quick, experiments/results/verdict_clauses.json.

    python experiments/verdict_clauses.py [--quick] [--replicates R] [--jobs J] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from multiprocessing import Pool
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "experiments"))
import model_adequacy as study  # noqa: E402
from bench_solver import machine  # noqa: E402

from memdiff.fit import CANDIDATES, compare  # noqa: E402

N_GRAINS, DECADES = 1000, 2.0
CLAUSES = ("fickian_within_errors", "undetermined")  # the fields of memdiff.fit.Caveats


def one(job):
    """The verdict of one replicate of the study's main case: the model it names and its caveats
    (``Comparison.caveats``)."""
    truth, rep = job
    t = study.window(DECADES)
    m = study.observe(truth, N_GRAINS, t, [list(study.TRUTHS).index(truth), N_GRAINS, int(10 * DECADES), rep])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the few-grain bootstrap fallback says so for every fit
        c = compare(t, m, models=CANDIDATES, observer=study.OBSERVER.get(truth, "mobile"), seed=rep,
                    alpha=study.ALPHA_LEVEL)
    named = c.adequate[0] if c.adequate else "none"
    return truth, rep, named, {k: bool(getattr(c.caveats, k)) for k in CLAUSES}, c.verdict


def summarise(records):
    out = {}
    for truth in dict.fromkeys(r[0] for r in records):
        rows = [r for r in records if r[0] == truth]
        named = {}
        for r in rows:
            named[r[2]] = named.get(r[2], 0) + 1
        clauses = {k: {m: sum(r[3][k] for r in rows if r[2] == m) for m in named} for k in CLAUSES}
        plain = sum(1 for r in rows if r[2] == study.TRUTHS[truth] and not any(r[3].values()))
        out[truth] = {"replicates": len(rows), "its_model": study.TRUTHS[truth], "verdicts": named,
                      "clauses_by_model_named": clauses, "its_model_without_caveat": plain,
                      "examples": {k: next((r[4] for r in rows if r[3][k]), None) for k in CLAUSES}}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 replicates of two truths (for the tests)")
    ap.add_argument("--replicates", type=int, default=200)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "experiments" / "output" / "verdict_clauses")
    args = ap.parse_args(argv)
    truths, reps = (["brownian", "two_state_all"], 2) if args.quick else (list(study.TRUTHS), args.replicates)
    start = time.perf_counter()
    with Pool(args.jobs) as pool:
        records = pool.map(one, [(truth, rep) for truth in truths for rep in range(reps)], chunksize=2)
    wall = time.perf_counter() - start
    summary = summarise(records)
    result = {"machine": machine(), "wall_seconds": wall, "n_grains": N_GRAINS, "decades": DECADES,
              "replicates": reps, "alpha_level": study.ALPHA_LEVEL, "summary": summary}
    print(f"{'truth':>17}  {'named (count)':<60}  caveats")
    for truth, row in summary.items():
        named = ", ".join(f"{m} {n}" for m, n in row["verdicts"].items())
        caveats = "; ".join(f"{k}: " + ", ".join(f"{m} {n}" for m, n in by.items() if n)
                            for k, by in row["clauses_by_model_named"].items() if any(by.values())) or "none"
        print(f"{truth:>17}  {named:<60}  {caveats}")
    print(f"wall {wall:.0f} s")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "verdict_clauses.json").write_text(json.dumps(result, indent=1))
    print(f"wrote {args.out / 'verdict_clauses.json'}")
    if not args.quick:
        (ROOT / "experiments" / "results" / "verdict_clauses.json").write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
