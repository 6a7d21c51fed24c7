"""Fitted exponential sums: a tempered residence-time kernel on 200 cells x 10^6 steps.

The kernel ``Tempered(D=1, k=200, gamma=0.6, tau=1e-3, cutoff=1)`` (Mittag-Leffler bed times
tempered at t = 1; DESIGN.md §6) has no exact exponential sum; the ``"exponential"`` scheme runs it
with the sum of :func:`memdiff.quadrature.fit_exponential_sum` on the lags [dt, t_final]. Measured:
the fit (median of ``--repeats`` fits from an empty cache), the solve (median of ``--repeats``
runs after a warm-up that compiles the loop and fits the sum), the number of terms, the fit's
error, and the solution's error at t_final against the exact semi-discrete solution (DCT modes of
the grid's Laplacian times :func:`memdiff.exact.laplace_modes`). The ``"product"`` scheme would
need O(N^2) work for the same run: its estimate is printed (it refuses above 1e12 multiply-adds).
Prints the machine, the versions and a table; writes JSON.

    python experiments/bench/fitted.py [--quick] [--repeats 3] [--tol 1e-8] [--out experiments/results/bench_fitted.json]

``--quick`` takes 10^4 steps and one run (a smoke test).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy.fft import dct, idct

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bench_solver import machine  # noqa: E402

import memdiff  # noqa: E402
from memdiff import exact, kernels, quadrature  # noqa: E402
from memdiff.quadrature import fitted  # noqa: E402

KERNEL = kernels.Tempered(D=1.0, k=200.0, gamma=0.6, tau=1e-3, cutoff=1.0)
N_CELLS = 200
T_FINAL = 1.0


def semi_discrete(kernel, grid, c0, t):
    """Exact space-discrete solution: DCT-II modes of the grid's Laplacian times the Laplace-exact factors."""
    modes = exact.laplace_modes(kernel, grid.laplacian_eigenvalues(), [t])[0]
    return idct(dct(c0, type=2, norm="ortho") * modes, type=2, norm="ortho")


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--tol", type=float, default=quadrature.fitted.DEFAULT_TOL)
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "results" / "bench_fitted.json")
    args = p.parse_args(argv)
    n_steps, repeats = (10_000, 1) if args.quick else (1_000_000, args.repeats)
    dt = T_FINAL / n_steps
    res = {"machine": machine(), "load_average_1min": os.getloadavg()[0],  # other processes share the cores
           "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"), "quick": args.quick,
           "kernel": repr(KERNEL), "n_cells": N_CELLS, "n_steps": n_steps, "dt": dt, "t_final": T_FINAL, "tol": args.tol}
    m = res["machine"]
    print(f"machine: {m['cpu']} ({m['cores']} cores), {m['platform']}, load average {res['load_average_1min']:.2f}")
    print(f"python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, numba {m['numba']}, memdiff {m['memdiff']}")

    fit_wall, fit_cpu = [], []
    for _ in range(max(repeats, 1)):
        fitted._fit_cached.cache_clear()  # time the fit itself, not the cache
        t0, c0_ = time.perf_counter(), time.process_time()
        fit = quadrature.fit_exponential_sum(KERNEL, dt, T_FINAL, tol=args.tol)
        fit_wall.append(time.perf_counter() - t0)
        fit_cpu.append(time.process_time() - c0_)

    grid = memdiff.Grid(N_CELLS)
    c0 = np.exp(-grid.z**2 / 0.02)

    def run():
        return memdiff.solve(KERNEL, grid, c0, t_final=T_FINAL, dt=dt, tol=args.tol, save_at=[0.0, T_FINAL])

    sol = run()  # warm-up: the numba cache and the (cached) fit
    solve_wall, solve_cpu = [], []
    for _ in range(repeats):
        t0, c0_ = time.perf_counter(), time.process_time()
        sol = run()
        solve_wall.append(time.perf_counter() - t0)
        solve_cpu.append(time.process_time() - c0_)
    ref = semi_discrete(KERNEL, grid, c0, T_FINAL)
    error = float(np.max(np.abs(sol.c[-1] - ref)))
    mass = float(abs(grid.integrate(sol.c[-1]) - grid.integrate(c0)) / grid.integrate(c0))
    product_work = 0.5 * float(n_steps) ** 2 * N_CELLS
    res.update({
        "scheme": sol.scheme, "n_terms": fit.n_terms, "fit_method": fit.method, "fit_error": fit.error,
        "fit_t_low": fit.t_low, "rates": fit.rates.tolist(), "weights": fit.weights.tolist(),
        "fit_median_s": statistics.median(fit_wall), "fit_runs_s": fit_wall, "fit_median_cpu_s": statistics.median(fit_cpu),
        "solve_median_s": statistics.median(solve_wall), "solve_runs_s": solve_wall,
        "solve_median_cpu_s": statistics.median(solve_cpu),
        "cell_steps_per_s": N_CELLS * n_steps / statistics.median(solve_wall),
        "max_abs_error_vs_semi_discrete": error, "max_c0": float(np.max(c0)), "relative_mass_change": mass,
        "product_multiply_adds_estimate": product_work,
    })
    print(f"\n{KERNEL!r}, {N_CELLS} cells x {n_steps} steps (dt = {dt:g}, t_final = {T_FINAL:g}), scheme {sol.scheme!r}, "
          f"tol = {args.tol:g}; medians of {repeats} run(s)")
    rows = [("terms (fitted sum)", f"{fit.n_terms}  ({fit.method}, t in [{fit.t_low:.0e}, {T_FINAL:g}])"),
            ("fit error max t|dK|/D_s", f"{fit.error:.2e}"),
            ("fit time (wall / cpu)", f"{res['fit_median_s']:.2f} s / {res['fit_median_cpu_s']:.2f} s"),
            ("solve time (wall / cpu)", f"{res['solve_median_s']:.2f} s / {res['solve_median_cpu_s']:.2f} s"),
            ("cell-steps per second", f"{res['cell_steps_per_s']:.3g}"),
            ("max |c - semi-discrete| at t_final", f"{error:.2e}  (max c0 = {np.max(c0):g})"),
            ("relative mass change", f"{mass:.1e}"),
            ("product scheme, same run", f"~{product_work:.1e} multiply-adds (~{product_work / 3e8:.1e} s at 3e8/s)")]
    for name, value in rows:
        print(f"  {name:36s} {value}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=1) + "\n")
    print(f"\nwrote {args.out}")
    return res


if __name__ == "__main__":
    main()
