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


def test_solve_info_msd_end_to_end(tmp_path):
    out = tmp_path / "run.nc"
    r = run("solve", "--kernel", "power_law", "--param", "D_alpha=1", "--param", "alpha=0.5", "--t-final", "0.2",
            "--n-steps", "200", "--grading", "3", "--n-cells", "40", "--scheme", "soe", "--tol", "1e-8",
            "--n-saves", "11", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""  # no progress bar when asked not to
    sol = memdiff.load(out)
    assert sol.scheme == "soe" and sol.t.size == 11 and not sol.time_grid.is_uniform
    r = run("info", str(out))
    assert r.returncode == 0 and "PowerLaw(D_alpha=1.0, alpha=0.5)" in r.stdout and "graded (r = 3)" in r.stdout
    r = run("msd", str(out), "--csv", "--fit", "0.05", "0.2")
    assert r.returncode == 0
    lines = r.stdout.splitlines()
    assert lines[0] == "t,msd,local_exponent" and len(lines) == 1 + 11 + 1
    rows = [list(map(float, line.split(","))) for line in lines[1:-1]]
    import numpy as np

    np.testing.assert_allclose([row[1] for row in rows], sol.msd(), rtol=1e-7)
    assert lines[-1].startswith("# fit over [0.05, 0.2]: exponent")


def test_plug_in_kernel_listed_and_solved(tmp_path):
    (tmp_path / "cli_plugin.py").write_text(
        "from dataclasses import dataclass\n"
        "import numpy as np\n"
        "from memdiff.kernels import MemoryKernel, ExponentialSum\n\n"
        "@dataclass(frozen=True, repr=False)\n"
        "class Maxwell(MemoryKernel):\n"
        "    D: float\n"
        "    tau: float\n"
        "    @property\n"
        "    def local_diffusivity(self):\n"
        "        return self.D\n"
        "    def regular(self, t):\n"
        "        return -0.5 * self.D / self.tau * np.exp(-np.asarray(t) / self.tau)\n"
        "    def exponential_sum(self):\n"
        "        return ExponentialSum(np.array([-0.5 * self.D / self.tau]), np.array([1 / self.tau]))\n"
    )
    dist = tmp_path / "cli_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: cli-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[memdiff.kernels]\nmaxwell = cli_plugin:Maxwell\n")
    import os

    env = dict(os.environ, PYTHONPATH=str(tmp_path) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    listing = subprocess.run([sys.executable, "-m", "memdiff", "kernels"], capture_output=True, text=True, env=env)
    assert listing.returncode == 0 and any(line.startswith("maxwell") for line in listing.stdout.splitlines())
    out = tmp_path / "m.nc"
    r = subprocess.run([sys.executable, "-m", "memdiff", "solve", "--kernel", "maxwell", "--param", "D=1", "--param", "tau=0.1",
                        "--t-final", "0.1", "--dt", "0.01", "--n-cells", "20", "--out", str(out)], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-m", "memdiff", "info", str(out)], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and "Maxwell(D=1.0, tau=0.1)" in r.stdout


import pytest  # noqa: E402


@pytest.mark.parametrize(
    "args",
    [
        ("solve", "--kernel", "nope", "--t-final", "1", "--dt", "0.1", "--n-cells", "10", "--out", "x.nc"),
        ("solve", "--kernel", "jeffreys", "--t-final", "1", "--n-cells", "10", "--out", "x.nc"),
        ("solve", "--kernel", "fickian", "--param", "D", "--t-final", "1", "--dt", "0.1", "--n-cells", "10", "--out", "x.nc"),
        ("solve", "--kernel", "fickian", "--param", "D=-1", "--t-final", "1", "--dt", "0.1", "--n-cells", "10", "--out", "x.nc"),
        ("info", "does-not-exist.nc"),
        ("msd", "does-not-exist.nc", "--fit", "1"),
        ("bogus",),
    ],
)
def test_bad_arguments_one_line_exit_2(args, tmp_path):
    r = subprocess.run([sys.executable, "-m", "memdiff", *args], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_cli_checkpoint_and_resume(tmp_path):
    ck, full, again = tmp_path / "c.ckpt", tmp_path / "full.nc", tmp_path / "again.nc"
    r = run("solve", "--kernel", "jeffreys", "--param", "D=1", "--param", "k=50", "--param", "beta=0.2", "--t-final", "0.5",
            "--dt", "0.001", "--n-cells", "30", "--n-saves", "6", "--checkpoint", str(ck), "--checkpoint-every", "120", "--out", str(full))
    assert r.returncode == 0, r.stderr
    r = run("solve", "--resume", str(ck), "--out", str(again))
    assert r.returncode == 0, r.stderr
    import numpy as np

    a, b = memdiff.load(full), memdiff.load(again)
    assert np.array_equal(a.c, b.c) and np.array_equal(a.t, b.t)
