"""Convergence study: measured orders of every scheme, in time and in space.

Time: against the exact space-discrete solution (DCT modes of the grid, then per mode
the exact two-species, heat or Mittag-Leffler factor from memdiff.exact), so only the
time error is measured. Space: against the exact series solutions at fixed T.
Writes docs/convergence.md (tables) and experiments/output/convergence/orders.json.

    python experiments/convergence.py [--quick]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.fft import dct, idct

import memdiff
from memdiff import TimeGrid, exact, kernels

ROOT = Path(__file__).resolve().parents[1]
BETA, DA = 1.0 / 9.0, 0.05


def semi_discrete(grid, c0, t, factor):
    x = grid.laplacian_eigenvalues()
    return idct(dct(c0, type=2, norm="ortho") * factor(x, t), type=2, norm="ortho")


def order(h, err):
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


def time_orders(quick):
    grid = memdiff.Grid(50)
    band = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    cosine = 1.0 + np.cos(np.pi * grid.z)
    jeff = kernels.Jeffreys(1.0, 1.0 / DA, BETA)
    jeff_factor = lambda x, t: exact.two_species_modes(x, t, 1.0, 1.0 / BETA, beta=BETA, Da=DA)[0]
    rows = []
    cases = [("Jeffreys", jeff, None, jeff_factor, 0.1, [20, 40, 80, 160], "2"),
             ("Fickian D=0.3", kernels.Fickian(0.3), None, lambda x, t: np.exp(-0.3 * x * t), 0.2, [40, 80, 160, 320], "2")]
    for a in (0.5, 0.7):
        f = lambda x, t, a=a: exact.fractional_modes(x, t, alpha=a)
        for scheme in ("gl", "l1", "soe"):
            cases.append((f"power law alpha={a}", kernels.PowerLaw(1.0, a), scheme, f, 0.1, [50, 100, 200, 400], "1"))
    if quick:
        cases = cases[:1] + cases[2:3]
    for name, kern, scheme, factor, T, steps, theory in cases:
        for data_name, c0 in (("cosine", cosine), ("band", band)):
            ref = semi_discrete(grid, c0, T, factor)
            errs = [float(np.abs(memdiff.solve(kern, grid, c0, t_final=T, dt=T / N, scheme=scheme, save_at=[T]).c[-1] - ref).max())
                    for N in steps]
            rows.append({"kernel": name, "scheme": scheme or "exponential", "data": data_name, "T": T, "steps": steps,
                         "errors": errs, "order": order(T / np.array(steps), errs), "theory": theory})
    return rows


def graded_orders(quick):
    grid = memdiff.Grid(20)
    c0 = 1.0 + np.cos(np.pi * grid.z)
    rows = []
    for a in (0.5, 0.7):
        kern = kernels.PowerLaw(1.0, a)
        for label, make in (("uniform", lambda N: TimeGrid.uniform(1.0, N)),
                            ("graded r=(2-a)/a", lambda N, a=a: TimeGrid.graded(1.0, N, (2 - a) / a))):
            steps = [100, 200, 400] if quick else [400, 800, 1600, 3200]
            errs = []
            for N in steps:
                sol = memdiff.solve(kern, grid, c0, time_grid=make(N), scheme="l1")
                refs = np.array([semi_discrete(grid, c0, t, lambda x, t, a=a: exact.fractional_modes(x, t, alpha=a)) for t in sol.t[1:]])
                errs.append(float(np.abs(sol.c[1:] - refs).max()))
            rows.append({"alpha": a, "grid": label, "steps": steps, "max_errors": errs, "order": order(1.0 / np.array(steps), errs),
                         "theory": f"{2 - a:g}" if "graded" in label else "< 1"})
    return rows


def space_orders(quick):
    cells = np.array([20, 40, 80] if quick else [20, 40, 80, 160])
    rows = []
    for T in (0.01, 0.1, 1.0):
        errs = []
        for n in cells:
            grid = memdiff.Grid(int(n))
            c0 = np.where(np.abs(grid.z) < 0.2, BETA / (1 + BETA) / 0.4, 0.0)
            c = memdiff.solve(kernels.Jeffreys(1.0, 200.0, BETA), grid, c0, t_final=T, dt=T / (200 if T < 1 else 6000),
                              save_at=[T]).c[-1]
            exact_cd = exact.two_species_pulse(grid.z, T, beta=BETA, Da=5e-3, ell=0.2, n_terms=20000).cd
            errs.append(float(np.abs(c - exact_cd).sum() * grid.dz))
        rows.append({"T": T, "cells": cells.tolist(), "l1_errors": errs, "order": order(2.0 / cells, errs)})
    return rows


def markdown(res) -> str:
    lines = ["# Convergence study", "", "Written by `python experiments/convergence.py`; measured orders are least-squares fits of",
             "log(error) against log(step). Time errors are against the exact space-discrete solution",
             "(only the time error), space errors against the exact series solution.", "",
             "## Time, uniform grids (50 cells)", "", "| kernel | scheme | data | T | steps | final error | order | theory |",
             "|---|---|---|---|---|---|---|---|"]
    for r in res["time"]:
        lines.append(f"| {r['kernel']} | {r['scheme']} | {r['data']} | {r['T']:g} | {r['steps'][0]}–{r['steps'][-1]} | "
                     f"{r['errors'][-1]:.2e} | {r['order']:.2f} | {r['theory']} |")
    lines += ["", "Power law with non-smooth-in-time solutions (E_α(−λt^α)): first order at fixed T; with a",
              "manufactured smooth solution L1 and SOE reach 2 − α (tests/test_solver_convergence.py).", "",
              "## Time, L1 on graded grids (20 cells; error at the worst step time)", "",
              "| α | grid | steps | worst error | order | theory |", "|---|---|---|---|---|---|"]
    for r in res["graded"]:
        lines.append(f"| {r['alpha']:g} | {r['grid']} | {r['steps'][0]}–{r['steps'][-1]} | {r['max_errors'][-1]:.2e} | "
                     f"{r['order']:.2f} | {r['theory']} |")
    lines += ["", "## Space: Jeffreys band (Da = 5e-3) against `exact.two_species_pulse(...).cd`, L1 norm", "",
              "| T | cells | final error | order |", "|---|---|---|---|"]
    for r in res["space"]:
        lines.append(f"| {r['T']:g} | {r['cells'][0]}–{r['cells'][-1]} | {r['l1_errors'][-1]:.2e} | {r['order']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", type=Path, default=ROOT / "experiments" / "output" / "convergence")
    p.add_argument("--doc", type=Path, default=ROOT / "docs" / "convergence.md")
    args = p.parse_args(argv)
    res = {"time": time_orders(args.quick), "graded": graded_orders(args.quick), "space": space_orders(args.quick)}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "orders.json").write_text(json.dumps(res, indent=2))
    args.doc.write_text(markdown(res))
    print(markdown(res))
    print(f"wrote {args.out / 'orders.json'} and {args.doc}")


if __name__ == "__main__":
    main()
