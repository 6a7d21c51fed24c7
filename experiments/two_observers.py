"""Two experimenters, one drum: who tracks every tagged grain sees Fickian spreading,
who images only the flowing layer sees the Jeffreys transient.

Two-state grains (Eq. react_diff grain by grain: mobile with D, freezing at rate k,
released at rate k beta; beta = 1/9, equilibrium start, free line) simulated exactly with
memdiff.particles.two_state. Panel 1: MSD / (2 D t) of all grains (exactly D_F/D) and of
those in the flowing layer or in the bed at the time of observation, with the closed forms
of memdiff.analysis.msd_two_state. Panel 2: the non-Gaussian parameter of each, with
alpha2_two_state. Panel 3: the displacement distribution of all grains at a t = 10 against
the Gaussian of the same variance: same MSD as Fickian grains, another shape.

Writes two_observers.png and two_observers.json to --out (default experiments/output/two_observers/).

    python experiments/two_observers.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from memdiff import analysis as A  # noqa: E402
from memdiff import particles  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
D, BETA, K = 1.0, 1.0 / 9.0, 0.9  # memory rate a = k (1 + beta) = 1
SPECIES = {"all": ("k", "all tagged grains (tracker)"), "mobile": ("C0", "flowing layer (surface imaging)"),
           "frozen": ("C3", "bed")}


def run(n, seed=7):
    t = np.geomspace(1e-2, 1e2, 17)
    s = particles.two_state(n, D=D, k=K, beta=BETA, t=t, L=math.inf, seed=seed)
    out = {"t": t, "n": n, "species": {}}
    for sp in SPECIES:
        m = s.moments(sp)
        out["species"][sp] = {
            "msd": m.msd, "msd_stderr": m.msd_stderr, "alpha2": m.alpha2, "alpha2_stderr": m.alpha2_stderr,
            "msd_exact": A.msd_two_state(t, D=D, k=K, beta=BETA, species=sp),
            "alpha2_exact": A.alpha2_two_state(t, k=K, beta=BETA, species=sp),
        }
    j = int(np.argmin(np.abs(t - 10.0)))
    out["profile_t"] = t[j]
    out["profile_x"] = np.asarray(s.displacement()[j])
    return out


def plot(r, path):
    t = r["t"]
    tt = np.geomspace(t[0], t[-1], 300)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.9), constrained_layout=True)
    for sp, (color, label) in SPECIES.items():
        d = r["species"][sp]
        axes[0].errorbar(t, d["msd"] / (2 * D * t), yerr=2 * d["msd_stderr"] / (2 * D * t), fmt="o", ms=3.5,
                         color=color, mfc="none", capsize=0)
        axes[0].semilogx(tt, A.msd_two_state(tt, D=D, k=K, beta=BETA, species=sp) / (2 * D * tt), "-", color=color,
                         label=label)
        ok = np.isfinite(d["alpha2"])
        axes[1].errorbar(t[ok], d["alpha2"][ok], yerr=2 * d["alpha2_stderr"][ok], fmt="o", ms=3.5, color=color,
                         mfc="none", capsize=0)
        axes[1].loglog(tt, A.alpha2_two_state(tt, k=K, beta=BETA, species=sp), "-", color=color, label=label)
    axes[0].axhline(BETA / (1 + BETA), color="0.5", ls=":", lw=1)
    axes[0].set_xlabel(r"$k(1+\beta)\,t$")
    axes[0].set_ylabel(r"MSD / $2Dt$")
    axes[0].set_title("MSD: the tracker sees Fickian $2D_Ft$", fontsize=10)
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel(r"$k(1+\beta)\,t$")
    axes[1].set_ylabel(r"$\alpha_2 = \langle x^4\rangle / 3\langle x^2\rangle^2 - 1$")
    axes[1].set_ylim(1e-3, 1e3)
    axes[1].set_title("non-Gaussian parameter (points: Monte Carlo ± 2 s.e.)", fontsize=10)
    x = r["profile_x"]
    var = float(np.mean(x**2))
    edges = np.linspace(-6 * math.sqrt(var), 6 * math.sqrt(var), 121)
    axes[2].hist(x, bins=edges, density=True, histtype="step", color="k", label="all grains (Monte Carlo)")
    g = np.linspace(edges[0], edges[-1], 400)
    axes[2].semilogy(g, np.exp(-g**2 / (2 * var)) / math.sqrt(2 * math.pi * var), "C1--", label="Gaussian, same MSD")
    axes[2].set_ylim(1e-5, None)
    axes[2].set_xlabel(r"displacement $x - x_0$")
    axes[2].set_ylabel("density")
    axes[2].set_title(rf"all grains at $k(1+\beta)t$ = {r['profile_t']:.0f}: same MSD, other shape" "\n"
                      "(the spike: grains still in the bed since t = 0)", fontsize=10)
    axes[2].legend(fontsize=8)
    fig.suptitle(rf"Two-state grains, $\beta$ = 1/9, n = {r['n']:,} (memdiff.particles.two_state)", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments" / "output" / "two_observers")
    args = ap.parse_args(argv)
    r = run(20_000 if args.quick else 400_000)
    args.out.mkdir(parents=True, exist_ok=True)
    plot(r, args.out / "two_observers.png")
    worst = {}
    for sp, d in r["species"].items():
        z_msd = np.abs(d["msd"] - d["msd_exact"]) / d["msd_stderr"]
        z_a2 = np.abs(d["alpha2"] - d["alpha2_exact"]) / d["alpha2_stderr"]
        worst[sp] = {"max_z_msd": float(np.nanmax(z_msd)), "max_z_alpha2": float(np.nanmax(z_a2))}
        print(f"{sp:>7}: MSD within {worst[sp]['max_z_msd']:.1f} s.e., alpha_2 within "
              f"{worst[sp]['max_z_alpha2']:.1f} s.e. of the closed forms over {r['t'].size} times")
    (args.out / "two_observers.json").write_text(json.dumps({"n": r["n"], "worst_z": worst}, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
