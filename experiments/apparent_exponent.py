"""The exponent a power-law fit reports for a Jeffreys tumbler, from closed forms and solver output.

For the Khan & Morris drum and for a range of partition ratios beta, fit MSD ~ t^gamma over
observation windows [t1, 100 t1] with t1 from 0.01 s to 1000 s, from the closed form and from
the solver's MSD on the real (finite) drum; the two agree until the walls matter (MSD near L²/3).
Writes a table (CSV) and a figure to experiments/output/apparent_exponent/.

    python experiments/apparent_exponent.py [--quick]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import memdiff  # noqa: E402
from memdiff import TimeGrid, kernels  # noqa: E402
from memdiff import analysis as A  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def run(quick: bool) -> dict:
    p = memdiff.TumblerParameters.khan_morris_2005()
    t1s = np.logspace(-2, 3, 11 if quick else 26)
    betas = [0.02, p.beta, 0.3]
    closed = {b: [] for b in betas}
    for b in betas:
        for t1 in t1s:
            t = np.logspace(np.log10(t1), np.log10(t1) + 2, 30)
            closed[b].append(A.fit_power_law(t, A.msd_jeffreys(t, D=p.D, k=p.k, beta=b), t_min=t[0], t_max=t[-1]).exponent)
    grid = memdiff.Grid(150 if quick else 600, L=p.L)
    band = np.where(np.abs(grid.z) < 0.01, 1.0, 0.0)
    sol = memdiff.solve(kernels.Jeffreys(D=p.D, k=p.k, beta=p.beta), grid, band,
                        time_grid=TimeGrid.graded(1e5, 600 if quick else 6000, 4.0), save_at=np.logspace(-2, 5, 200))
    m = sol.msd() - A.msd(grid.z, band)
    solver = []
    for t1 in t1s:
        sel = (sol.t >= t1) & (sol.t <= 100 * t1)
        solver.append(A.fit_power_law(sol.t[sel], m[sel], t_min=t1, t_max=100 * t1).exponent if sel.sum() >= 3 else np.nan)
    return {"params": p, "t1": t1s, "betas": betas, "closed": closed, "solver": np.array(solver)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments" / "output" / "apparent_exponent")
    args = ap.parse_args(argv)
    r = run(args.quick)
    p = r["params"]
    args.out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for b in r["betas"]:
        ax.semilogx(r["t1"], r["closed"][b], "-", label=f"closed form, beta = {b:.3g}")
    ax.semilogx(r["t1"], r["solver"], "ko", ms=4, mfc="none", label=f"solver on the drum, beta = {p.beta:.3g}")
    ax.axhline(2 / 3, color="C3", ls="--", lw=1, label="2/3 (Khan & Morris)")
    ax.set_xlabel("window start $t_1$ [s] (window $[t_1, 100\\,t_1]$)")
    ax.set_ylabel("fitted MSD exponent")
    ax.set_title("Apparent exponent of a Jeffreys tumbler (Khan & Morris drum)", fontsize=10)
    ax.legend(fontsize=8)
    fig.savefig(args.out / "apparent_exponent.png", dpi=130)
    plt.close(fig)
    with open(args.out / "apparent_exponent.csv", "w") as f:
        f.write("t1_s," + ",".join(f"closed_beta_{b:.4g}" for b in r["betas"]) + ",solver\n")
        for i, t1 in enumerate(r["t1"]):
            f.write(f"{t1:.6e}," + ",".join(f"{r['closed'][b][i]:.6f}" for b in r["betas"]) + f",{r['solver'][i]:.6f}\n")
    lo = int(np.argmin(r["closed"][p.beta]))
    print(f"beta = {p.beta:.3f}: lowest apparent exponent {r['closed'][p.beta][lo]:.3f} for windows starting at {r['t1'][lo]:.3g} s")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
