"""Memory from residence times in the Khan-Morris drum: what the drum's own bed law predicts, and which
observations would tell it from an exponential (Jeffreys), a heavy-tailed or a tempered bed law.

Prints the drum's numbers (the geometric law's mean against the paper's k and β, Eq. (9) (``k``) with its
factor-2 slip, and Little's law), the laws' quantiles, the flowing-layer grains' MSD dip (Fig. 4's 0.36
for Jeffreys) for each law, and α₂ at a few times; writes JSON and the sixth figure.

    python experiments/residence_times.py [--quick] [--out experiments/results/residence_times.json] [--figure-dir figures]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_solver import machine  # noqa: E402

from memdiff.figures import fig6_residence_times as F  # noqa: E402
from memdiff.figures._common import write  # noqa: E402


def quantiles(law, qs=(0.1, 0.5, 0.9)) -> list[float]:
    """Bed times at which the survival falls to 1 - q (bisection on the law's survival)."""
    from scipy import optimize

    out = []
    for q in qs:
        hi = 1.0
        while law.survival(np.array([hi]))[0] > 1.0 - q:
            hi *= 2.0
        out.append(float(optimize.brentq(lambda t, q=q: law.survival(np.array([t]))[0] - (1.0 - q), 0.0, hi, xtol=1e-12)))
    return out


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "residence_times.json")
    p.add_argument("--figure-dir", type=Path, default=Path("figures"))
    args = p.parse_args(argv)

    t0 = time.perf_counter()
    params, k, geo = F.drum()
    res = {"machine": machine()}
    drum = {
        "R_m": params.R, "omega_rad_s": params.omega, "phi": params.phi, "delta0_m": params.delta0,
        "k_paper_per_s": params.k, "k_flux_balance_per_s": k, "beta_paper": params.beta,
        "geometric_mean_s": geo.mean, "little_law_mean_s": geo.little_mean(),
        "paper_bed_mean_s": 1.0 / (params.k * params.beta), "flux_balance_bed_mean_s": 1.0 / (k * params.beta),
        "half_turn_s": math.pi / params.omega, "geometric_quantiles_s": quantiles(geo),
        "beta_geometric": 1.0 / (k * geo.mean),
    }
    res["drum"] = drum
    print(f"Khan-Morris drum: R = {params.R * 1e3:g} mm, omega = {params.omega:.4g} rad/s, phi = {params.phi}, "
          f"delta0 = {params.delta0 * 1e3:.4g} mm")
    print(f"  geometric bed law: mean {geo.mean:.4f} s (Little's law {geo.little_mean():.4f} s); "
          f"10/50/90% quantiles {', '.join(f'{q:.3f}' for q in drum['geometric_quantiles_s'])} s; half turn pi/omega "
          f"= {drum['half_turn_s']:.3f} s")
    print(f"  paper: k = {params.k:.4g}/s (Eq. k as printed), beta = {params.beta:.4g}: mean bed time 1/(k beta) = "
          f"{drum['paper_bed_mean_s']:.3f} s, {drum['paper_bed_mean_s'] / geo.mean:.3f}x the geometric mean")
    print(f"  flux balance: k = {k:.4g}/s, 1/(k beta) = {drum['flux_balance_bed_mean_s']:.4f} s; beta from the "
          f"geometric mean 1/(k mean) = {drum['beta_geometric']:.4f} (paper 1/9 = {1 / 9:.4f})")

    d = F.data(quick=args.quick)
    rows = []
    print(f"\n{'bed law':44s} {'mean s':>8s} {'dip':>6s} {'at t s':>8s} {'alpha2 mob.':>12s} {'alpha2 all @1s':>15s} "
          f"{'@10s':>8s} {'@100s':>8s}")
    t = d["t"]
    for label, row in d["rows"].items():
        e = row["exponent_mobile"]
        ok = np.isfinite(e)
        i = int(np.nanargmin(np.where(ok, e, np.nan)))
        at = {tt: float(np.interp(np.log(tt), np.log(t), row["alpha2_all"])) for tt in (1.0, 10.0, 100.0)}
        peak = float(np.nanmax(row["alpha2_mobile"]))
        r = {"law": label, "mean_s": row["law_mean"], "start": row["start"], "dip": float(e[i]), "dip_at_s": float(t[i]),
             "alpha2_mobile_max": peak, "alpha2_all": at}
        rows.append(r)
        print(f"{label:44s} {row['law_mean']:8.4g} {e[i]:6.3f} {t[i]:8.3g} {peak:12.3g} {at[1.0]:15.3g} "
              f"{at[10.0]:8.3g} {at[100.0]:8.3g}")
    res["laws"] = rows
    # the equilibrium all-grain MSD is 2 D_F t for every finite-mean law: the check of the statement in the figure
    D_F = d["D"] / (1.0 + k * d["mean"])
    spread = {label: float(np.max(np.abs(row["msd_all"] / (2 * D_F * t) - 1.0)))
              for label, row in d["rows"].items() if row["start"] == "equilibrium"}
    res["all_grain_msd_vs_2DFt"] = spread
    print("\nall grains at equilibrium, max |MSD / (2 D_F t) - 1|: " + ", ".join(f"{k_}: {v:.1e}" for k_, v in spread.items()))
    path = write(F.plot, d, args.figure_dir, F.NAME, "png")
    res["figure"] = str(path)
    res["seconds"] = time.perf_counter() - t0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2, default=float))
    print(f"\nwrote {args.out} and {path} ({res['seconds']:.1f} s)")
    return res


if __name__ == "__main__":
    main()
