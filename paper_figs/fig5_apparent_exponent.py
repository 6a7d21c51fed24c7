"""Apparent exponent map: the exponent a power-law fit reports for a Jeffreys tumbler.

For the diffusing species' MSD (closed form, infinite line) observed over the window
[t1, t1 10^w], w = 2 decades, as a function of beta and k t1. The white contour marks
2/3: where a Jeffreys tumbler would be mistaken for alpha = 2/3 subdiffusion.
"""

from __future__ import annotations

import numpy as np

from _common import parse, plt, save
from memdiff import analysis as A

DECADES = 2.0


def data(quick: bool = False) -> dict:
    n = 24 if quick else 90
    betas = np.logspace(-2, 0, n)
    kt1 = np.logspace(-2, 2, n)
    exps = np.empty((n, n))
    for i, beta in enumerate(betas):
        for j, x in enumerate(kt1):
            t = np.logspace(np.log10(x), np.log10(x) + DECADES, 30)
            exps[i, j] = A.fit_power_law(t, A.msd_jeffreys(t, D=1.0, k=1.0, beta=beta), t_min=t[0], t_max=t[-1]).exponent
    return {"beta": betas, "kt1": kt1, "exponent": exps, "decades": DECADES}


def plot(d: dict):
    fig, ax = plt.subplots(figsize=(6.5, 5), constrained_layout=True)
    X, Y = np.meshgrid(d["kt1"], d["beta"])
    im = ax.pcolormesh(X, Y, d["exponent"], shading="auto", cmap="viridis", vmin=0.2, vmax=1.0)
    cs = ax.contour(X, Y, d["exponent"], levels=[2 / 3], colors="w", linewidths=1.5)
    ax.clabel(cs, fmt={2 / 3: "2/3"}, fontsize=9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"start of the observation window, $k\,t_1$")
    ax.set_ylabel(r"partition ratio $\beta$")
    ax.set_title(f"Fitted MSD exponent over $[t_1, 10^{{{d['decades']:g}}} t_1]$, Jeffreys model", fontsize=10)
    fig.colorbar(im, ax=ax, label="apparent exponent")
    return fig


def main(argv=None):
    args = parse(__doc__, argv)
    return save(plot(data(args.quick)), args.out, "fig5_apparent_exponent", args.format)


if __name__ == "__main__":
    print(main())
