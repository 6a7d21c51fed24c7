"""Can memdiff say "none of these models" when that is the truth? Verdicts on tracked grains.

Truths (free line, exact in time, memdiff.particles), each with the candidate model that describes
it (None: no candidate does):

==================  =====================================================  ======================
truth               grains                                                 its model
==================  =====================================================  ======================
brownian            Brownian motion, D = 1 (``sbm`` with alpha = 1)        fickian
two_state_all       two-state grains (D = 1, k = 0.9, beta = 1/9), all     jeffreys (observer all)
two_state_mobile    the same, only the flowing layer seen (~n seen)        jeffreys (mobile)
ctrw                Mittag-Leffler CTRW, alpha = 1/2, D_alpha = 1,         fractional
                    tau = 1e-5 t_min (1/N < 0.3 % of alpha2)
fbm                 fractional Brownian motion, alpha = 1/2, K = 1         gaussian_anomalous
sbm                 scaled Brownian motion, alpha = 1/2, K = 1             gaussian_anomalous
renewal_gamma       renewal grains, Gamma(1/2) bed stays of mean 1/(k beta) None (no candidate has
                    (D = 1, k = 0.9), flowing layer seen                   this memory)
==================  =====================================================  ======================

For each (n, w) -- n grains seen at each time, a window of w decades centred on t = 1 sampled at 10
log-spaced times -- R replicates: moments with their joint covariance
(memdiff.analysis.displacement_moments), every candidate (memdiff.fit.CANDIDATES) fitted to MSD and
alpha2 together (memdiff.fit.fit_moments, default p-values: the studentised bootstrap over grains),
and the verdict of memdiff.fit.compare: the best adequate model (p >= 0.01) or "none".

Reported: the confusion matrix of verdicts; with the truth's model removed from the candidates, how
often the verdict is "none"; calibration: the KS test of the true model's p-values against U(0, 1).

Writes model_adequacy.json to --out (default experiments/output/model_adequacy/) and, unless
--quick, experiments/results/model_adequacy.json and the tables in docs/model-adequacy.md.

    python experiments/model_adequacy.py [--quick] [--replicates R] [--jobs J] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from scipy import stats

from memdiff import particles, residence
from memdiff.fit import CANDIDATES, compare

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "experiments"))
from bench_solver import machine  # noqa: E402

BETA, K_RATE = 1.0 / 9.0, 0.9
N_TIMES = 10
ALPHA_LEVEL = 0.01
TRUTHS = {"brownian": "fickian", "two_state_all": "jeffreys", "two_state_mobile": "jeffreys", "ctrw": "fractional",
          "fbm": "gaussian_anomalous", "sbm": "gaussian_anomalous", "renewal_gamma": None}
OBSERVER = {"two_state_all": "all"}
VERDICTS = CANDIDATES + ("none",)


def window(w):
    return np.geomspace(10.0 ** (-w / 2), 10.0 ** (w / 2), N_TIMES)


def observe(truth, n, t, seed):
    """The moments (with covariance) of n grains seen at each time."""
    rng = np.random.default_rng(seed)
    inf = math.inf
    if truth == "brownian":
        s = particles.sbm(n, alpha=1.0, K=1.0, t=t, L=inf, seed=rng)
    elif truth in ("two_state_all", "two_state_mobile"):
        mobile = truth == "two_state_mobile"
        p = BETA / (1.0 + BETA)
        s = particles.two_state(int(math.ceil(n / p)) if mobile else n, D=1.0, k=K_RATE, beta=BETA, t=t, L=inf,
                                seed=rng)
        return s.moments("mobile" if mobile else "all", covariance=True)
    elif truth == "ctrw":
        s = particles.ctrw(n, alpha=0.5, D_alpha=1.0, t=t, L=inf, tau=1e-5 * t[0], seed=rng)
    elif truth == "fbm":
        s = particles.fbm(n, alpha=0.5, K=1.0, t=t, L=inf, seed=rng)
    elif truth == "sbm":
        s = particles.sbm(n, alpha=0.5, K=1.0, t=t, L=inf, seed=rng)
    elif truth == "renewal_gamma":
        bed = residence.Gamma(shape=0.5, mean=1.0 / (K_RATE * BETA))
        p = 1.0 / (1.0 + K_RATE * bed.mean)
        s = particles.renewal(int(math.ceil(n / p)), D=1.0, k=K_RATE, bed=bed, t=t, L=inf, seed=rng)
        return s.moments("mobile", covariance=True)
    else:
        raise ValueError(truth)
    return s.moments(covariance=True)


def one(job):
    """Fit every candidate to one replicate: p-values and BIC per model."""
    truth, n, w, rep = job
    t = window(w)
    seed = [list(TRUTHS).index(truth), n, int(10 * w), rep]
    m = observe(truth, n, t, seed)
    out = {"p": {}, "bic": {}, "method": None}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the few-grain bootstrap fallback says so for every fit
        try:
            c = compare(t, m, models=CANDIDATES, observer=OBSERVER.get(truth, "mobile"), seed=rep, alpha=ALPHA_LEVEL)
        except ValueError as exc:
            return truth, n, w, rep, {"error": str(exc)}
    for r in c.results:
        out["p"][r.model] = r.p_value
        out["bic"][r.model] = r.bic
        out["method"] = r.p_method
    return truth, n, w, rep, out


def verdict(rec, candidates):
    """The best adequate candidate by BIC, or "none"."""
    ok = [m for m in candidates if rec["p"][m] >= ALPHA_LEVEL]
    return min(ok, key=lambda m: rec["bic"][m]) if ok else "none"


def summarise(records, truths):
    out = {}
    for truth in truths:
        recs = [r for r in records if r[0] == truth and "error" not in r[1]]
        if not recs:
            continue
        recs = [r[1] for r in recs]
        model = TRUTHS[truth]
        counts = {v: 0 for v in VERDICTS}
        for r in recs:
            counts[verdict(r, CANDIDATES)] += 1
        row = {"replicates": len(recs), "verdicts": counts, "p_method": recs[0]["method"]}
        if model is not None:
            row["recovered"] = counts[model] / len(recs)
            ps = np.array([r["p"][model] for r in recs])
            row["calibration_ks_p"] = float(stats.kstest(ps, "uniform").pvalue)
            row["true_p_below_0.01"] = float(np.mean(ps < 0.01))
            without = tuple(m for m in CANDIDATES if m != model)
            row["none_when_removed"] = float(np.mean([verdict(r, without) == "none" for r in recs]))
            row["removed_picks"] = {v: sum(verdict(r, without) == v for r in recs) for v in without + ("none",)}
        else:
            row["none"] = counts["none"] / len(recs)
        out[truth] = row
    return out


def table(summary, title):
    lines = [f"**{title}**", "", "| truth | its model | " + " | ".join(VERDICTS) + " | recovered | none when removed "
             "| calibration KS p |", "|---" * (len(VERDICTS) + 5) + "|"]
    for truth, row in summary.items():
        model = TRUTHS[truth] or "—"
        cells = [str(row["verdicts"][v]) for v in VERDICTS]
        rec = f"{row['recovered']:.3f}" if "recovered" in row else "—"
        rem = f"{row['none_when_removed']:.3f}" if "none_when_removed" in row else f"(none: {row['none']:.3f})"
        ks = f"{row['calibration_ks_p']:.3f}" if "calibration_ks_p" in row else "—"
        lines.append(f"| {truth} | {model} | " + " | ".join(cells) + f" | {rec} | {rem} | {ks} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="a few replicates of the main case (for the tests)")
    ap.add_argument("--replicates", type=int, default=200)
    ap.add_argument("--side-replicates", type=int, default=50, help="replicates of the grain and window scans")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "experiments" / "output" / "model_adequacy")
    args = ap.parse_args(argv)
    truths = list(TRUTHS)
    if args.quick:
        cases = {"main": (1000, 2.0, 3)}
        truths = ["two_state_all", "fbm"]
    else:
        cases = {"main": (1000, 2.0, args.replicates), "100 grains": (100, 2.0, args.side_replicates),
                 "10^4 grains": (10_000, 2.0, args.side_replicates), "one decade": (1000, 1.0, args.side_replicates),
                 "three decades": (1000, 3.0, args.side_replicates)}
    jobs = [(truth, n, w, rep) for (n, w, reps) in cases.values() for truth in truths for rep in range(reps)]
    start = time.perf_counter()
    records = []
    with Pool(args.jobs) as pool:
        for i, rec in enumerate(pool.imap_unordered(one, jobs, chunksize=2)):
            records.append(rec)
            if (i + 1) % 100 == 0:
                print(f"  {i + 1}/{len(jobs)} replicates, {time.perf_counter() - start:.0f} s", flush=True)
    wall = time.perf_counter() - start
    result = {"machine": machine(), "wall_seconds": wall, "alpha_level": ALPHA_LEVEL, "n_times": N_TIMES,
              "candidates": list(CANDIDATES), "cases": {}}
    text = []
    for name, (n, w, reps) in cases.items():
        recs = [(r[0], r[4]) for r in records if r[1] == n and r[2] == w]
        errors = [r for r in recs if "error" in r[1]]
        summary = summarise(recs, truths)
        result["cases"][name] = {"n_grains": n, "decades": w, "replicates": reps, "summary": summary,
                                 "errors": [e[1]["error"] for e in errors][:5], "n_errors": len(errors)}
        t = table(summary, f"{name}: {n} grains seen per time, {w:g} decades, {reps} replicates")
        text.append(t)
        print(t + "\n")
    print(f"wall {wall:.0f} s")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "model_adequacy.json").write_text(json.dumps(result, indent=1))
    print(f"wrote {args.out / 'model_adequacy.json'}")
    if not args.quick:
        (ROOT / "experiments" / "results" / "model_adequacy.json").write_text(json.dumps(result, indent=1))
        (args.out / "tables.md").write_text("\n\n".join(text) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
