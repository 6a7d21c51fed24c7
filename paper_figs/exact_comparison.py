"""The paper's printed pulse solution beside the consistent two-species one.

2 x 3 panels (Da = 5e-3 top, 5e-2 bottom; T = 0.01, 0.1, 1), beta = 1/9,
ell = 1/5: C_d of Eq. ``an_t`` as printed (γ = Da), the equilibrium-partitioned
band of Eq. ``react_diff`` (γ = 1: c_d, c_nd and the total c_d + c_nd), and the
Fickian limit Eq. ``cd_exact_soln_pulse_Da0``. Series with Lanczos σ-factors, as
in the paper. Also prints (and writes as JSON) the numbers quoted in
``docs/paper-notes.md``.

Run:  python paper_figs/exact_comparison.py [--out DIR] [--format png|pdf]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

from memdiff import exact  # noqa: E402

BETA, ELL = 1.0 / 9.0, 0.2
DAS = (5e-3, 5e-2)
TIMES = (0.01, 0.1, 1.0)
N_TERMS = 2000


def evidence() -> dict:
    """Numbers that show the two solutions differ, and which one the model obeys."""
    out: dict = {}
    n = np.arange(1, 11)
    x = (n * np.pi) ** 2
    v0 = np.array([BETA / (1 + BETA), 1 / (1 + BETA)])
    for Da in DAS:
        worst_cons, worst_paper = 0.0, 0.0
        for T in (0.01, 0.1):
            ref = np.array(
                [
                    scipy.linalg.expm(np.array([[-xi - 1 / Da, BETA / Da], [1 / Da, -BETA / Da]]) * T) @ v0
                    for xi in x
                ]
            )[:, 0] / v0[0]
            a, _ = exact.two_species_modes(x, T, 1.0, 1.0 / BETA, beta=BETA, Da=Da)
            paper = exact.paper_modes(x, T, beta=BETA, Da=Da)
            worst_cons = max(worst_cons, float(np.max(np.abs(a - ref) / np.abs(ref))))
            worst_paper = max(worst_paper, float(np.max(np.abs(paper - ref) / np.abs(ref))))
        Z = np.linspace(-1, 1, 2001)
        sup = {}
        for T in TIMES:
            p = exact.paper_pulse(Z, T, beta=BETA, Da=Da, ell=ELL, n_terms=N_TERMS)
            c = exact.two_species_pulse(Z, T, beta=BETA, Da=Da, ell=ELL, n_terms=N_TERMS).cd
            f = exact.fickian_pulse(Z, T, beta=BETA, ell=ELL, n_terms=N_TERMS)
            bed = BETA * exact.two_species_pulse(Z, T, beta=BETA, Da=Da, ell=ELL, n_terms=N_TERMS).cnd
            sup[str(T)] = {
                "max|paper - beta*cnd|": float(np.abs(p - bed).max()),
                "max|paper - consistent|": float(np.abs(p - c).max()),
                "max|paper - fickian|": float(np.abs(p - f).max()),
                "max|consistent - fickian|": float(np.abs(c - f).max()),
            }
        out[f"Da={Da:g}"] = {
            "max rel. diff, consistent a_n vs expm (n=1..10, T=0.01,0.1)": worst_cons,
            "max rel. diff, printed a_n vs expm (n=1..10, T=0.01,0.1)": worst_paper,
            "sup-norm differences on [-1, 1]": sup,
        }
    return out


def make_figure(out_dir: Path, fmt: str = "png") -> Path:
    Z = np.linspace(-1, 1, 1201)
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True, constrained_layout=True)
    for row, Da in enumerate(DAS):
        for col, T in enumerate(TIMES):
            ax = axes[row, col]
            kw = dict(ell=ELL, n_terms=N_TERMS, sigma=True)
            cons = exact.two_species_pulse(Z, T, beta=BETA, Da=Da, **kw)
            ax.plot(Z, exact.paper_pulse(Z, T, beta=BETA, Da=Da, **kw), "k-", lw=1.6,
                    label=r"$C_d$, Eq. an_t as printed ($\gamma=\mathrm{Da}$)")
            ax.plot(Z, cons.cd, "C0-", lw=1.3, label=r"$c_d$, two-species ($\gamma=1$)")
            ax.plot(Z, cons.cnd * BETA, "C1-", lw=1.0, label=r"$\beta\,c_{nd}$, two-species")
            ax.plot(Z, cons.total * BETA / (1 + BETA), "C2:", lw=1.3, label=r"$D_F\,(c_d+c_{nd})$, two-species")
            ax.plot(Z, exact.fickian_pulse(Z, T, beta=BETA, **kw), "k--", lw=1.0, label="Fickian, Eq. Da0")
            ax.set_title(rf"$\mathrm{{Da}}={Da:g}$, $T={T:g}$", fontsize=10)
            if row == 1:
                ax.set_xlabel("$Z$")
            if col == 0:
                ax.set_ylabel(r"$C_d$")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle(r"Pulse, $\beta=1/9$, $\ell=1/5$: the printed solution vs the two-species model (σ-factors on)")
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"exact_comparison.{fmt}"
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("figures"))
    parser.add_argument("--format", choices=("png", "pdf"), default="png")
    args = parser.parse_args(argv)
    path = make_figure(args.out, args.format)
    numbers = evidence()
    (args.out / "exact_comparison.json").write_text(json.dumps(numbers, indent=2))
    print(f"wrote {path}")
    print(json.dumps(numbers, indent=2))


if __name__ == "__main__":
    main()
