"""The memdiff command line, run as a user would: in a subprocess (``run``) for the entry point,
end-to-end runs, signals and imports; in this process (``run_here``, the same ``cli.main`` the
entry point calls) for batteries of outputs and messages on files made once."""

from __future__ import annotations

import csv
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import memdiff
from checks import one_error_line, run_here
from memdiff import kernels


def run(*args):
    return subprocess.run([sys.executable, "-m", "memdiff", *args], capture_output=True, text=True)


def test_version_and_help():
    r = run("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"memdiff {memdiff.__version__}"
    r = run("--help")
    assert r.returncode == 0 and "params" in r.stdout


def test_output_into_a_closed_pipe_stops_quietly():
    """``memdiff kernels | head -0``: the reader is gone before the first line; memdiff stops with the
    shell's SIGPIPE code and prints nothing (it printed "error: [Errno 32] Broken pipe", exit 2)."""
    p = subprocess.Popen([sys.executable, "-m", "memdiff", "kernels"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # before the interpreter has started: its first write meets no reader
    stderr = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141, stderr
    assert stderr == ""


def _rows(stdout):
    """``label -> value`` of the indented lines of ``memdiff params``."""
    return {label: float(value) for label, value in re.findall(r"^  (\S.*?) {2,}(\S+)$", stdout, re.MULTILINE)}


def test_params_default_is_khan_morris():
    r = run("params")
    assert r.returncode == 0, r.stderr
    p = memdiff.TumblerParameters.khan_morris_2005()
    rows = _rows(r.stdout)
    assert rows["Da [-]"] == float(f"{p.Da:.6g}")
    assert rows["beta [-]"] == float(f"{p.beta:.6g}")


def test_params_prints_a_unit_for_every_number():
    r = run("params", "--phi", "0.25")
    assert r.returncode == 0, r.stderr
    p = memdiff.TumblerParameters(R=14.25e-3, L=0.3, omega=0.62 * 2 * 3.141592653589793, phi=0.25, delta0=1.425e-3, D=1e-6)
    rows = _rows(r.stdout)
    inputs = {"R [m]": p.R, "L [m] (half-length)": p.L, "omega [rad/s]": p.omega, "phi [-]": p.phi,
              "delta0 [m]": p.delta0, "D [m^2/s]": p.D}
    derived = {(key if "[" in key else f"{key} [-]"): value for key, value in p.summary().items()}
    assert rows == {label: float(f"{value:.6g}") for label, value in {**inputs, **derived}.items()}
    numbered = [line for line in r.stdout.splitlines() if line.startswith("  ")]
    assert len(numbered) == len(inputs) + len(derived)
    assert all(re.search(r"\[[^\]]+\]", line) for line in numbered)  # every number has its unit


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
    assert lines[0] == "t,msd,spreading,local_exponent" and len(lines) == 1 + 11 + 1
    rows = [list(map(float, line.split(","))) for line in lines[1:-1]]
    np.testing.assert_allclose([row[1] for row in rows], sol.msd(), rtol=1e-9)
    np.testing.assert_allclose([row[2] for row in rows], sol.spreading(), rtol=1e-9, atol=1e-15)
    assert lines[-1].startswith("# fit of the spreading over [0.05, 0.2]: spreading ~ t^gamma, gamma = ")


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
    env = dict(os.environ, PYTHONPATH=str(tmp_path) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    listing = subprocess.run([sys.executable, "-m", "memdiff", "kernels"], capture_output=True, text=True, env=env)
    assert listing.returncode == 0 and any(line.startswith("maxwell") for line in listing.stdout.splitlines())
    out = tmp_path / "m.nc"
    r = subprocess.run([sys.executable, "-m", "memdiff", "solve", "--kernel", "maxwell", "--param", "D=1", "--param", "tau=0.1",
                        "--t-final", "0.1", "--dt", "0.01", "--n-cells", "20", "--out", str(out)], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-m", "memdiff", "info", str(out)], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and "Maxwell(D=1.0, tau=0.1)" in r.stdout


@pytest.mark.parametrize(
    "args",
    [
        ("solve", "--kernel", "nope", "--t-final", "1", "--dt", "0.1", "--n-cells", "10", "--out", "x.nc"),
        ("solve", "--kernel", "jeffreys", "--t-final", "1", "--n-cells", "10", "--out", "x.nc"),
        ("solve", "--kernel", "fickian", "--param", "D", "--t-final", "1", "--dt", "0.1", "--n-cells", "10", "--out", "x.nc"),
        ("solve", "--kernel", "fickian", "--param", "D=-1", "--t-final", "1", "--dt", "0.1", "--n-cells", "10", "--out", "x.nc"),
        ("info", "does-not-exist.nc"),
        ("msd", "does-not-exist.nc", "--fit", "1"),
        ("fit", "does-not-exist.csv"),
        ("fit", "does-not-exist.csv", "--observer", "bed"),
        ("fit", "does-not-exist.csv", "--models", "fickian,nope"),
        ("fit", "does-not-exist.csv", "--columns", "grain,t"),
        ("fit", "does-not-exist.csv", "--alpha", "-1e-3"),
        ("fit", "."),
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
    a, b = memdiff.load(full), memdiff.load(again)
    assert np.array_equal(a.c, b.c) and np.array_equal(a.t, b.t)


# --- the command line as people type it (issue 12 §3) -------------------------------------

SOLVE = ("solve", "--kernel", "fickian", "--param", "D=1", "--t-final", "1", "--dt", "0.1", "--n-cells", "10", "--out", "x.nc")


def _with(args, **options):
    """``SOLVE`` with ``--name value`` replaced (or added)."""
    out = list(args)
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if flag in out:
            out[out.index(flag) + 1] = value
        else:
            out += [flag, value]
    return out


@pytest.mark.parametrize("option, value, message", [
    ("dt", "-1e-3", "dt must be a finite number > 0, got -0.001"),
    ("dt", "-2.5E+1", "dt must be a finite number > 0, got -25.0"),
    ("dt", "-inf", "dt must be a finite number > 0, got -inf"),
    ("dt", "-.5", "dt must be a finite number > 0, got -0.5"),
    ("t_final", "-1", "t_final must be a finite number > 0, got -1.0"),
    ("t_final", "-1e2", "t_final must be a finite number > 0, got -100.0"),
    ("L", "-2e0", "L must be a finite number > 0, got -2.0"),
    ("n_cells", "-3", "n_cells must be an integer >= 2, got -3"),
])
def test_negative_numbers_reach_memdiffs_own_message(option, value, message, tmp_path):
    """argparse (up to Python 3.12) takes '-1e-3' for an option and said 'expected one argument'."""
    r = run_here(*_with(SOLVE, **{option: value}), cwd=tmp_path)
    assert one_error_line(r) == f"memdiff solve: error: {message}"


def test_negative_numbers_everywhere_else(tmp_path):
    r = subprocess.run([sys.executable, "-m", "memdiff", *SOLVE, "--param", "D=-1e-3"], capture_output=True, text=True,
                       cwd=tmp_path)
    assert one_error_line(r) == "memdiff solve: error: --param D is given twice (1 and -0.001)"
    r = run("params", "--phi", "-1e-1")
    assert one_error_line(r).startswith("memdiff params: error: phi must be a finite number in (0, 1], got -0.1")
    r = run("msd", str(tmp_path / "none.nc"), "--fit", "-1e-3", "1")
    assert one_error_line(r) == f"memdiff msd: error: path: no file at '{tmp_path / 'none.nc'}'"
    r = run("solve", "--dt", "-x")  # not a number: still argparse's own word
    assert one_error_line(r) == "memdiff solve: error: argument --dt: expected one argument"


def test_kernel_parameters_are_named_when_missing_or_unknown(tmp_path):
    args = ["solve", "--kernel", "jeffreys", "--param", "D=1", "--param", "k=200", "--t-final", "1", "--dt", "0.1",
            "--n-cells", "10", "--out", str(tmp_path / "x.nc")]
    assert one_error_line(run_here(*args)) == ("memdiff solve: error: kernel 'jeffreys' needs parameters D, k, beta; "
                                          "missing: beta (give them with --param NAME=VALUE)")
    assert one_error_line(run_here(*args, "--param", "bta=0.1")) == (
        "memdiff solve: error: kernel 'jeffreys' needs parameters D, k, beta; missing: beta; unexpected keyword argument 'bta' "
        "(give them with --param NAME=VALUE)")
    assert not (tmp_path / "x.nc").exists()


def test_kernel_fractional_is_the_power_law_kernel_and_is_listed(tmp_path):
    """``--kernel fractional``, the model's name in ``memdiff fit``, solves the power-law kernel: the
    same field as ``--kernel power_law``, and the file records ``power_law``."""
    common = ["--param", "D_alpha=1", "--param", "alpha=0.6", "--t-final", "0.1", "--dt", "0.01", "--n-cells", "20"]
    for name in ("fractional", "power_law"):
        r = run_here("solve", "--kernel", name, *common, "--out", tmp_path / f"{name}.nc")
        assert r.returncode == 0, r.stderr
    a, b = memdiff.load(tmp_path / "fractional.nc"), memdiff.load(tmp_path / "power_law.nc")
    assert a.kernel == b.kernel == kernels.PowerLaw(D_alpha=1.0, alpha=0.6)
    np.testing.assert_array_equal(a.c, b.c)
    entries, name = {}, None  # each kernel's lines: its own, then the indented ones below it
    for line in run_here("kernels").stdout.splitlines():
        name = line.split()[0] if not line.startswith(" ") else name
        entries.setdefault(name, []).append(line.strip())
    assert [n for n, lines in entries.items() if any(s.startswith("also named:") for s in lines)] == ["power_law"]
    assert "also named: fractional (--kernel fractional)" in entries["power_law"]


def test_a_new_run_needs_out_and_resume_needs_only_the_checkpoint(tmp_path):
    r = run_here("solve", "--kernel", "fickian", "--param", "D=1", "--t-final", "1", "--dt", "0.1", "--n-cells", "10")
    assert one_error_line(r) == "memdiff solve: error: a new run needs --out (or --resume CHECKPOINT to continue a saved one)"
    r = run_here("solve", "--kernel", "fickian")
    assert one_error_line(r) == ("memdiff solve: error: a new run needs --t-final, --n-cells, --out, --dt or --n-steps "
                                  "(or --resume CHECKPOINT to continue a saved one)")
    r = run_here(*_with(SOLVE, out=str(tmp_path / "x.nc")), "--checkpoint-every", "5")
    assert one_error_line(r) == "memdiff solve: error: --checkpoint-every needs --checkpoint (the file to write)"
    r = run_here(*_with(SOLVE, out=str(tmp_path / "nowhere" / "x.nc")))
    assert one_error_line(r) == f"memdiff solve: error: --out: the folder '{tmp_path / 'nowhere'}' does not exist"
    r = run_here(*_with(SOLVE, out=str(tmp_path)))
    assert one_error_line(r) == f"memdiff solve: error: --out: '{tmp_path}' is a directory; give a file name"
    # a checkpoint written through the Python API records no output file: --resume then needs --out
    ckpt = tmp_path / "api.ckpt"
    memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(10), np.ones(10), t_final=1.0, dt=0.01, checkpoint=ckpt,
                  checkpoint_every=30)
    r = run_here("solve", "--resume", str(ckpt))
    assert one_error_line(r) == (f"memdiff solve: error: the checkpoint '{ckpt}' does not record an output file (it was "
                                  "written by the Python API or an older memdiff); give --out")
    r = run_here("solve", "--resume", str(ckpt), "--dt", "0.5", "--kernel", "jeffreys")
    assert one_error_line(r) == "memdiff solve: error: --resume takes the run from its checkpoint: drop --kernel, --dt"
    r = run_here("solve", "--resume", str(ckpt), "--out", str(tmp_path / "api.nc"), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert memdiff.load(tmp_path / "api.nc").n_steps == 100


def test_ctrl_c_hint_works_exactly_as_printed(tmp_path):
    """Interrupted with SIGINT from outside, ``memdiff solve`` prints how to continue; that command,
    run as printed (quoting and all), writes the output file the first run was asked for, equal bit
    for bit to an uninterrupted run."""
    (tmp_path / "results").mkdir()
    cmd = [sys.executable, "-m", "memdiff", "solve", "--kernel", "jeffreys", "--param", "D=1", "--param", "k=20",
           "--param", "beta=0.111", "--n-cells", "60", "--t-final", "0.5", "--dt", "1e-6", "--n-saves", "5", "--no-progress"]
    # a test runner's worker may ignore SIGINT, and children inherit that: give the child the default
    p = subprocess.Popen([*cmd, "--out", "results/run.nc", "--checkpoint", "my run.ckpt", "--checkpoint-every", "0.2"],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while not (tmp_path / "my run.ckpt").exists() and p.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    line = one_error_line(subprocess.CompletedProcess(p.args, 2, "", err), code=2)
    hint = re.fullmatch(r"memdiff solve: interrupted at step \d+ \(t = [\d.e+-]+\); checkpoint written to 'my run.ckpt'; "
                        r"continue with: (memdiff solve --resume 'my run.ckpt')", line)
    assert hint, line
    assert not (tmp_path / "results" / "run.nc").exists()
    printed = shlex.split(hint[1])
    assert printed[0] == "memdiff"
    r = subprocess.run([sys.executable, "-m", *printed], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "results" / "run.nc"
    assert r.stdout.startswith(f"{out}: resumed from my run.ckpt; 5 saved times, 500000 steps, scheme exponential")
    r = run_here(*cmd[3:], "--out", "ref.nc", cwd=tmp_path)  # the uninterrupted run: the same cli.main, in this process
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(memdiff.load(out).c, memdiff.load(tmp_path / "ref.nc").c)


@pytest.fixture(scope="module")
def fickian_file(tmp_path_factory):
    """A Fickian band whose spreading reaches the walls by t = 0.2 (0.1 L^2/3 at t ~ 0.017)."""
    path = tmp_path_factory.mktemp("msd") / "fick.nc"
    grid = memdiff.Grid(200)
    c0 = np.where(np.abs(grid.z) < 0.1, 5.0, 0.0)
    save_at = np.concatenate([[0.0], np.geomspace(1e-3, 0.2, 30)])
    memdiff.solve(kernels.Fickian(1.0), grid, c0, t_final=0.2, dt=1e-4, save_at=save_at).save(path)
    return path


def test_msd_prints_msd_spreading_and_its_local_exponent(fickian_file):
    sol = memdiff.load(fickian_file)
    r = run_here("msd", str(fickian_file), "--fit", "0.002", "0.01")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    lines = r.stdout.splitlines()
    assert lines[1].split() == ["t", "msd", "spreading", "local", "exponent"]
    table = np.array([[float(x) for x in line.split()] for line in lines[2:-1]])
    np.testing.assert_allclose(table[:, 1], sol.msd(), rtol=1e-6)
    np.testing.assert_allclose(table[1:, 2], sol.spreading()[1:], rtol=1e-6)
    assert np.isnan(table[0, 3]) and abs(table[3, 3] - 1.0) < 0.05  # Fickian: spreading ~ 2t, exponent 1
    fit = sol.fit_spreading(0.002, 0.01)
    assert lines[-1] == (f"fit of the spreading over [0.002, 0.01]: spreading ~ t^gamma, gamma = {fit.exponent:.4f} +- "
                         f"{fit.stderr:.4f}, prefactor {fit.prefactor:.6g}, {fit.n_points} points")
    assert abs(fit.exponent - 1.0) < 0.02
    r = run_here("msd", str(fickian_file), "--fit", "0.002", "0.01", "--quantity", "msd")
    assert r.returncode == 0 and r.stderr == ""
    assert r.stdout.splitlines()[-1].startswith("fit of the msd over [0.002, 0.01]: msd ~ t^gamma, gamma = ")
    assert float(r.stdout.split("gamma = ")[-1].split()[0]) < 0.9  # the band's own variance flattens the raw MSD


def test_msd_csv_loads_with_numpy_csv_and_pandas(fickian_file, tmp_path):
    r = run_here("msd", str(fickian_file), "--csv", "--fit", "0.002", "0.01")
    assert r.returncode == 0, r.stderr
    path = tmp_path / "msd.csv"
    path.write_text(r.stdout)
    data = np.loadtxt(path, delimiter=",", comments="#", skiprows=1)
    sol = memdiff.load(fickian_file)
    assert data.shape == (sol.t.size, 4) and np.isnan(data[0, 3]) and np.all(np.isfinite(data[1:]))
    np.testing.assert_allclose(data[:, 0], sol.t, rtol=1e-10)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    assert list(rows[0]) == ["t", "msd", "spreading", "local_exponent"] and len(rows) == sol.t.size
    assert np.isnan(float(rows[0]["local_exponent"]))
    try:
        import pandas
    except ImportError:  # not a memdiff dependency; the csv module above reads the same way
        return
    frame = pandas.read_csv(path, comment="#")
    assert list(frame.columns) == ["t", "msd", "spreading", "local_exponent"] and len(frame) == sol.t.size
    assert np.isnan(frame["local_exponent"][0])


@pytest.mark.parametrize("window, message", [
    (("0.01", "0.002"), "--fit: T1 must be < T2, got 0.01 and 0.002"),
    (("-1", "0.1"), "--fit: T1 and T2 must be finite numbers > 0, got -1 and 0.1"),
    (("0", "0.1"), "--fit: T1 and T2 must be finite numbers > 0, got 0 and 0.1"),
    (("0.01", "nan"), "--fit: T1 and T2 must be finite numbers > 0, got 0.01 and nan"),
    (("0.01", "0.3"), "--fit: the window [0.01, 0.3] must lie inside the saved times [0, 0.2]"),
    (("0.0101", "0.0115"), "--fit: the window [0.0101, 0.0115] holds 1 saved time; at least 3 are needed "
                           "(31 saved from 0 to 0.2)"),
])
def test_msd_fit_window_is_checked_before_anything_is_printed(fickian_file, window, message):
    r = run_here("msd", str(fickian_file), "--fit", *window)
    assert one_error_line(r) == f"memdiff msd: error: {message}"
    assert r.stdout == ""


def test_msd_warns_in_one_line_when_the_fit_window_reaches_the_walls(fickian_file):
    for quantity in ("spreading", "msd"):
        r = run_here("msd", str(fickian_file), "--fit", "0.01", "0.2", "--quantity", quantity)
        assert r.returncode == 0
        assert r.stderr.count("\n") == 1 and r.stderr.startswith("memdiff msd: warning: the fit window [0.01, 0.2] reaches "
                                                                 "the walls"), r.stderr
        assert r.stdout.splitlines()[-1].startswith(f"fit of the {quantity} over [0.01, 0.2]")


def test_msd_needs_the_initial_state(tmp_path):
    path = tmp_path / "late.nc"
    memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(20), np.ones(20), t_final=0.1, dt=0.01, save_at=[0.05, 0.1]).save(path)
    assert one_error_line(run_here("msd", str(path))) == (f"memdiff msd: error: '{path}': the spreading needs the state at "
                                                      "t = 0, and the first saved time is 0.05")


def test_kernels_listing_is_plain_text_with_parameters():
    r = run("kernels")
    assert r.returncode == 0, r.stderr
    assert not re.search(r"``|:math:|:[a-z]+:`|\\\\|[{}]", r.stdout), r.stdout
    assert r.stdout.isascii()
    lines = r.stdout.splitlines()
    # each kernel: its name and summary on one line, its parameters on the next (sorted by name)
    at = {line.split()[0]: i for i, line in enumerate(lines) if not line.startswith(" ")}
    assert list(at) == sorted(at) and {"fickian", "jeffreys", "power_law", "tempered"} <= set(at)
    j, p, f = at["jeffreys"], at["power_law"], at["fickian"]
    assert re.fullmatch(r"jeffreys +Eq\. \(21\) \(mem_kernel\): K\(t\) = D \[2 delta\(t\) - k exp\(-k\(1\+beta\)t\)\]\.", lines[j])
    assert lines[j + 1].split() == ["parameters:", "D", ">", "0,", "k", ">", "0,", "beta", ">", "0"]
    assert re.fullmatch(r"power_law +Eq\. \(22\) \(plaw_kernel\): K\(t\) = -D_alpha \(1-alpha\)/Gamma\(alpha\) t\^\(alpha-2\), "
                        r"0 < alpha < 1\.", lines[p])
    assert lines[p + 1].strip() == "parameters: D_alpha > 0, 0 < alpha < 1"
    assert lines[f + 1].strip() == "parameters: D > 0"
    assert lines[at["tempered"] + 1].strip() == "parameters: D > 0, k > 0, 0 < gamma < 1, tau > 0, cutoff > 0"


def test_rest_markup_becomes_plain_text():
    from memdiff._text import plain_text as _plain

    assert _plain(r"Eq. ``mem_kernel``: :math:`K(t) = D\,[2\delta(t) - k\,e^{-k(1+\beta)t}]`.") == \
        "Eq. mem_kernel: K(t) = D [2 delta(t) - k exp(-k(1+beta)t)]."
    assert _plain(r":math:`\frac{a+b}{\Gamma(1+\alpha)}` via :func:`~memdiff.kernels.get`, *not* :class:`memdiff.Grid`") == \
        "(a+b)/Gamma(1+alpha) via get, not memdiff.Grid"
    assert _plain(r"Fick's law :math:`q = -D\,\partial_z c`, 0 < α < 1") == "Fick's law q = -D dc/dz, 0 < alpha < 1"


def test_info_on_what_is_not_a_memdiff_file_is_one_clear_line(tmp_path):
    good = memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(10), np.ones(10), t_final=0.1, dt=0.01).save(tmp_path / "ok.nc")
    (tmp_path / "notes.txt").write_text("hello\n")
    (tmp_path / "empty.nc").write_bytes(b"")
    (tmp_path / "cut.nc").write_bytes(good.read_bytes()[:300])
    (tmp_path / "folder").mkdir()
    cases = {
        "notes.txt": "'notes.txt' is not a readable memdiff file (not NetCDF: no NetCDF signature at its start)",
        "empty.nc": "'empty.nc' is not a readable memdiff file (it is empty)",
        "folder": "path: 'folder' is a directory, not a memdiff file",
        "missing.nc": "path: no file at 'missing.nc'",
    }
    for name, message in cases.items():
        r = run_here("info", name, cwd=tmp_path)
        assert one_error_line(r) == f"memdiff info: error: {message}"
    r = run_here("info", "cut.nc", cwd=tmp_path)
    assert re.fullmatch(r"memdiff info: error: 'cut.nc' is not a readable memdiff file \(damaged NetCDF: [^()]+\)",
                        one_error_line(r))


def _balanced(text):
    """Brackets close (either kind, for half-open intervals such as (0, 1]) and quotes pair up."""
    depth = 0
    for ch in text:
        depth += ch in "(["
        depth -= ch in ")]"
        if depth < 0:
            return False
    return depth == 0 and len(re.findall(r"(?<![A-Za-z])'|'(?![A-Za-z])", text)) % 2 == 0


def test_every_error_line_is_balanced(tmp_path):
    """Messages used to be cut at their first line, which could leave a parenthesis open."""
    (tmp_path / "notes.txt").write_text("line one\nline two (with a parenthesis\nclosed here)\n")
    battery = [
        ("info", "notes.txt"), ("info", "."), ("msd", "notes.txt"), ("solve", "--resume", "notes.txt"),
        ("solve", "--resume", "."), ("solve", "--kernel", "nope"), ("solve", "--ic", "x"), ("params", "--phi", "2"),
        ("params", "--delta0", "1"), ("params", "--R", "-1e-3"), ("solve", "--param", "D"), ("solve", "--checkpoint-every", "x"),
        (*SOLVE, "--param", "D=-1"), (*SOLVE[:-2], "--out", "notes.txt/x.nc"), (*SOLVE, "--scheme", "gl"),
        (*SOLVE, "--scheme", "l1"), (*SOLVE, "--grading", "2"), (*SOLVE, "--tol", "1e-8"), ("bogus",),
        ("fit", "notes.txt"), ("fit", "notes.txt", "--columns", "line one,x,y"), ("fit", "."), ("fit", "x.csv", "--models", "x"),
        ("fit", "x.csv", "--units", "m"), ("fit", "x.csv", "--seed", "-2"),
    ]
    for args in battery:
        r = run_here(*args, cwd=tmp_path)
        line = one_error_line(r)
        assert re.match(r"memdiff( \w+)?: error: ", line) and _balanced(line), line
    from memdiff._text import one_line

    assert one_line("a (b\n  c) d\n") == "a (b c) d"


def test_solve_says_which_scheme_ran(tmp_path):
    out = tmp_path / "p.nc"
    args = ("solve", "--kernel", "power_law", "--param", "D_alpha=1", "--param", "alpha=0.5", "--t-final", "1",
            "--n-cells", "10", "--out", str(out), "--no-progress")
    from memdiff.quadrature import SOE_ABOVE_STEPS

    r = run_here(*args, "--n-steps", str(SOE_ABOVE_STEPS + 1), "--n-saves", "3")
    assert r.returncode == 0, r.stderr
    assert re.fullmatch(rf"{re.escape(str(out))}: 3 saved times, {SOE_ABOVE_STEPS + 1} steps, scheme soe \(automatic choice\), "
                        r"[\d.]+ s\n", r.stdout)
    assert memdiff.load(out).scheme == "soe"
    assert "scheme soe" in run_here("info", str(out)).stdout
    r = run_here(*args, "--n-steps", "20", "--scheme", "l1")
    assert r.returncode == 0 and ", scheme l1, " in r.stdout


HEAVY = ("numba", "scipy", "xarray", "matplotlib")
_IMPORTS = """
import json, sys
import memdiff.cli
try:
    memdiff.cli.main(sys.argv[1:])
except SystemExit:
    pass
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))
"""


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["params"], ["kernels"], ["solve", "--help"],
                                  ["fit", "--help"]])
def test_light_commands_do_not_import_numba_scipy_xarray_matplotlib(argv):
    """Start-up: these answer without the numerical stack (2.3-3.4 s before; imports asserted, not seconds)."""
    r = subprocess.run([sys.executable, "-c", _IMPORTS.format(heavy=HEAVY), *argv], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.splitlines()[-1]) == []


def test_import_memdiff_is_lazy_and_complete():
    code = textwrap.dedent("""
        import json, sys
        import memdiff
        light = sorted(m for m in ("numpy",) + {heavy!r} if m in sys.modules)
        from memdiff.sweep import SolveSpec  # binds the submodule on the package: memdiff.sweep stays the function
        from memdiff import solve, Solution, kernels, TumblerParameters
        ok = [callable(memdiff.sweep), memdiff.solve is solve, set(memdiff.__all__) <= set(dir(memdiff)),
              all(getattr(memdiff, name) is not None for name in memdiff.__all__), memdiff.io.load is memdiff.load,
              memdiff.kernels is kernels, memdiff.Solution is Solution]
        try:
            memdiff.no_such_name
        except AttributeError as exc:
            ok.append(str(exc) == "module 'memdiff' has no attribute 'no_such_name'")
        print(json.dumps([light, ok]))
    """).format(heavy=HEAVY)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    light, ok = json.loads(r.stdout.splitlines()[-1])
    assert light == [] and all(ok) and len(ok) == 8, ok
