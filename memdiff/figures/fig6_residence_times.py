"""Memory from residence times: the Khan-Morris drum's own bed law against exponential, heavy-tailed and tempered laws.

For ``TumblerParameters.khan_morris_2005()`` (half full, δ0 = 0.1 R, ω = 0.62 rev/s, D = 1 mm²/s)
grains leave the flowing layer at the flux-balance rate k (``k_flux_balance``: the layer's area
over the flux through it; Eq. (9) (``k``) as printed is half of it) and stay in the bed for:

- the geometric law (:class:`memdiff.residence.TumblerBed`): each bed streamline's rotation time,
  weighted by the flux entering the bed on it — nearly a delay;
- an exponential law of the same mean (the Jeffreys kernel, Eq. (21) (``mem_kernel``));
- a tempered Mittag-Leffler law (γ = 2/3) of the same mean, cut off at :data:`CUTOFF`;
- a Mittag-Leffler law (γ = 2/3, infinite mean: started with every grain in the layer).

Panels: (a) the laws' survival functions, (b) their kernels' memory :math:`-K_\\text{reg}(t)`,
(c) the MSD of the grains in the flowing layer and (d) its local exponent, (e) the non-Gaussian
parameter α₂ of the flowing-layer grains and of all grains (at equilibrium every finite-mean law
gives all grains the same MSD, 2D_F t: only the layer grains' MSD, or the shape, tells the laws apart).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import optimize

from .. import analysis as A
from .. import residence
from .._equations import eq
from ..kernels import MobileImmobile
from ..params import TumblerParameters
from ._common import new_figure, parse, write

NAME = "fig6_residence_times"
GAMMA = 2.0 / 3.0
#: the tempered law's cutoff [s]: bed stays beyond ~30 s (about 19 revolutions of the drum) are exponentially rare
CUTOFF = 30.0


def drum():
    """``(params, k, geometric law)`` of the Khan-Morris drum."""
    p = TumblerParameters.khan_morris_2005()
    return p, p.k_flux_balance, residence.TumblerBed.from_parameters(p)


def tempered_of_mean(mean: float, gamma: float = GAMMA, cutoff: float = CUTOFF) -> residence.TemperedPowerLaw:
    """The tempered law with tail γ and ``cutoff`` whose mean is ``mean`` (its τ solved for)."""
    f = lambda log_tau: math.log(residence.TemperedPowerLaw(gamma, math.exp(log_tau), cutoff).mean / mean)
    log_tau = optimize.brentq(f, math.log(mean) - 40.0, math.log(cutoff))
    return residence.TemperedPowerLaw(gamma, math.exp(log_tau), cutoff)


def laws() -> dict:
    """The four bed laws of the study, by label, and the drum's numbers."""
    p, k, geo = drum()
    mean = geo.mean
    tempered = tempered_of_mean(mean)
    return {
        "params": p, "k": k, "mean": mean,
        "laws": {
            "geometric (drum)": geo,
            "exponential, same mean": residence.Exponential(mean),
            f"tempered $\\gamma={GAMMA:.2g}$, same mean": tempered,
            f"Mittag-Leffler $\\gamma={GAMMA:.2g}$, $\\tau$ = mean": residence.MittagLeffler(GAMMA, mean),
        },
    }


def data(quick: bool = False) -> dict:
    """Survival, memory, layer-grain MSD with local exponent, and α₂ of each law (``quick``: fewer times)."""
    setup = laws()
    p, k = setup["params"], setup["k"]
    D = p.D
    n = 24 if quick else 100
    t_law = np.linspace(0.0, 4.0 * setup["mean"], n)
    # quick: from 10 ms, where the drum's law needs the fewest Bromwich terms (the costly part)
    t = np.logspace(-2 if quick else -3, 3, n)
    out = {"t_law": t_law, "t": t, "D": D, "k": k, "mean": setup["mean"], "L": p.L, "rows": {}}
    for label, law in setup["laws"].items():
        kern = MobileImmobile(D, k, law)
        start = "mobile" if math.isinf(law.mean) else "equilibrium"
        with warnings.catch_warnings():
            # the geometric law's sharp edges put kinks in its memory and moments, where the Bromwich
            # sums settle to ~1e-12 rather than 1e-12 relative: far below what a figure shows
            warnings.filterwarnings("ignore", "the Fourier-series", RuntimeWarning)
            row = {"survival": law.survival(t_law), "memory": -kern.regular(t), "start": start, "law_mean": law.mean}
            mass, second, fourth = A.renewal_moments(t, D=D, k=k, bed=law, observer=("mobile", "all"), start=start)
        for j, observer in enumerate(("mobile", "all")):
            row[f"msd_{observer}"] = second[:, j] / mass[:, j]
            row[f"alpha2_{observer}"] = fourth[:, j] * mass[:, j] / (3.0 * second[:, j] ** 2) - 1.0
        row["exponent_mobile"] = A.local_exponent(t, row["msd_mobile"])
        out["rows"][label] = row
    return out


def plot(d: dict, fig=None):
    """Draw :func:`data` into ``fig`` (default: a new pyplot figure) and return the figure."""
    fig = new_figure(fig, (13.0, 8.0))
    axes = fig.subplots(2, 3)
    a, b, c = axes[0]
    e, f, g = axes[1]
    t, tl = d["t"], d["t_law"]
    D, k = d["D"], d["k"]
    for i, (label, row) in enumerate(d["rows"].items()):
        col = f"C{i}"
        a.plot(tl, row["survival"], col, label=label)
        memory = row["memory"] / (D * k)
        b.loglog(t, np.where(memory > 0, memory, np.nan), col)
        b.loglog(t, np.where(memory < 0, -memory, np.nan), col, ls=":")
        c.loglog(t, row["msd_mobile"] * 1e6, col)
        e.semilogx(t, row["exponent_mobile"], col)
        f.semilogx(t, row["alpha2_mobile"], col)
        g.loglog(t, np.where(row["alpha2_all"] > 0, row["alpha2_all"], np.nan), col,
                 ls="--" if row["start"] == "mobile" else "-")
    D_F = D / (1.0 + k * d["mean"])
    c.loglog(t, 2 * D * t * 1e6, "k:", lw=1, label="$2Dt$")
    c.loglog(t, 2 * D_F * t * 1e6, "k--", lw=1, label=r"$2D_Ft$ (all grains, every finite-mean law)")
    a.set_xlabel("bed time $t$ [s]")
    a.set_ylabel(r"survival $\Phi_b(t)$")
    a.set_title(f"(a) bed residence times, mean {d['mean']:.3f} s", fontsize=10)
    a.legend(fontsize=7)
    b.set_xlabel("$t$ [s]")
    b.set_ylabel(r"memory $|K_\mathrm{reg}(t)|/(Dk)$ (dotted: $K_\mathrm{reg} > 0$)")
    b.set_title(r"(b) kernels $\hat K = D/(1+k\hat\Phi_b)$", fontsize=10)
    b.set_ylim(1e-6, 2)
    c.set_xlabel("$t$ [s]")
    c.set_ylabel(r"MSD of flowing-layer grains [mm$^2$]")
    c.set_title("(c) flowing-layer grains, free line", fontsize=10)
    c.legend(fontsize=7, loc="upper left")
    e.axhline(1.0, color="k", ls=":", lw=1)
    e.set_ylim(0, 1.6)  # the drum's law overshoots 1 when the grains of the first pass return
    e.set_xlabel("$t$ [s]")
    e.set_ylabel(r"local exponent $d\ln\mathrm{MSD}/d\ln t$")
    e.set_title(f"(d) the transient dip (Jeffreys: Fig. 4, {eq('mem_kernel')})", fontsize=10)
    f.set_xlabel("$t$ [s]")
    f.set_ylabel(r"$\alpha_2$, flowing-layer grains")
    f.set_title(r"(e) shape of the flowing-layer band", fontsize=10)
    g.set_xlabel("$t$ [s]")
    g.set_ylabel(r"$\alpha_2$, all grains")
    g.set_title(r"(f) shape of all grains (dashed: started mobile)", fontsize=10)
    fig.suptitle(f"Khan–Morris drum: k = {k:.3g}/s (flux balance), D = {D * 1e6:g} mm²/s", fontsize=10)
    return fig


def main(argv=None):
    """``python -m memdiff.figures.fig6_residence_times [--out DIR] [--format png|pdf] [--quick]``; returns the file."""
    args = parse(__doc__, argv)
    return write(plot, data(args.quick), args.out, NAME, args.format)


if __name__ == "__main__":
    print(main())
