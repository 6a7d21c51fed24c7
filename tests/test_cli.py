"""The memdiff command line, run as a user would (in a subprocess)."""

from __future__ import annotations

import subprocess
import sys

import memdiff


def run(*args):
    return subprocess.run([sys.executable, "-m", "memdiff", *args], capture_output=True, text=True)


def test_version_and_help():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"memdiff {memdiff.__version__}"
    r = run("--help")
    assert r.returncode == 0 and "params" in r.stdout


def test_params_default_is_khan_morris():
    r = run("params")
    assert r.returncode == 0, r.stderr
    p = memdiff.TumblerParameters.khan_morris_2005()
    rows = dict(line.rsplit(None, 1) for line in r.stdout.splitlines() if line.startswith("  "))
    rows = {k.strip(): float(v) for k, v in rows.items()}
    assert rows["Da"] == float(f"{p.Da:.6g}")
    assert rows["beta"] == float(f"{p.beta:.6g}")


def test_params_override():
    r = run("params", "--phi", "0.25", "--delta0", "0.001")
    assert r.returncode == 0
    p = memdiff.TumblerParameters(R=14.25e-3, L=0.3, omega=0.62 * 2 * 3.141592653589793, phi=0.25, delta0=1e-3, D=1e-6)
    assert f"{p.beta:.6g}" in r.stdout


def test_bad_argument_is_one_line_exit_2():
    r = run("params", "--phi", "2")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "phi must" in r.stderr and "Traceback" not in r.stderr
    r = run("params", "--phi", "abc")
    assert r.returncode == 2 and "Traceback" not in r.stderr
