"""MSD comparison: Jeffreys, fractional (alpha = 2/3) and Fickian spreading of a tagged band.

Units: D = k = 1 (time in exchange times 1/k), beta = 1/9, D_alpha = 1. Lines: closed forms
on the infinite line (memdiff.analysis); markers: the solver on a long domain (walls far
away), initial variance subtracted. Right: the local exponent d ln MSD / d ln t with the
Jeffreys transient dip (minimum ~0.36 near k(1+beta)t ~ 4). Grey: the finite tumbler
(L = 3) saturating at L^2/3.
"""

from __future__ import annotations

import numpy as np

import memdiff
from _common import BETA, parse, plt, save
from memdiff import TimeGrid, kernels
from memdiff import analysis as A

ALPHA = 2.0 / 3.0
D, K, D_ALPHA = 1.0, 1.0, 1.0
L_TUMBLER = 3.0


def data(quick: bool = False) -> dict:
    t = np.logspace(-3, 3, 400)
    ts = np.logspace(-2, 2, 9 if quick else 17)
    D_F = D * BETA / (1 + BETA)
    long_grid = memdiff.Grid(800 if quick else 3000, L=60.0)
    c0 = np.exp(-long_grid.z**2 / (2 * 0.1**2))
    n = 400 if quick else 4000
    jeff = memdiff.solve(kernels.Jeffreys(D, K, BETA), long_grid, c0, time_grid=TimeGrid.graded(100.0, n, 3.0), save_at=np.r_[0.0, ts])
    frac = memdiff.solve(kernels.PowerLaw(D_ALPHA, ALPHA), long_grid, c0, time_grid=TimeGrid.graded(100.0, n, 3.0), scheme="soe",
                         save_at=np.r_[0.0, ts])
    tumbler = memdiff.Grid(60 if quick else 240, L=L_TUMBLER)
    tb = np.where(np.abs(tumbler.z) < 0.2, 1.0, 0.0)
    fin = memdiff.solve(kernels.Jeffreys(D, K, BETA), tumbler, tb, time_grid=TimeGrid.graded(1000.0, 300 if quick else 2000, 3.0),
                        save_at=np.logspace(-2, 3, 30))
    return {
        "t": t, "D_F": D_F,
        "jeffreys": A.msd_jeffreys(t, D=D, k=K, beta=BETA),
        "fractional": A.msd_fractional(t, D_alpha=D_ALPHA, alpha=ALPHA),
        "fickian_D": A.msd_fickian(t, D=D), "fickian_DF": A.msd_fickian(t, D=D_F),
        "t_num": jeff.t[1:], "jeffreys_num": (jeff.msd() - jeff.msd()[0])[1:],
        "t_frac": frac.t[1:], "fractional_num": (frac.msd() - frac.msd()[0])[1:],
        "t_fin": fin.t, "finite_num": fin.msd(), "saturation": L_TUMBLER**2 / 3,
        "exp_jeffreys": A.local_exponent_jeffreys(t, D=D, k=K, beta=BETA),
        "exp_finite": A.local_exponent(fin.t, fin.msd()),
    }


def plot(d: dict):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11.5, 4.6), constrained_layout=True)
    t = d["t"]
    a.loglog(t, d["jeffreys"], "C0-", label=r"Jeffreys, $c_d$ (closed form)")
    a.loglog(d["t_num"], d["jeffreys_num"], "C0o", ms=4, mfc="none", label="Jeffreys, solver")
    a.loglog(t, d["fractional"], "C3-", label=r"fractional $\alpha=2/3$ (closed form)")
    a.loglog(d["t_frac"], d["fractional_num"], "C3s", ms=4, mfc="none", label="fractional, solver")
    a.loglog(t, d["fickian_D"], "k:", lw=1, label=r"Fickian, $D$")
    a.loglog(t, d["fickian_DF"], "k--", lw=1, label=r"Fickian, $D_F = D\beta/(1+\beta)$")
    a.loglog(d["t_fin"], d["finite_num"], "-", color="0.6", lw=2, label=f"Jeffreys in a tumbler, L = {L_TUMBLER:g}")
    a.axhline(d["saturation"], color="0.6", ls="-.", lw=1)
    a.text(2e-3, d["saturation"] * 1.3, r"$L^2/3$", color="0.4", fontsize=9)
    a.set_xlabel(r"$k t$")
    a.set_ylabel(r"MSD $/\,(D/k)$")
    a.set_ylim(1e-4, 1e3)
    a.set_title("(a) mean-squared displacement", fontsize=10)
    a.legend(fontsize=7, loc="upper left")
    b.semilogx(t, d["exp_jeffreys"], "C0-", label="Jeffreys (infinite line)")
    b.semilogx(t, np.full_like(t, 2 / 3), "C3-", label=r"fractional $\alpha=2/3$")
    b.semilogx(d["t_fin"], d["exp_finite"], "-", color="0.6", lw=2, label=f"Jeffreys, tumbler L = {L_TUMBLER:g}")
    b.axhline(1.0, color="k", ls=":", lw=1)
    i = int(np.argmin(d["exp_jeffreys"]))
    b.annotate(f"minimum {d['exp_jeffreys'][i]:.2f}", xy=(t[i], d["exp_jeffreys"][i]), xytext=(t[i] * 8, 0.25),
               arrowprops=dict(arrowstyle="->", lw=0.8), fontsize=8)
    b.set_ylim(0, 1.1)
    b.set_xlabel(r"$k t$")
    b.set_ylabel(r"local exponent $d\ln\mathrm{MSD}/d\ln t$")
    b.set_title("(b) a transient that a limited window reads as subdiffusion", fontsize=10)
    b.legend(fontsize=7, loc="lower left")
    return fig


def main(argv=None):
    args = parse(__doc__, argv)
    return save(plot(data(args.quick)), args.out, "fig4_msd", args.format)


if __name__ == "__main__":
    print(main())
