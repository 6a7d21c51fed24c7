"""Solver throughput: Jeffreys (exponential history) and direct GL / L1 sums.

Prints the machine, the versions and a table; writes JSON. Speed targets are
checked here, never in timed tests (machines are shared and noisy): each case
is run ``--repeats`` times after a warm-up (numba compile / cache load) and the
median is reported.

    python experiments/bench_solver.py [--repeats 3] [--out experiments/results/bench_solver.json] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np
import scipy

import memdiff
from memdiff import kernels


def machine() -> dict:
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "memdiff": memdiff.__version__,
    }


def timed(run, repeats: int) -> tuple[float, list[float]]:
    run()  # warm-up: compile or load the numba cache
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def band(grid):
    return np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="10x fewer steps (smoke test)")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "bench_solver.json")
    args = parser.parse_args(argv)
    scale = 10 if args.quick else 1

    rows = []
    # Jeffreys: n_cells = 1000, 1e5 steps, target >= 5e7 cell-steps/s
    n_cells, n_steps = 1000, 100_000 // scale
    grid = memdiff.Grid(n_cells)
    kern = kernels.Jeffreys(D=1.0, k=1.0 / 5e-3, beta=1 / 9)
    t_final = 1e-5 * n_steps
    med, all_t = timed(lambda: memdiff.solve(kern, grid, band(grid), t_final=t_final, dt=1e-5, save_at=[t_final]), args.repeats)
    rows.append({"case": "jeffreys exponential", "n_cells": n_cells, "n_steps": n_steps, "median_s": med,
                 "times_s": all_t, "cell_steps_per_s": n_cells * n_steps / med, "target": ">= 5e7 cell-steps/s"})

    # direct GL and L1: n_cells = 200, 1e4 steps, target <= 10 s each
    n_cells, n_steps = 200, 10_000 // scale
    grid = memdiff.Grid(n_cells)
    pl = kernels.PowerLaw(D_alpha=1.0, alpha=2 / 3)
    for scheme in ("gl", "l1"):
        med, all_t = timed(
            lambda scheme=scheme: memdiff.solve(pl, grid, band(grid), t_final=0.1, dt=0.1 / n_steps, scheme=scheme, save_at=[0.1]),
            args.repeats,
        )
        rows.append({"case": f"power law {scheme} (direct sums)", "n_cells": n_cells, "n_steps": n_steps, "median_s": med,
                     "times_s": all_t, "cell_steps_per_s": n_cells * n_steps / med, "target": "<= 10 s"})

    result = {"machine": machine(), "quick": args.quick, "repeats": args.repeats, "results": rows}
    m = result["machine"]
    print(f"machine: {m['cpu']} ({m['cores']} cores), {m['platform']}")
    print(f"python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, numba {m['numba']}, memdiff {m['memdiff']}")
    print(f"{'case':34s} {'n_cells':>8s} {'n_steps':>8s} {'median s':>10s} {'cell-steps/s':>14s}  target")
    for r in rows:
        print(f"{r['case']:34s} {r['n_cells']:8d} {r['n_steps']:8d} {r['median_s']:10.3f} {r['cell_steps_per_s']:14.3e}  {r['target']}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out}")
    return result


if __name__ == "__main__":
    main()
