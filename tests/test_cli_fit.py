"""``memdiff fit``: tracked grains in a CSV file to a verdict, run as a user would (a subprocess) for
the verdicts, and in this process (``cli.main``) for the batteries of refusals."""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

import memdiff
from memdiff import cli, particles
from memdiff.cli import _fit
from memdiff.fit import compare
from memdiff.tracks import read_tracks, write_tracks

T = np.geomspace(0.1, 10.0, 8)


def run(*args):
    return subprocess.run([sys.executable, "-m", "memdiff", *map(str, args)], capture_output=True, text=True)


def run_here(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in args])
        except SystemExit as stop:  # argparse
            code = stop.code if isinstance(stop.code, int) else 1
    return subprocess.CompletedProcess(["memdiff", *args], code, out.getvalue(), err.getvalue())


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Two-state grains imaged in the flowing layer only (D = 1, k = 0.9, beta = 1/9: memory time
    1/(k(1+beta)) = 1, two decades of times around it), and fractional Brownian motion seen at every
    time (MSD 2K t^0.5, Gaussian: no memory-flux model describes it)."""
    folder = tmp_path_factory.mktemp("tracks")
    grains = memdiff.particles.two_state(3000, D=1.0, k=0.9, beta=1 / 9, t=T, L=math.inf, seed=1)
    two_state = write_tracks(folder / "two_state.csv", T, np.where(grains.mobile, grains.x, np.nan), grains.x0)
    grains = memdiff.particles.fbm(3000, alpha=0.5, K=0.5, t=T, L=math.inf, seed=2)
    fbm = write_tracks(folder / "fbm.csv", T, grains.x, grains.x0)
    return {"two_state": two_state, "fbm": fbm, "folder": folder}


def _parameters(stdout: str) -> dict[str, dict[str, tuple[float, float, str]]]:
    """``model -> name -> (value, stderr, unit)`` from the parameters block."""
    block = stdout.split("parameters, +- standard error:\n", 1)[1]
    out, model = {}, None
    for line in block.splitlines():
        if m := re.fullmatch(r"  (\w+) \((?:not )?adequate[^)]*\):", line):
            model = out.setdefault(m[1], {})
        elif m := re.fullmatch(r"    (\w+) += (\S+) \+- (\S+)(?:  (.+))?", line):
            model[m[1]] = (float(m[2]), float(m[3]), m[4] or "")
        else:
            raise AssertionError(f"unexpected line in the parameters block: {line!r}")
    return out


def test_two_state_tracks_of_the_flowing_layer_name_jeffreys(files):
    r = run("fit", files["two_state"], "--observer", "mobile", "--units", "mm,s", "--seed", "1")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == (f"{files['two_state']}: 3000 grains tagged at t0 = 0 s, seen at 8 times after it; "
                        "window t - t0 = 0.1 .. 10 s")
    assert lines[1].startswith("observer: mobile (grains seen only while in the flowing layer); units: length mm, "
                               "time s (labels: values are not converted); bootstrap seed 1")
    # the moments table is that of the file
    m = read_tracks(files["two_state"]).moments()
    head = lines.index("moments of the displacements x(t) - x(t0), +- standard error:")
    assert lines[head + 1].split() == ["t", "-", "t0", "[s]", "seen", "MSD", "[mm^2]", "+-", "s.e.", "alpha2", "+-", "s.e."]
    table = np.array([[float(v) for v in line.split()] for line in lines[head + 2: head + 10]])
    np.testing.assert_allclose(table[:, 0], T, rtol=1e-5)
    np.testing.assert_array_equal(table[:, 1], m.n)
    np.testing.assert_allclose(table[:, 2], m.msd, rtol=1e-5)
    np.testing.assert_allclose(table[:, 3], m.msd_stderr, rtol=5e-3)
    np.testing.assert_allclose(table[:, 4], m.alpha2, atol=1e-4)
    # the comparison table and its verdict
    verdict = lines[lines.index("(adequate: p >= 0.01)") + 1]
    assert verdict.startswith("jeffreys is adequate (p = ") and "with BIC weight" in verdict
    assert lines[lines.index("(adequate: p >= 0.01)") - 4].split()[0] == "jeffreys"  # ranked first of the four
    params = _parameters(r.stdout)
    assert set(params) == {"fickian", "jeffreys", "fractional", "gaussian_anomalous"}
    jeff = params["jeffreys"]
    assert {n: u for n, (_, _, u) in jeff.items()} == {"D": "mm^2/s", "k": "1/s", "beta": "(dimensionless)"}
    assert params["fractional"]["D_alpha"][2] == "mm^2/s^alpha" and params["gaussian_anomalous"]["K"][2] == "mm^2/s^alpha"
    for name, true in (("D", 1.0), ("k", 0.9), ("beta", 1 / 9)):  # the fit found the truth, within its errors
        value, se, _ = jeff[name]
        assert abs(value - true) < 4 * se, (name, value, se)


def test_fbm_json_says_no_paper_model_is_adequate_as_the_library_does(files):
    models = ("fickian", "jeffreys", "fractional")
    r = run("fit", files["fbm"], "--models", ",".join(models), "--seed", "3", "--json")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert r.stdout.count("\n") == 1  # one JSON object, nothing else
    out = json.loads(r.stdout)
    assert set(out) >= {"times", "n", "msd", "msd_stderr", "alpha2", "alpha2_stderr", "observer", "units", "models",
                        "adequate", "verdict", "ranking", "seed", "grains"}
    assert out["observer"] == "mobile" and out["units"] == {"length": "m", "time": "s"} and out["grains"] == 3000
    assert out["verdict"].startswith("No candidate model is adequate: the best by BIC, ") and out["adequate"] == []
    assert out["caveats"] == {"model": None, "fickian_within_errors": False, "undetermined": []}
    assert set(out["models"]) == set(models) and sorted(out["ranking"]) == sorted(models)
    for fit in out["models"].values():
        assert set(fit) >= {"params", "stderr", "chi2", "dof", "p_value", "p_method", "bic", "weight", "adequate"}
        assert fit["adequate"] is False and fit["p_value"] < 0.01 and fit["p_method"] == "bootstrap"
    assert math.isclose(sum(f["weight"] for f in out["models"].values()), 1.0, rel_tol=1e-12)
    bics = [out["models"][name]["bic"] for name in out["ranking"]]
    assert bics == sorted(bics)
    # the same numbers as the library, with the same seed
    tracks = read_tracks(files["fbm"])
    m = tracks.moments()
    np.testing.assert_array_equal(out["times"], tracks.t)
    np.testing.assert_array_equal(out["n"], m.n)
    np.testing.assert_array_equal(out["msd"], m.msd)
    np.testing.assert_array_equal(out["alpha2_stderr"], m.alpha2_stderr)
    ref = compare(tracks.t, m, models=models, observer="mobile", alpha=0.01, seed=3)
    assert out["verdict"] == ref.verdict and out["ranking"] == list(ref.ranking)
    for fit in ref.results:
        got = out["models"][fit.model]
        assert got["p_value"] == fit.p_value and got["dof"] == fit.dof
        assert got["params"] == pytest.approx(dict(fit.params), rel=1e-12)
        assert got["stderr"] == pytest.approx(dict(fit.stderr), rel=1e-12)


def test_json_caveats_are_the_verdicts(tmp_path):
    """Brownian grains (never leaving the layer) whose best adequate model is a power law at alpha ~ 1:
    the JSON's caveats are the library's, and the verdict says what they say."""
    t = np.geomspace(0.01, 1.0, 10)
    s = particles.two_state(1000, D=1.0, k=1e-9, beta=1.0, t=t, L=math.inf, seed=7, mobile0=True)
    path = write_tracks(tmp_path / "brownian.csv", t, s.x, s.x0)
    r = run_here("fit", path, "--observer", "all", "--seed", "7", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    tracks = read_tracks(path)
    library = compare(tracks.t, tracks.moments(covariance=True), observer="all", seed=7)
    ref = library.caveats
    assert out["caveats"] == {"model": ref.model, "fickian_within_errors": ref.fickian_within_errors,
                              "undetermined": list(ref.undetermined)}
    assert out["caveats"]["model"] == out["adequate"][0]
    assert ("the data do not tell the spreading from Fickian" in out["verdict"]) == ref.fickian_within_errors
    # every model's undetermined parameters: in the JSON as in the library, flagged in the text
    assert {m: out["models"][m]["undetermined"] for m in out["models"]} == {
        r.model: list(r.undetermined) for r in library.results}
    assert any(out["models"][m]["undetermined"] for m in out["models"])  # Jeffreys: k unbounded on Brownian grains
    text = run_here("fit", path, "--observer", "all", "--seed", "7").stdout.split("parameters, +- standard error:")[1]
    checked, model = 0, None
    for line in text.strip("\n").splitlines():
        if not line.startswith("    "):  # "  jeffreys (adequate):"
            model = line.strip().split(" (", 1)[0]
            continue
        name = line.split("=")[0].strip()
        assert ("(not determined by these data)" in line) == (name in out["models"][model]["undetermined"]), line
        checked += 1
    assert checked == sum(len(m["params"]) for m in out["models"].values())


def test_the_fits_warnings_are_one_line_each_on_stderr_and_json_stays_clean(tmp_path):
    t = T[::2]
    grains = memdiff.particles.fbm(6, alpha=0.5, K=0.5, t=t, L=math.inf, seed=4)
    path = write_tracks(tmp_path / "few.csv", t, grains.x, grains.x0)
    r = run_here("fit", path, "--models", "fickian,fractional", "--observer", "all", "--seed", "5", "--json")
    assert r.returncode == 0
    out = json.loads(r.stdout)
    assert out["observer"] == "all" and set(out["models"]) == {"fickian", "fractional"}
    warned = r.stderr.splitlines()
    assert warned and all(line.startswith("memdiff fit: warning: ") for line in warned), r.stderr
    # both models' fits give this warning: it is printed once
    few = [line for line in warned if "6 grains for 8 observables" in line]
    assert len(few) == 1 and "bootstrap over" in few[0]
    assert len(set(warned)) == len(warned)


def test_nan_and_inf_are_null_in_json():
    value = {"a": math.nan, "b": [1.0, math.inf, -math.inf], "c": np.array([np.nan, 2.0]), "d": np.float64("nan"),
             "e": (np.int64(3), "x", None, True)}
    clean = _fit._finite(value)
    assert clean == {"a": None, "b": [1.0, None, None], "c": [None, 2.0], "d": None, "e": [3, "x", None, True]}
    assert json.loads(json.dumps(clean, allow_nan=False)) == clean


GOOD = "a,0,0\nb,0,1\na,1,0.5\nb,1,1.5\na,2,1\nb,2,2\n"


@pytest.mark.parametrize("text, args, message", [
    ("grain,time,z\n" + GOOD, (), "no column 't' (the t column) in the header (line 1), which has 'grain', 'time', 'z'"),
    ("grain,t,z\na,0,0\nb,0,1\na,nan,0.5\n", (), "line 4, column 't': must be a finite number, got 'nan'"),
    ("grain,t,z\na,0,0\na,1,1\na,2,2\n", (), "the file holds a single grain ('a'); the moments need at least 2 grains"),
    ("grain,t,z\n", (), "the file has a header but no data rows"),
    ("", (), "the file is empty (no header row)"),
    ("grain,t,z\n" + GOOD, ("--columns", "id,t,z"), "no column 'id' (the grain column) in the header (line 1), "
                                                     "which has 'grain', 't', 'z'"),
])
def test_bad_files_exit_2_with_one_line(tmp_path, text, args, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    r = run_here("fit", path, *args)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == f"memdiff fit: error: {path}: {message}\n"


@pytest.mark.parametrize("args, message", [
    (("--models", "fickian,brownian_motion"), "memdiff fit: error: --models: unknown model 'brownian_motion'; choose from "
                                              "fickian, jeffreys, fractional, gaussian_anomalous, heavy_tailed, power_law, "
                                              "tempered"),
    (("--models", "fickian,jeffreys,fickian"), "memdiff fit: error: --models names 'fickian' twice"),
    (("--models", "fickian,"), "memdiff fit: error: --models takes comma-separated model names, got 'fickian,'"),
    (("--models", "mobile_immobile"), "memdiff fit: error: --models: model 'mobile_immobile' has parameters that are not "
                                      "numbers (bed)"),
    (("--observer", "bed"), "memdiff fit: error: argument --observer: invalid choice: 'bed'"),
    (("--columns", "grain,t"), "memdiff fit: error: argument --columns: takes 3 comma-separated names GRAIN,T,Z, got "
                               "'grain,t'"),
    (("--columns", "grain,,z"), "memdiff fit: error: argument --columns: takes 3 comma-separated names"),
    (("--units", "m"), "memdiff fit: error: argument --units: takes 2 comma-separated names LENGTH,TIME, got 'm'"),
    (("--alpha", "1.5"), "memdiff fit: error: --alpha must be a number in (0, 1), got 1.5"),
    (("--alpha", "nan"), "memdiff fit: error: --alpha must be a number in (0, 1), got nan"),
    (("--alpha", "-0.1"), "memdiff fit: error: --alpha must be a number in (0, 1), got -0.1"),
    (("--seed", "-1"), "memdiff fit: error: --seed must be an integer >= 0, got -1"),
    (("--seed", "1.5"), "memdiff fit: error: argument --seed: invalid int value: '1.5'"),
])
def test_bad_options_exit_2_with_one_line_before_the_file_is_read(tmp_path, args, message):
    path = tmp_path / "never-read.csv"  # does not exist: the options are checked first
    r = run_here("fit", path, *args)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and r.stderr.startswith(message), r.stderr


def test_a_missing_file_in_a_real_process(tmp_path):
    r = run("fit", tmp_path / "missing.csv", "--observer", "mobile")
    assert r.returncode == 2 and r.stdout == "" and "Traceback" not in r.stderr
    assert r.stderr == f"memdiff fit: error: no file at '{tmp_path / 'missing.csv'}'\n"


def test_fit_is_listed_with_its_help():
    r = run_here("--help")
    assert re.search(r"^\s+fit\s+tracked grains \(CSV\) to a verdict", r.stdout, re.MULTILINE)
    r = run_here("fit", "--help")
    assert r.returncode == 0
    for option in ("--columns GRAIN,T,Z", "--observer {mobile,all}", "--models NAME,...", "--units LENGTH,TIME",
                   "--alpha ALPHA", "--seed SEED", "--json"):
        assert option in r.stdout
