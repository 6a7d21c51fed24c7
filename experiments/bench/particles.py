"""Tagged-grain Monte Carlo benchmarks: memdiff.particles.two_state and ctrw.

Prints the machine and one table of median wall times (3 repeats, after a warm-up
call that loads the numba cache) for 1e4, 1e5 and 1e6 grains at 10 output times,
with the throughput in grain-outputs/s and in random events (switches or jumps)/s,
and the peak NumPy memory (tracemalloc) of one 1e6-grain run; writes JSON.

    python experiments/bench/particles.py [--quick] [--out experiments/results/bench_particles.json]

``--quick`` runs 1e3 and 1e4 grains once each (a smoke test, seconds).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bench_solver import machine

from memdiff import particles

T = np.linspace(0.1, 1.0, 10)
TWO_STATE = {"D": 1.0, "k": 100.0, "beta": 1.0 / 9.0}  # Da = 0.01
CTRW = {"alpha": 2.0 / 3.0, "D_alpha": 1.0}  # default tau: 1000 expected jumps by t = 1


def run(model: str, n: int):
    if model == "two_state":
        return particles.two_state(n, t=T, seed=1, **TWO_STATE)
    return particles.ctrw(n, t=T, seed=1, **CTRW)


def expected_events(model: str, sample) -> float:
    """Random events per grain by max(t): switches (from equilibrium) or jumps."""
    t_max = float(T.max())
    if model == "two_state":
        k, beta = TWO_STATE["k"], TWO_STATE["beta"]
        return 2.0 * k * beta / (1.0 + beta) * t_max  # equilibrium switching rate
    alpha, tau = CTRW["alpha"], sample.params["tau"]
    return (t_max / tau) ** alpha / math.gamma(1.0 + alpha)


def timed(fn, repeats: int):
    fn()  # warm-up: compile or load the numba cache
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, out


def peak_memory(model: str, n: int) -> float:
    tracemalloc.start()
    run(model, n)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "results" / "bench_particles.json")
    args = p.parse_args(argv)
    sizes = (1_000, 10_000) if args.quick else (10_000, 100_000, 1_000_000)
    repeats = 1 if args.quick else 3
    res = {"machine": machine(), "quick": args.quick, "t": T.tolist(), "two_state": TWO_STATE, "ctrw": CTRW, "rows": []}
    m = res["machine"]
    print(f"machine: {m['cpu']} ({m['cores']} cores), {m['platform']}")
    print(f"python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, memdiff {m['memdiff']}")
    print(f"\n{len(T)} output times up to t = {T.max():g}; two_state {TWO_STATE}; ctrw {CTRW}, default tau; "
          f"median of {repeats}, single thread")
    print(f"  {'model':9s} {'n':>9s} {'wall s':>9s} {'grain-outputs/s':>16s} {'events/grain':>13s} {'events/s':>10s}")
    for model in ("two_state", "ctrw"):
        for n in sizes:
            wall, times, sample = timed(lambda model=model, n=n: run(model, n), repeats)
            events = expected_events(model, sample)
            row = {"model": model, "n_particles": n, "n_t": T.size, "median_s": wall, "times_s": times,
                   "grain_outputs_per_s": n * T.size / wall, "events_per_grain": events,
                   "events_per_s": n * events / wall}
            res["rows"].append(row)
            print(f"  {model:9s} {n:9d} {wall:9.3f} {row['grain_outputs_per_s']:16.3e} {events:13.1f} {row['events_per_s']:10.3e}")
    n_big = sizes[-1]
    res["peak_memory"] = {"n_particles": n_big}
    print(f"\npeak NumPy memory (tracemalloc), {n_big} grains, {T.size} output times "
          f"(outputs: x {T.size * n_big * 8 / 2**20:.1f} MiB + mobile {T.size * n_big / 2**20:.1f} MiB)")
    for model in ("two_state", "ctrw"):
        mib = res["peak_memory"][f"{model}_MiB"] = peak_memory(model, n_big)
        print(f"  {model:9s} {mib:8.1f} MiB")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2, default=float))
    print(f"\nwrote {args.out}")
    return res


if __name__ == "__main__":
    main()
