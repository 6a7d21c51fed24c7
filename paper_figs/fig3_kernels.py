"""Fig. 3: the memory kernels, Jeffreys (exponential) against the power law (alpha = 2/3).

Left, as in the paper: K/D = 2 delta(t) - k e^{-k(1+beta) t} (the Dirac term drawn as an
arrow at 0) and K/D_alpha = -(1-alpha) t^{alpha-2}/Gamma(alpha), with k ~ k(1+beta) = 10 1/s.
Right: |K| on log-log axes over five decades, where exponential and power-law memory part.
"""

from __future__ import annotations

import numpy as np

from _common import BETA, parse, plt, save
from memdiff import kernels

ALPHA = 2.0 / 3.0
K_RATE = 10.0  # k(1 + beta), 1/s


def data(quick: bool = False) -> dict:
    k = K_RATE / (1.0 + BETA)
    jeff = kernels.Jeffreys(D=1.0, k=k, beta=BETA)
    plaw = kernels.PowerLaw(D_alpha=1.0, alpha=ALPHA)
    t_lin = np.linspace(1e-3, 0.5, 200 if quick else 1000)
    t_log = np.logspace(-3, 2, 100 if quick else 500)
    return {"t_lin": t_lin, "t_log": t_log, "jeffreys": jeff.regular(t_lin), "power_law": plaw.regular(t_lin),
            "jeffreys_log": np.abs(jeff.regular(t_log)), "power_law_log": np.abs(plaw.regular(t_log)), "k": k}


def plot(d: dict):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    a.plot(d["t_lin"], d["jeffreys"], "k-", lw=1.5, label=r"$\mathfrak{K}/D$, Jeffreys (Eq. mem_kernel)")
    a.plot(d["t_lin"], d["power_law"], color="0.5", ls="--", lw=1.5, label=r"$\mathfrak{K}/D_\alpha$, power law, $\alpha=2/3$")
    a.annotate("", xy=(0.0, 6.0), xytext=(0.0, 0.0), arrowprops=dict(arrowstyle="-|>", color="k", lw=1.5))
    a.text(0.012, 5.2, r"$2\delta(t-t')$", fontsize=9)
    a.axhline(0, color="0.8", lw=0.8)
    a.set_xlim(-0.01, 0.5)
    a.set_ylim(-12, 7)
    a.set_xlabel(r"$t - t'$ [s]")
    a.set_ylabel("kernel")
    a.set_title(r"(a) kernels, $k \simeq k(1+\beta) = 10\ \mathrm{s}^{-1}$", fontsize=10)
    a.legend(fontsize=8, loc="lower right")
    b.loglog(d["t_log"], d["jeffreys_log"], "k-", lw=1.5, label=r"$k\,e^{-k(1+\beta)t}$: exponential")
    b.loglog(d["t_log"], d["power_law_log"], color="0.5", ls="--", lw=1.5,
             label=r"$\frac{1-\alpha}{\Gamma(\alpha)}t^{\alpha-2}$: power law")
    b.set_ylim(1e-12, 1e6)
    b.set_xlabel(r"$t - t'$ [s]")
    b.set_ylabel("|regular part of the kernel|")
    b.set_title("(b) fading memory: exponential vs power-law decay", fontsize=10)
    b.legend(fontsize=8)
    return fig


def main(argv=None):
    args = parse(__doc__, argv)
    return save(plot(data(args.quick)), args.out, "fig3_kernels", args.format)


if __name__ == "__main__":
    print(main())
