"""Fast history benchmarks: SOE against direct L1, long SOE runs, a work-precision
comparison with pycaputo, and the SOE inner loop against this machine's peak.

Prints the machine, the versions and one table per part; writes JSON.

    python experiments/bench/run.py [--quick] [--skip-pycaputo] [--out experiments/results/bench_history.json]

``--quick`` shrinks every problem (a smoke test, seconds); the numbers quoted in
docs/solver.md come from a full run. pycaputo is a benchmark-only dependency
(``pip install pycaputo``); without it that part is reported as skipped.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from numba import njit
from scipy.fft import dct, idct

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bench_solver import machine  # noqa: E402

import memdiff  # noqa: E402
from memdiff import kernels  # noqa: E402
from memdiff.exact import fractional_modes  # noqa: E402
from memdiff.quadrature import soe_approximation  # noqa: E402

ALPHA = 2.0 / 3.0


def band(grid):
    return np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)


def timed(fn, repeats=1):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def semi_discrete_reference(c0, grid, t):
    """Exact solution of the space-discrete fractional problem: DCT modes times E_α(-x t^α)."""
    x = grid.laplacian_eigenvalues()
    return idct(dct(c0, type=2, norm="ortho") * fractional_modes(x, t, alpha=ALPHA), type=2, norm="ortho")


def soe_vs_l1(quick: bool) -> dict:
    n_cells, N, tol = 200, (2000 if quick else 20_000), 1e-10
    grid = memdiff.Grid(n_cells)
    kern = kernels.PowerLaw(1.0, ALPHA)
    run = lambda scheme, **kw: memdiff.solve(kern, grid, band(grid), t_final=1.0, dt=1.0 / N, scheme=scheme, save_at=[0.25, 0.5, 1.0], **kw)
    run("soe", tol=tol)  # compile
    t_soe, soe = timed(lambda: run("soe", tol=tol))
    t_l1, l1 = timed(lambda: run("l1"))
    diff = float(np.abs(soe.c - l1.c).max() / np.abs(l1.c).max())
    return {"n_cells": n_cells, "n_steps": N, "tol": tol, "soe_s": t_soe, "l1_s": t_l1, "speedup": t_l1 / t_soe,
            "max_rel_difference": diff, "bound_10tol": 10 * tol, "within_bound": diff <= 10 * tol}


def soe_long(quick: bool) -> dict:
    n_cells, N, tol = 200, (20_000 if quick else 1_000_000), 1e-10
    grid = memdiff.Grid(n_cells)
    kern = kernels.PowerLaw(1.0, ALPHA)
    tracemalloc.start()
    t, sol = timed(lambda: memdiff.solve(kern, grid, band(grid), t_final=1.0, dt=1.0 / N, scheme="soe", tol=tol, save_at=[1.0]))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    M = soe_approximation(1.0 - ALPHA, 1.0 / N, 1.0, tol).n_terms
    err = float(np.abs(sol.c[-1] - semi_discrete_reference(band(grid), grid, 1.0)).max())
    return {"n_cells": n_cells, "n_steps": N, "tol": tol, "n_terms": M, "wall_s": t, "peak_numpy_MiB": peak / 2**20,
            "history_state_MiB": M * (n_cells - 1) * 8 / 2**20, "direct_history_would_be_MiB": N * (n_cells - 1) * 8 / 2**20,
            "error_vs_semi_discrete": err, "mode_updates_per_s": N * (n_cells - 1) * M / t}


def pycaputo_comparison(quick: bool) -> dict:
    try:
        import pycaputo  # noqa: F401
        from pycaputo.controller import make_fixed_controller
        from pycaputo.derivatives import CaputoDerivative
        from pycaputo.events import StepCompleted
        from pycaputo.fode import caputo
        from pycaputo.stepping import evolve
        from importlib.metadata import version
    except ImportError:
        return {"skipped": "pycaputo is not installed (pip install pycaputo)"}
    n_cells = 100
    grid = memdiff.Grid(n_cells)
    c0 = band(grid)
    n, dz = n_cells, grid.dz
    A = (np.diag(-2.0 * np.ones(n)) + np.diag(np.ones(n - 1), 1) + np.diag(np.ones(n - 1), -1))
    A[0, 0] = A[-1, -1] = -1.0
    A /= dz**2
    kern = kernels.PowerLaw(1.0, ALPHA)
    rows = []
    for N in ((100, 300) if quick else (100, 1000, 10_000)):
        m = caputo.L1(ds=tuple(CaputoDerivative(ALPHA) for _ in range(n)), control=make_fixed_controller(1.0 / N, tfinal=1.0),
                      source=lambda t, y: A @ y, y0=(c0.copy(),), source_jac=lambda t, y: A)

        def run_pycaputo(m=m):
            last = None
            for ev in evolve(m):
                if isinstance(ev, StepCompleted):
                    last = ev
            return last

        t_py, last = timed(run_pycaputo)
        err_py = float(np.abs(last.y - semi_discrete_reference(c0, grid, last.t)).max())
        row = {"n_steps": N, "pycaputo_s": t_py, "pycaputo_error": err_py, "pycaputo_t_end": float(last.t)}
        for scheme in ("l1", "soe"):
            memdiff.solve(kern, grid, c0, t_final=1.0, dt=1.0 / N, scheme=scheme)  # compile / warm
            t_md, sol = timed(
                lambda N=N, scheme=scheme: memdiff.solve(kern, grid, c0, t_final=1.0, dt=1.0 / N, scheme=scheme, save_at=[1.0]),
                repeats=3,
            )
            row[f"memdiff_{scheme}_s"] = t_md
            row[f"memdiff_{scheme}_error"] = float(np.abs(sol.c[-1] - semi_discrete_reference(c0, grid, 1.0)).max())
            row[f"speedup_{scheme}"] = t_py / t_md
        rows.append(row)
    return {"pycaputo_version": version("pycaputo"), "n_cells": n_cells, "alpha": ALPHA, "rows": rows,
            "note": "pycaputo's implicit L1 (default settings) on the same space-discrete system; same "
                    "scheme, so equal N gives equal error and the speed ratio at equal N is the ratio at equal error"}


@njit(cache=True)
def _peak_loop(U, decay, gain, F, reps):
    """The SOE update U = d U + g F with no solve around it, faces outer and nodes inner (the
    reference of earlier runs: U is (M, n-1), so this walks across memory)."""
    M, nf = U.shape
    for _ in range(reps):
        for i in range(nf):
            f = F[i]
            for m in range(M):
                U[m, i] = decay[m] * U[m, i] + gain[m] * f
    return U[0, 0]


@njit(cache=True)
def _peak_loop_along_memory(U, decay, gain, F, reps):
    """The same update, nodes outer and faces inner: along memory, the fastest order of this loop
    on this machine, and the fair reference for the solver's own sweep (which runs this order)."""
    M, nf = U.shape
    for _ in range(reps):
        for m in range(M):
            d, g = decay[m], gain[m]
            Um = U[m]
            for i in range(nf):
                Um[i] = d * Um[i] + g * F[i]
    return U[0, 0]


def throughput(long_result: dict) -> dict:
    M, nf = long_result["n_terms"], long_result["n_cells"] - 1
    d, g, F = np.full(M, 0.999), np.full(M, 1e-3), np.ones(nf)
    reps = 20_000
    out = {"soe_mode_updates_per_s": long_result["mode_updates_per_s"]}
    for key, loop in (("peak", _peak_loop), ("peak_along_memory", _peak_loop_along_memory)):
        U = np.zeros((M, nf))
        loop(U, d, g, F, 1)
        t, _ = timed(lambda loop=loop, U=U: loop(U, d, g, F, reps), repeats=3)
        out[f"{key}_mode_updates_per_s"] = reps * M * nf / t
    out["fraction_of_peak"] = out["soe_mode_updates_per_s"] / out["peak_mode_updates_per_s"]
    out["fraction_of_peak_along_memory"] = out["soe_mode_updates_per_s"] / out["peak_along_memory_mode_updates_per_s"]
    return out


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--skip-pycaputo", action="store_true")
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "results" / "bench_history.json")
    args = p.parse_args(argv)
    res = {"machine": machine(), "quick": args.quick}
    m = res["machine"]
    print(f"machine: {m['cpu']} ({m['cores']} cores), {m['platform']}")
    print(f"python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, memdiff {m['memdiff']}")

    r = res["soe_vs_l1"] = soe_vs_l1(args.quick)
    print(f"\nSOE vs direct L1, fractional band, alpha = 2/3, n_cells = {r['n_cells']}, N = {r['n_steps']}, tol = {r['tol']:g}")
    print(f"  direct L1 {r['l1_s']:8.2f} s   SOE {r['soe_s']:8.2f} s   speed-up {r['speedup']:7.1f}x   "
          f"max|SOE - L1|/max|c| = {r['max_rel_difference']:.2e} (bound 10 tol = {r['bound_10tol']:.0e})")

    r = res["soe_long"] = soe_long(args.quick)
    print(f"\nSOE alone, N = {r['n_steps']}, M = {r['n_terms']} exponentials")
    print(f"  {r['wall_s']:.2f} s, peak numpy memory {r['peak_numpy_MiB']:.2f} MiB (history state {r['history_state_MiB']:.3f} MiB; "
          f"a direct history would hold {r['direct_history_would_be_MiB']:.0f} MiB), "
          f"error vs exact semi-discrete {r['error_vs_semi_discrete']:.2e}")

    r = res["throughput"] = throughput(res["soe_long"])
    print(f"\nSOE inner loop: {r['soe_mode_updates_per_s']:.3e} mode updates/s; "
          f"bare fused update loop {r['peak_mode_updates_per_s']:.3e}/s (faces outer), fraction {r['fraction_of_peak']:.2f}; "
          f"along memory {r['peak_along_memory_mode_updates_per_s']:.3e}/s, fraction {r['fraction_of_peak_along_memory']:.2f}")

    r = res["pycaputo"] = {"skipped": "--skip-pycaputo"} if args.skip_pycaputo else pycaputo_comparison(args.quick)
    if "skipped" in r:
        print(f"\npycaputo comparison skipped: {r['skipped']}")
    else:
        print(f"\nwork-precision vs pycaputo {r['pycaputo_version']} (implicit L1), n_cells = {r['n_cells']}, alpha = 2/3, T = 1")
        print(f"  {'N':>6s} {'pycaputo s':>11s} {'error':>9s} {'memdiff l1 s':>13s} {'error':>9s} "
              f"{'soe s':>8s} {'error':>9s} {'l1 x':>7s} {'soe x':>7s}")
        for row in r["rows"]:
            print(f"  {row['n_steps']:6d} {row['pycaputo_s']:11.3f} {row['pycaputo_error']:9.2e} {row['memdiff_l1_s']:13.4f} "
                  f"{row['memdiff_l1_error']:9.2e} {row['memdiff_soe_s']:8.4f} {row['memdiff_soe_error']:9.2e} "
                  f"{row['speedup_l1']:7.0f} {row['speedup_soe']:7.0f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2, default=float))
    print(f"\nwrote {args.out}")
    return res


if __name__ == "__main__":
    main()
