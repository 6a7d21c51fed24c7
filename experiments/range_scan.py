"""Every parameter of every kernel, exact solution and closed form, scanned from 1e-300 to 1e300.

For each (parameter, value) the table gives the relative error against an independent
reference (the exact semi-discrete solution or the limit the model tends to, for the
solver; mpmath at 700 digits with the naive formulas, for the exact solutions and closed
forms), or "refused" and the start of the message. Other parameters stay at ordinary
values (D = 1, k = 10, beta = 0.5, alpha = 0.5, 20 cells on [-1, 1], T = 0.1 in 20 steps).
tests/test_ranges.py asserts the ends; docs/guarantees.md states the ranges.

Writes range_scan.json to --out (default experiments/results/) and prints the table.

    python experiments/range_scan.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

import mpmath as mp
import numpy as np

import memdiff
from memdiff import analysis, exact, kernels, particles

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from references import exp_mp as _exp  # noqa: E402
from references import memory_mode_factor, ml_mode_factor, semi_discrete, two_species_eig_mp  # noqa: E402

FULL = [1e-300, 1e-200, 1e-100, 1e-30, 1e-10, 1.0, 1e10, 1e30, 1e100, 1e200, 1e300]
QUICK = [1e-300, 1.0, 1e300]
GRID = memdiff.Grid(20)
C0 = 1.0 + np.cos(np.pi * GRID.z) + 0.5 * np.cos(3.0 * np.pi * GRID.z)
T, N = 0.1, 20
DPS = 700


def _heat(D):
    return lambda x, t: np.exp(-D * x * t)


def solver_error(make_kernel, factor, scheme=None):
    """Relative max error of the solve against the semi-discrete solution of ``factor``."""
    kern = make_kernel()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        got = memdiff.solve(kern, GRID, C0, t_final=T, dt=T / N, save_at=[T], scheme=scheme).c[-1]
    ref = semi_discrete(C0, GRID.n_cells, GRID.L, T, factor)
    return float(np.abs(got - ref).max() / np.abs(ref).max())


def rel(got, ref):
    """Relative error; values whose reference is below 1e-280 count as exact when |got| < 1e-250."""
    ref = mp.mpf(ref)
    if abs(ref) > mp.mpf("1.7976931348623157e308"):
        return 0.0 if math.isinf(got) else math.inf
    if not math.isfinite(got):
        return math.inf
    if abs(ref) < mp.mpf("1e-280"):
        return 0.0 if abs(got) < 1e-250 else math.inf
    return float(abs(mp.mpf(got) - ref) / abs(ref))


def two_species_error(beta, Da):
    worst = 0.0
    for x in (0.0, 9.87, 9.87e4, 9.87e12):
        if x * Da > 1e300:
            continue
        for t in (0.0, 1e-300, 1e-8, 0.1, 10.0, 1e300):
            for a0, b0 in ((beta / (1 + beta), 1 / (1 + beta)), (0.3, -0.7)):
                a, b = exact.two_species_modes(x, t, a0, b0, beta=beta, Da=Da)
                ra, rb = two_species_eig_mp(x, t, a0, b0, beta, Da, dps=DPS)
                worst = max(worst, rel(float(a), ra), rel(float(b), rb))
    return worst


def paper_error(Da):
    """Eq. (15) as printed (cosh/sinh) at 700 digits, x and T over their ranges."""
    worst = 0.0
    for x in (0.0, 9.87, 9.87e4, 9.87e12):
        for t in (0.0, 1e-300, 1e-8, 0.1, 10.0, 1e300):
            with mp.workdps(DPS):
                X, TT, B, DA = (mp.mpf(v) for v in (x, t, 0.11, Da))
                ups = (1 + B + X * DA) / (2 * DA)
                sd = mp.sqrt((1 + B + X * DA) ** 2 - 4 * X * B * DA)
                arg = TT * sd / (2 * DA)
                coef = ((1 + B) + X * DA * (1 - 2 * DA)) / sd
                ref = ((1 + coef) * _exp(arg - ups * TT) + (1 - coef) * _exp(-arg - ups * TT)) / 2
            worst = max(worst, rel(float(exact.paper_modes(x, t, beta=0.11, Da=Da)), ref))
    return worst


def fractional_error(alpha, D_alpha):
    """E_alpha(-D_alpha x T^alpha) against its power series at 60 + 2|z| digits (|z| <= 50) or its
    algebraic tail (|z| >= 1e6, six terms: exact in doubles); 1/(1+z) for alpha < 1e-100."""
    worst = 0.0
    for x in (0.0, 1.0, 9.87e12):
        for t in (0.0, 1e-300, 1.0, 1e300):
            got = float(exact.fractional_modes(x, t, alpha=alpha, D_alpha=D_alpha))
            with mp.workdps(40):
                z = mp.mpf(D_alpha) * mp.mpf(x) * mp.mpf(t) ** alpha
                if alpha < 1e-100:
                    ref = 1 / (1 + z)
                elif z <= 50:
                    with mp.workdps(60 + int(2 * z)):
                        ref = mp.nsum(lambda k, z=z: (-z) ** k * mp.rgamma(alpha * k + 1), [0, mp.inf])
                elif z >= 1e6:
                    ref = sum((-1) ** (k + 1) * z ** (-k) * mp.rgamma(1 - alpha * k) for k in range(1, 7))
                else:
                    continue
            worst = max(worst, rel(got, ref))
    return worst


def msd_jeffreys_error(D, k, beta):
    worst = 0.0
    for t in (0.0, 1e-300, 1e-10, 1.0, 1e10, 1e300):
        with mp.workdps(DPS):
            tt, DD, kk, bb = (mp.mpf(v) for v in (t, D, k, beta))
            a = kk * (1 + bb)
            D_F = DD * bb / (1 + bb)
            ref = 2 * D_F * tt + 2 * (DD - D_F) * (1 - _exp(-a * tt)) / a
        worst = max(worst, rel(float(analysis.msd_jeffreys(t, D=D, k=k, beta=beta)), ref))
    return worst


def alpha2_two_state_error(k, beta):
    worst = 0.0
    for species in ("all", "mobile", "frozen"):
        for t in (1e-300, 1e-10, 1.0, 1e10, 1e300):
            with mp.workdps(30):
                x = mp.mpf(k) * (1 + mp.mpf(beta)) * mp.mpf(t)
            if x < mp.mpf("1e-300"):
                continue  # the limits at x = 0 (1/beta, 0, inf), checked in tests/test_ranges.py
            digits = int(-mp.log10(x)) if x < 1 else 0
            with mp.workdps(100 + 3 * digits + (DPS if x >= 1 else 0)):
                p = mp.mpf(beta) / (1 + mp.mpf(beta))
                q = 1 - p
                c = {"all": 0, "mobile": q, "frozen": -p}[species]
                F = (x - 1 + _exp(-x)) / x**2
                H = (1 - (1 + x) * _exp(-x)) / x**2
                m1 = (p + c) - c * x * F
                ref = 2 * (p * p / 2 + (q + c) * p * F + c * q * H) / (m1 * m1) - 1
            worst = max(worst, rel(float(analysis.alpha2_two_state(t, k=k, beta=beta, species=species)), ref))
    return worst


def cases(values):
    """(area, parameter, value, callable returning a relative error)."""
    out = []
    for v in values:
        out += [
            ("solver", "Fickian D", v, lambda v=v: solver_error(lambda: kernels.Fickian(v), _heat(v))),
            ("solver", "Jeffreys D", v, lambda v=v: solver_error(lambda: kernels.Jeffreys(v, 10.0, 0.5),
                                                                 memory_mode_factor(v, [-10.0 * v], [15.0]))),
            ("solver", "Jeffreys k", v, lambda v=v: solver_error(
                lambda: kernels.Jeffreys(1.0, v, 0.5),
                _heat(1.0) if v < 1e-10 else (_heat(1.0 / 3.0) if v > 1e10 else memory_mode_factor(1.0, [-v], [1.5 * v])))),
            ("solver", "Jeffreys k (product)", v, lambda v=v: solver_error(
                lambda: kernels.Jeffreys(1.0, v, 0.5),
                _heat(1.0) if v < 1e-10 else (_heat(1.0 / 3.0) if v > 1e10 else memory_mode_factor(1.0, [-v], [1.5 * v])),
                "product")),
            ("solver", "Jeffreys beta", v, lambda v=v: solver_error(
                lambda: kernels.Jeffreys(1.0, 10.0, v), _heat(1.0) if v > 1e10 else memory_mode_factor(1.0, [-10.0], [10.0 * (1 + v)]))),
        ]
        for scheme in ("l1", "gl", "soe"):
            out.append(("solver", f"PowerLaw D_alpha ({scheme})", v, lambda v=v, s=scheme: solver_error(
                lambda: kernels.PowerLaw(v, 0.5), ml_mode_factor(0.5, v), s)))
        out += [
            ("exact", "two_species_modes beta", v, lambda v=v: two_species_error(v, 0.05)),
            ("exact", "two_species_modes Da", v, lambda v=v: two_species_error(0.11, v)),
            ("exact", "paper_modes Da", v, lambda v=v: paper_error(v)),
            ("exact", "heat_modes D", v, lambda v=v: max(rel(float(exact.heat_modes(x, 0.1, D=v)), mp.exp(-mp.mpf(v) * x * mp.mpf(0.1)))
                                                       for x in (0.0, 1.0, 1e4))),
            ("exact", "fractional_modes D_alpha", v, lambda v=v: fractional_error(0.5, v)),
            ("analysis", "msd_jeffreys D", v, lambda v=v: msd_jeffreys_error(v, 1.0, 0.5)),
            ("analysis", "msd_jeffreys k", v, lambda v=v: msd_jeffreys_error(1.0, v, 0.5)),
            ("analysis", "msd_jeffreys beta", v, lambda v=v: msd_jeffreys_error(1.0, 1.0, v)),
            ("analysis", "alpha2_two_state k", v, lambda v=v: alpha2_two_state_error(v, 0.5)),
            ("analysis", "alpha2_two_state beta", v, lambda v=v: alpha2_two_state_error(1.0, v)),
            ("grid", "Grid L (D scaled by L^2)", v, lambda v=v: scale_error(length=v)),
            ("solve", "t_final (rates scaled by 1/t_final)", v, lambda v=v: scale_error(time=v)),
            ("particles", "two_state k (100 grains, t = 1)", v, lambda v=v: particle_cost(
                lambda: particles.two_state(100, D=1.0, k=v, beta=1.0, t=[1.0], seed=0))),
            ("particles", "ctrw tau (100 grains, t = 1)", v, lambda v=v: particle_cost(
                lambda: particles.ctrw(100, alpha=0.5, D_alpha=1.0, t=[1.0], tau=v, seed=0))),
        ]
    for n in ([2, 1000, 10**8 + 1] if values is QUICK else [2, 1000, 10**6, 10**8 + 1]):
        out.append(("grid", "Grid n_cells (Fickian, 10 steps)", float(n), lambda n=n: cells_error(n)))
    for a in (1e-300, 1e-8, 1e-5, 0.5, 1 - 1e-8, 1 - 2**-52):
        out.append(("exact", "fractional_modes alpha", a, lambda a=a: fractional_error(a, 1.0)))
        for scheme in ("l1", "gl", "soe"):
            factor = (lambda x, t: 1.0 / (1.0 + x)) if a < 1e-100 else ml_mode_factor(a, 1.0)
            out.append(("solver", f"PowerLaw alpha ({scheme})", a, lambda a=a, s=scheme, f=factor: solver_error(
                lambda: kernels.PowerLaw(1.0, a), f, s)))
        out.append(("analysis", "alpha2_fractional alpha", a, lambda a=a: rel(
            analysis.alpha2_fractional(a), mp.mpf(2) * mp.gamma(1 + mp.mpf(a)) ** 2 / mp.gamma(1 + 2 * mp.mpf(a)) - 1)))
    return out


def cells_error(n):
    """Fickian, band plus sin(7z) data, T = 0.1 in 10 steps, against the semi-discrete solution."""
    grid = memdiff.Grid(n)
    c0 = 1.0 + np.sin(7.0 * grid.z) + (np.abs(grid.z) < 0.2)
    got = memdiff.solve(kernels.Fickian(1.0), grid, c0, t_final=0.1, dt=0.01, save_at=[0.1]).c[-1]
    ref = semi_discrete(c0, n, 1.0, 0.1, _heat(1.0))
    return float(np.abs(got - ref).max() / np.abs(ref).max())


def scale_error(length=1.0, time=1.0):
    """The same dimensionless Fickian and power-law problems in other units: relative difference."""
    grid = memdiff.Grid(20, L=length)
    worst = 0.0
    for make in (lambda d, s: kernels.Fickian(0.7 * d), lambda d, s: kernels.PowerLaw(d * s**0.5, 0.5)):
        got = memdiff.solve(make(length**2 / time, time), grid, C0, t_final=T * time, dt=T * time / N,
                            save_at=[T * time]).c[-1]
        ref = memdiff.solve(make(1.0, 1.0), GRID, C0, t_final=T, dt=T / N, save_at=[T]).c[-1]
        worst = max(worst, float(np.abs(got - ref).max() / np.abs(ref).max()))
    return worst


def particle_cost(call):
    """'ran' (its wall time) or the refusal; particle accuracy is tests/test_particles.py's."""
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            call()
        except RuntimeWarning as w:
            return f"warns: {str(w)[:60]}"
    return f"ran in {time.perf_counter() - start:.2g} s"


def run(values):
    rows = []
    for area, name, value, fn in cases(values):
        try:
            with np.errstate(all="ignore"):
                res = fn()
            row = {"area": area, "parameter": name, "value": value, "outcome": "accurate" if not isinstance(res, str) else "ran",
                   "relative_error": res if not isinstance(res, str) else None, "note": res if isinstance(res, str) else ""}
        except ValueError as err:
            row = {"area": area, "parameter": name, "value": value, "outcome": "refused", "relative_error": None,
                   "note": str(err)}
        rows.append(row)
        shown = (f"{row['relative_error']:.2g}" if row["relative_error"] is not None else row["note"][:100])
        print(f"{area:>9}  {name:<38} {value:>9.3g}  {row['outcome']:<8}  {shown}", flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the ends and 1 only (seconds)")
    ap.add_argument("--out", type=Path, default=ROOT / "experiments" / "results")
    args = ap.parse_args(argv)
    start = time.perf_counter()
    rows = run(QUICK if args.quick else FULL)
    bad = [r for r in rows if r["outcome"] == "accurate" and not r["relative_error"] <= 1e-2]
    args.out.mkdir(parents=True, exist_ok=True)
    result = {"values": QUICK if args.quick else FULL, "rows": rows, "inaccurate": bad,
              "wall_s": time.perf_counter() - start}
    (args.out / "range_scan.json").write_text(json.dumps(result, indent=1))
    print(f"{len(rows)} cases, {sum(r['outcome'] == 'refused' for r in rows)} refused, {len(bad)} above 1e-2 "
          f"relative error; {result['wall_s']:.0f} s; wrote {args.out}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
