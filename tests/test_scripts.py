"""Every figure and experiment script runs, as a user would run it (subprocess, MPLBACKEND=agg)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(script: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="agg")
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, env=env, cwd=ROOT)


def test_exact_comparison_figure(tmp_path):
    r = _run(ROOT / "paper_figs" / "exact_comparison.py", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "exact_comparison.png").stat().st_size > 10_000
    numbers = json.loads((tmp_path / "exact_comparison.json").read_text())
    for Da in ("Da=0.005", "Da=0.05"):
        assert numbers[Da]["max rel. diff, consistent a_n vs expm (n=1..10, T=0.01,0.1)"] < 1e-12
        assert numbers[Da]["max rel. diff, printed a_n vs expm (n=1..10, T=0.01,0.1)"] > 1.0


def test_solver_benchmark_quick(tmp_path):
    out = tmp_path / "bench.json"
    r = _run(ROOT / "experiments" / "bench_solver.py", "--quick", "--repeats", "1", "--out", str(out))
    assert r.returncode == 0, r.stderr
    result = json.loads(out.read_text())
    assert {row["case"] for row in result["results"]} == {
        "jeffreys exponential", "power law gl (direct sums)", "power law l1 (direct sums)"
    }
    assert all(row["median_s"] > 0 for row in result["results"])
    assert result["machine"]["numba"]


def test_history_benchmark_quick(tmp_path):
    out = tmp_path / "history.json"
    r = _run(ROOT / "experiments" / "bench" / "run.py", "--quick", "--out", str(out))
    assert r.returncode == 0, r.stderr
    res = json.loads(out.read_text())
    assert res["soe_vs_l1"]["within_bound"]
    assert res["soe_long"]["n_terms"] <= 50
    rows = res["pycaputo"]["rows"]
    # the same L1 scheme on the same system: errors agree
    for row in rows:
        assert abs(row["memdiff_l1_error"] - row["pycaputo_error"]) <= 0.1 * row["pycaputo_error"]
    # the solver's sweep does the bare loop's work and more, so it cannot beat that loop in the same order
    # by much (the faces-outer reference walks across memory: the solver beats it 1.3-2x)
    assert 0 < res["throughput"]["fraction_of_peak_along_memory"] <= 1.2


@pytest.mark.parametrize("script", ["convergence.py", "msd_tumbler.py", "apparent_exponent.py", "identifiability.py",
                                    "two_observers.py", "two_species_accuracy.py", "range_scan.py"])
def test_experiment_scripts_quick(script, tmp_path):
    args = ["--quick", "--out", str(tmp_path)]
    if script == "convergence.py":
        args += ["--doc", str(tmp_path / "convergence.md")]
    r = _run(ROOT / "experiments" / script, *args)
    assert r.returncode == 0, r.stderr
    assert str(tmp_path) in r.stdout
    assert any(tmp_path.iterdir())


def test_model_adequacy_study_quick(tmp_path):
    r = _run(ROOT / "experiments" / "model_adequacy.py", "--quick", "--jobs", "1", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "model_adequacy.json").read_text())["cases"]["main"]["summary"]
    # fBm: recovered as Gaussian anomalous; without that candidate no model is adequate
    assert res["fbm"]["recovered"] == 1.0 and res["fbm"]["none_when_removed"] == 1.0
    assert res["two_state_all"]["recovered"] == 1.0
    assert sum(res["fbm"]["verdicts"].values()) == res["fbm"]["replicates"] == 3


def test_verdict_clauses_quick(tmp_path):
    r = _run(ROOT / "experiments" / "verdict_clauses.py", "--quick", "--jobs", "1", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "verdict_clauses.json").read_text())["summary"]
    assert set(res) == {"brownian", "two_state_all"}
    for row in res.values():
        assert sum(row["verdicts"].values()) == row["replicates"] == 2
    # true two-state grains: Jeffreys named, its parameters determined, no caveat
    assert res["two_state_all"]["verdicts"] == {"jeffreys": 2} and res["two_state_all"]["its_model_without_caveat"] == 2


def test_residence_time_study_quick(tmp_path):
    out = tmp_path / "residence.json"
    r = _run(ROOT / "experiments" / "residence_times.py", "--quick", "--out", str(out), "--figure-dir", str(tmp_path))
    assert r.returncode == 0, r.stderr
    res = json.loads(out.read_text())
    drum = res["drum"]
    assert abs(drum["geometric_mean_s"] / drum["little_law_mean_s"] - 1) < 1e-10
    assert abs(drum["paper_bed_mean_s"] / drum["geometric_mean_s"] - 2) < 0.05  # the factor-2 slip of Eq. (9)
    assert max(res["all_grain_msd_vs_2DFt"].values()) < 1e-8
    assert (tmp_path / "fig6_residence_times.png").stat().st_size > 10_000


def test_laplace_benchmark_quick(tmp_path):
    out = tmp_path / "laplace.json"
    r = _run(ROOT / "experiments" / "bench" / "laplace.py", "--quick", "--out", str(out))
    assert r.returncode == 0, r.stderr
    cases = json.loads(out.read_text())["cases"]
    assert cases and all(c["max_abs_error"] < 1e-10 for c in cases)


def test_fitted_sum_benchmark_quick(tmp_path):
    out = tmp_path / "fitted.json"
    r = _run(ROOT / "experiments" / "bench" / "fitted.py", "--quick", "--out", str(out))
    assert r.returncode == 0, r.stderr
    res = json.loads(out.read_text())
    assert res["scheme"] == "exponential" and res["fit_error"] <= res["tol"]
    assert res["relative_mass_change"] < 1e-12
