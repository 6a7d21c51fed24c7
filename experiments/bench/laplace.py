"""Laplace-exact mode references: time and accuracy of memdiff.exact.laplace_modes.

1000 modes (mu log-spaced in [1e-2, 1e7]) x 100 times (log-spaced in [1e-4, 1e2]) for Jeffreys and
PowerLaw (hyperbolic contour) and for a delayed kernel, a deterministic bed time (Fourier series on
a Bromwich line); the median wall and CPU time of ``--repeats`` runs, and the largest error against an independent
reference (the two-species closed form, the Mittag-Leffler modes, the exact series of the
deterministic bed on every 50th mode). Prints the machine, the versions and a table; writes JSON.

    python experiments/bench/laplace.py [--quick] [--repeats 5] [--out experiments/results/bench_laplace.json]

``--quick`` shrinks the problem to 100 modes x 20 times and one run (a smoke test).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import gammainc, gammaln

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from bench_solver import machine  # noqa: E402

from memdiff import exact  # noqa: E402
from memdiff.kernels import Jeffreys, MemoryKernel, PowerLaw  # noqa: E402


@dataclass(frozen=True, repr=False)
class DeterministicBed(MemoryKernel):
    """K^ = D/(1 + k Phi^), Phi^ = (1 - e^{-s tau})/s: every bed stay lasts tau (DESIGN.md §6)."""

    D: float
    k: float
    tau: float
    laplace_delayed = True

    @property
    def local_diffusivity(self) -> float:
        return self.D

    def regular(self, t):
        raise NotImplementedError

    def laplace(self, s):
        s = np.asarray(s, dtype=complex)
        return self.D / (1.0 - self.k * np.expm1(-s * self.tau) / s)


def deterministic_bed_mode(mu, t, *, D, k, tau):
    """The exact finite series of the mode (positive terms; see tests/test_laplace_exact.py)."""
    c = mu * D + k
    out, n = 0.0, 0
    while n * tau < t:
        u = t - n * tau
        out += math.exp(n * math.log(k) + (n * math.log(u) if n else 0.0) - c * u - gammaln(n + 1))
        window = gammainc(n + 1, c * u) - (gammainc(n + 1, c * (u - tau)) if u > tau else 0.0)
        if window > 0:
            out += math.exp((n + 1) * math.log(k) + math.log(window) - (n + 1) * math.log(c))
        n += 1
    return out


def timed(run, repeats: int):
    """Median wall time, the wall times, the median CPU time of this process (on a shared machine
    the wall time also counts the other processes' turns), and the last result."""
    out = run()  # warm-up
    times, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        out = run()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(times), times, statistics.median(cpu), out


def case(name, kernel, mu, t, repeats, reference, method):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        median, times, cpu, m = timed(lambda: exact.laplace_modes(kernel, mu, t), repeats)
    cols, ref = reference(mu, t)
    return {"case": name, "kernel": repr(kernel), "method": method, "n_modes": int(mu.size), "n_times": int(t.size),
            "median_s": median, "runs_s": times, "median_cpu_s": cpu, "max_abs_error": float(np.max(np.abs(m[:, cols] - ref))),
            "reference": reference.__doc__, "warnings": sorted({str(w.message)[:160] for w in caught})}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "results" / "bench_laplace.json")
    args = p.parse_args(argv)
    n_modes, n_times, repeats = (100, 20, 1) if args.quick else (1000, 100, args.repeats)
    mu = np.logspace(-2, 7, n_modes)
    t = np.logspace(-4, 2, n_times)
    res = {"machine": machine(), "load_average_1min": os.getloadavg()[0],  # other processes share the cores
           "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS"), "quick": args.quick, "cases": []}
    m = res["machine"]
    print(f"machine: {m['cpu']} ({m['cores']} cores), {m['platform']}, load average {res['load_average_1min']:.2f}")
    print(f"python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, memdiff {m['memdiff']}")

    beta, Da = 0.1, 0.05

    def two_species(mu, t):
        """two_species_modes (closed form), every mode"""
        a, _ = exact.two_species_modes(mu[None, :], t[:, None], beta / (1 + beta), 1 / (1 + beta), beta=beta, Da=Da)
        return slice(None), a * (1 + beta) / beta

    def mittag_leffler(mu, t):
        """fractional_modes (Mittag-Leffler), every mode"""
        return slice(None), exact.fractional_modes(mu[None, :], t[:, None], alpha=0.5)

    bed = DeterministicBed(1.0, 2.0, 1.5)

    def series(mu, t):
        """exact finite series, every 50th mode"""
        cols = np.arange(0, mu.size, 50)
        return cols, np.array([[deterministic_bed_mode(x, tt, D=bed.D, k=bed.k, tau=bed.tau) for x in mu[cols]] for tt in t])

    res["cases"].append(case("Jeffreys", Jeffreys(1.0, 1.0 / Da, beta), mu, t, repeats, two_species, "contour"))
    res["cases"].append(case("PowerLaw", PowerLaw(1.0, 0.5), mu, t, repeats, mittag_leffler, "contour"))
    res["cases"].append(case("deterministic bed (delayed)", bed, mu, t, repeats, series, "bromwich"))

    print(f"\nlaplace_modes, {n_modes} modes x {n_times} times (mu in [1e-2, 1e7], t in [1e-4, 1e2]), "
          f"median of {repeats} run(s)")
    print(f"  {'kernel':30s} {'method':9s} {'wall':>11s} {'cpu':>11s} {'max |error|':>12s}  reference")
    for r in res["cases"]:
        print(f"  {r['case']:30s} {r['method']:9s} {r['median_s'] * 1e3:8.1f} ms {r['median_cpu_s'] * 1e3:8.1f} ms "
              f"{r['max_abs_error']:12.2e}  {r['reference']}")
        for w in r["warnings"]:
            print(f"      warning: {w}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=2, default=float))
    print(f"\nwrote {args.out}")
    return res


if __name__ == "__main__":
    main()
