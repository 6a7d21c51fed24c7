"""How often does model selection pick the true model from tracked grains?

Three microscopic truths: Brownian grains (D = 1), two-state grains (the Jeffreys picture,
D = 1, beta = 1/9, k = 0.9 so that the memory rate k(1+beta) = 1) observed in the flowing
layer, and the Mittag-Leffler CTRW (alpha = 2/3, D_alpha = 1). For each (n, w) — n grains
seen at each time, a window of w decades centred on the memory time t = 1 sampled at 12
log-spaced times — R replicates are simulated with memdiff.particles (exact in time, free
line), the MSD and its covariance across times are estimated from the sample
(memdiff.analysis.displacement_moments), the three models are fitted by generalised least
squares (memdiff.fit.fit_msd with sigma = the covariance) and ranked by BIC
(memdiff.fit.compare). The map is the fraction of replicates in which the generating model
ranks first.

Writes identifiability.png and identifiability.json to --out (default experiments/output/identifiability/).

    python experiments/identifiability.py [--quick] [--replicates R] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from memdiff import particles  # noqa: E402
from memdiff.fit import compare  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "experiments"))
from bench_solver import machine  # noqa: E402

BETA, K, ALPHA = 1.0 / 9.0, 0.9, 2.0 / 3.0
TRUTHS = {"brownian": "fickian", "two_state": "jeffreys", "ctrw": "fractional"}
N_TIMES = 12


def window(w):
    return np.geomspace(10.0 ** (-w / 2), 10.0 ** (w / 2), N_TIMES)


def observe(truth, n, t, rng):
    """MSD and its covariance across times, from n grains seen at each time."""
    if truth == "brownian":
        steps = rng.standard_normal((t.size, n)) * np.sqrt(2.0 * np.diff(t, prepend=0.0))[:, None]
        m = particles_moments(np.cumsum(steps, axis=0))
    elif truth == "two_state":
        # grains seen in the flowing layer: about p of those tracked are there at any time
        p = BETA / (1.0 + BETA)
        s = particles.two_state(int(math.ceil(n / p)), D=1.0, k=K, beta=BETA, t=t, L=math.inf, seed=rng)
        m = s.moments("mobile", covariance=True)
    else:
        # about 200 jumps by the last time: the MSD is exact at any tau
        tau = t[-1] * (200 * math.gamma(1 + ALPHA)) ** (-1 / ALPHA)
        s = particles.ctrw(n, alpha=ALPHA, D_alpha=1.0, t=t, L=math.inf, seed=rng, tau=tau)
        m = s.moments(covariance=True)
    return m.msd, m.msd_cov


def particles_moments(x):
    from memdiff.analysis import displacement_moments

    return displacement_moments(x, covariance=True)


def run(ns, ws, replicates, seed):
    rng = np.random.default_rng(seed)
    rate = {truth: np.zeros((len(ns), len(ws))) for truth in TRUTHS}
    chosen = {truth: {} for truth in TRUTHS}
    for truth, model in TRUTHS.items():
        for i, n in enumerate(ns):
            for j, w in enumerate(ws):
                t = window(w)
                picks = []
                for _ in range(replicates):
                    msd, cov = observe(truth, n, t, rng)
                    picks.append(compare(t, msd, sigma=cov).best.model)
                rate[truth][i, j] = np.mean([p == model for p in picks])
                chosen[truth][f"n={n},w={w}"] = {m: picks.count(m) for m in TRUTHS.values()}
            print(f"{truth:>10} n={n:>6}: " + "  ".join(f"w={w}: {rate[truth][i, j]:.2f}" for j, w in enumerate(ws)),
                  flush=True)
    return rate, chosen


def plot(rate, ns, ws, replicates, path):
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.9), constrained_layout=True, sharey=True)
    for ax, (truth, model) in zip(axes, TRUTHS.items()):
        im = ax.imshow(rate[truth], origin="lower", vmin=0, vmax=1, cmap="viridis", aspect="auto")
        for i in range(len(ns)):
            for j in range(len(ws)):
                v = rate[truth][i, j]
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=8, color="w" if v < 0.6 else "k")
        ax.set_xticks(range(len(ws)), [f"{w:g}" for w in ws])
        ax.set_yticks(range(len(ns)), [f"{n:g}" for n in ns])
        ax.set_xlabel("window [decades around the memory time]")
        ax.set_title(f"truth: {truth.replace('_', '-')} → {model}", fontsize=10)
    axes[0].set_ylabel("grains seen per time")
    fig.colorbar(im, ax=axes, label="correct-selection rate (BIC)", shrink=0.9)
    fig.suptitle(f"Model selection from tracked-grain MSD (GLS, {N_TIMES} times, {replicates} replicates; "
                 f"β = 1/9, α = 2/3)", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a 2x2 map with 2 replicates (seconds: the plumbing, not the rates)")
    ap.add_argument("--replicates", type=int, default=40)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", type=Path, default=ROOT / "experiments" / "output" / "identifiability")
    args = ap.parse_args(argv)
    if args.quick:
        ns, ws, R = [100, 1000], [1.0, 3.0], 2
    else:
        ns, ws, R = [100, 300, 1000, 3000, 10000], [0.5, 1.0, 2.0, 3.0, 4.0], args.replicates
    t0 = time.perf_counter()
    rate, chosen = run(ns, ws, R, args.seed)
    wall = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    plot(rate, ns, ws, R, args.out / "identifiability.png")
    result = {"machine": machine(), "wall_s": wall, "replicates": R, "n": ns, "window_decades": ws,
              "n_times": N_TIMES, "beta": BETA, "k": K, "alpha": ALPHA, "seed": args.seed,
              "rate": {truth: rate[truth].tolist() for truth in TRUTHS}, "choices": chosen}
    (args.out / "identifiability.json").write_text(json.dumps(result, indent=1))
    print(f"{wall:.0f} s; wrote {args.out}")


if __name__ == "__main__":
    main()
