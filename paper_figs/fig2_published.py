"""Fig. 2 as published: C_d of Eq. an_t as printed (solid) and the Fickian limit (dashed).

beta = 1/9, ell = 1/5; Da = 5e-3 (top) and 5e-2 (bottom); T = 0.01, 0.1, 1; Lanczos
sigma-factors as in the paper. See docs/paper-notes.md for why the printed solution is
not that of the two-species model (fig2_consistent.py draws that one).
"""

from __future__ import annotations

import numpy as np

from _common import BETA, DAS, ELL, TIMES, fig2_panels, parse, save
from memdiff import exact


def data(quick: bool = False) -> dict:
    n_terms = 300 if quick else 2000
    Z = np.linspace(-1, 1, 201 if quick else 1201)
    kw = dict(ell=ELL, n_terms=n_terms, sigma=True)
    return {
        "Z": Z,
        "n_terms": n_terms,
        "paper": {Da: exact.paper_pulse(Z, np.array(TIMES), beta=BETA, Da=Da, **kw) for Da in DAS},
        "fickian": exact.fickian_pulse(Z, np.array(TIMES), beta=BETA, **kw),
    }


def plot(d: dict):
    fig, axes, panels = fig2_panels(r"$C_d$")
    for ax, _, col, Da, _ in panels:
        ax.plot(d["Z"], d["paper"][Da][col], "k-", lw=1.5, label="Eq. (an_t) as printed")
        ax.plot(d["Z"], d["fickian"][col], "k--", lw=1.0, label=r"Fickian, $D_F=\beta/(1+\beta)$")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(r"Fig. 2 as published: $\beta = 1/9$, $\ell = 1/5$, Lanczos $\sigma$-factors")
    return fig


def main(argv=None):
    args = parse(__doc__, argv)
    return save(plot(data(args.quick)), args.out, "fig2_published", args.format)


if __name__ == "__main__":
    print(main())
