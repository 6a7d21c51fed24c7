"""Faults: a non-finite state, Ctrl-C, a full disk, an unwritable path. Nothing is lost:
the last good state is kept, checkpoints resume bit for bit, previous files stay intact."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import memdiff
from memdiff import _checkpoint, kernels

GRID = memdiff.Grid(40)
C0 = np.where(np.abs(GRID.z) < 0.25, 2.0, 0.0)
JEFF = kernels.Jeffreys(1.0, 20.0, 1 / 9)

@pytest.fixture
def default_sigint():
    """Python's own SIGINT handler for the test: a test runner's worker may ignore SIGINT or handle
    it itself, and the solver then leaves Ctrl-C alone (tested below)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_a_host_that_handles_sigint_keeps_it(monkeypatch):
    """When SIGINT is not Python's default (a notebook kernel, a runner ignoring it), solve does not
    take it over: no guard is installed and the handler is untouched."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        memdiff.solve(JEFF, GRID, C0, t_final=0.1, dt=1e-3)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def blow_up_after(t_bad):
    """A source that is zero, then the largest float from t_bad on: finite itself, but the state
    it drives overflows to inf in that step."""
    return lambda t, z: np.where(t >= t_bad, np.finfo(float).max, 0.0) + 0.0 * z


@pytest.mark.parametrize("kernel, scheme", [(JEFF, None), (JEFF, "product"), (kernels.PowerLaw(1.0, 0.5), "l1"),
                                            (kernels.PowerLaw(1.0, 0.5), "gl")])
def test_non_finite_state_names_step_and_keeps_the_last_good_state(kernel, scheme):
    saves = np.linspace(0.0, 1.0, 11)
    with pytest.raises(memdiff.NonFiniteStateError, match=r"non-finite at step \d+ \(t = ") as info:
        memdiff.solve(kernel, GRID, C0, t_final=1.0, dt=0.01, scheme=scheme, source=blow_up_after(0.555),
                      save_at=saves)
    err = info.value
    good = err.last_good
    assert isinstance(good, memdiff.Solution)
    assert np.all(np.isfinite(good.c))
    # the last row is the state after step (step - 1), and the earlier rows are the saves before
    assert good.t[-1] == pytest.approx(err.t - 0.01, abs=1e-12)
    assert good.t[:-1] == pytest.approx(saves[saves < good.t[-1] - 1e-12])
    # before the source switches on, the replayed rows are those of the same run without it (the same
    # steps: the start-up sub-steps depend on the number of steps, so compare within one discretisation)
    early = good.t < 0.555 - 0.01
    ref = memdiff.solve(kernel, GRID, C0, t_final=1.0, dt=0.01, scheme=scheme, save_at=good.t[early])
    np.testing.assert_array_equal(good.c[early], ref.c)
    assert early.sum() >= 5


def test_non_finite_in_the_first_step_keeps_the_initial_state():
    with pytest.raises(memdiff.NonFiniteStateError) as info:
        memdiff.solve(JEFF, GRID, C0, t_final=1.0, dt=0.1, source=blow_up_after(0.0))
    assert info.value.step == 1
    np.testing.assert_array_equal(info.value.last_good.c[-1], C0)
    assert info.value.last_good.t[-1] == 0.0


def _interrupt_when(predicate):
    """A source that sends this process SIGINT once ``predicate(t)`` holds (a deterministic Ctrl-C)."""
    sent = []

    def source(t, z):
        if not sent and predicate(float(np.max(t))):
            sent.append(True)
            os.kill(os.getpid(), signal.SIGINT)
        return 0.0 * t * z

    return source


@pytest.mark.usefixtures("default_sigint")
def test_ctrl_c_stops_cleanly_with_the_partial_solution():
    with pytest.raises(memdiff.SolveInterrupted) as info:
        memdiff.solve(JEFF, GRID, C0, t_final=1.0, dt=1e-3, source=_interrupt_when(lambda t: t > 0.3),
                      save_at=np.linspace(0, 1, 6))
    stop = info.value
    assert isinstance(stop, KeyboardInterrupt) and stop.checkpoint is None
    part = stop.partial
    assert part.t[-1] == pytest.approx(stop.t) and 0.3 < stop.t < 0.5
    ref = memdiff.solve(JEFF, GRID, C0, t_final=1.0, dt=1e-3, save_at=[stop.t])
    np.testing.assert_array_equal(part.c[-1], ref.c[-1])
    # the handler is restored: a later Ctrl-C is an ordinary KeyboardInterrupt again
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.usefixtures("default_sigint")
def test_ctrl_c_writes_a_final_checkpoint_that_resumes_bit_for_bit(tmp_path, monkeypatch):
    path = tmp_path / "run.ckpt"
    original = _checkpoint.Writer.maybe_write

    def maybe_write(self, n, snapshots, wall):
        if n >= 300 and not getattr(self, "_sent", False):
            self._sent = True
            os.kill(os.getpid(), signal.SIGINT)
        return original(self, n, snapshots, wall)

    monkeypatch.setattr(_checkpoint.Writer, "maybe_write", maybe_write)
    with pytest.raises(memdiff.SolveInterrupted) as info:
        memdiff.solve(JEFF, GRID, C0, t_final=1.0, dt=1e-3, checkpoint=path, checkpoint_every=10_000)
    assert info.value.checkpoint == path and path.is_file()
    monkeypatch.setattr(_checkpoint.Writer, "maybe_write", original)
    resumed = memdiff.resume(path)
    straight = memdiff.solve(JEFF, GRID, C0, t_final=1.0, dt=1e-3)
    np.testing.assert_array_equal(resumed.c, straight.c)
    np.testing.assert_array_equal(resumed.t, straight.t)


def test_cli_ctrl_c_writes_a_checkpoint_and_resumes(tmp_path):
    """memdiff solve under a real SIGINT from outside: exit 130, one line naming the checkpoint and
    how to resume; the resumed run equals an uninterrupted one bit for bit."""
    ckpt, out, ref = tmp_path / "c.ckpt", tmp_path / "a.nc", tmp_path / "b.nc"
    cmd = [sys.executable, "-m", "memdiff", "solve", "--kernel", "jeffreys", "--param", "D=1", "--param", "k=20",
           "--param", "beta=0.111", "--n-cells", "100", "--t-final", "1", "--dt", "1e-6", "--n-saves", "5"]
    # a test runner's worker may ignore SIGINT, and children inherit that: give the child the default
    p = subprocess.Popen([*cmd, "--out", str(out), "--checkpoint", str(ckpt), "--checkpoint-every", "0.2"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while not ckpt.exists() and p.poll() is None and time.time() < deadline:
        time.sleep(0.02)  # the first checkpoint (0.2 s of stepping) shows the solve is running
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted at step" in lines[0] and f"--resume {ckpt}" in lines[0]
    assert ckpt.is_file() and not out.exists()
    r = subprocess.run([sys.executable, "-m", "memdiff", "solve", "--resume", str(ckpt), "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([*cmd, "--out", str(ref)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(memdiff.load(out).c, memdiff.load(ref).c)


# --- files -----------------------------------------------------------------------------

def _full_disk(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_save_on_a_full_disk_keeps_the_previous_file(tmp_path, monkeypatch):
    sol = memdiff.solve(JEFF, GRID, C0, t_final=0.1, dt=0.01)
    path = tmp_path / "run.nc"
    sol.save(path)
    before = path.read_bytes()
    other = memdiff.solve(JEFF, GRID, 2 * C0, t_final=0.1, dt=0.01)
    for target in ("os.replace", "memdiff._netcdf.write_netcdf3"):
        with monkeypatch.context() as m:
            m.setattr(target, _full_disk)
            with pytest.raises(OSError, match=r"could not write .*run\.nc.*No space left.*previous file"):
                other.save(path)
        assert path.read_bytes() == before
        assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]  # no temporary left behind
    np.testing.assert_array_equal(memdiff.load(path).c, sol.c)


def test_checkpoint_on_a_full_disk_keeps_the_previous_checkpoint(tmp_path, monkeypatch):
    path = tmp_path / "run.ckpt"
    memdiff.solve(JEFF, GRID, C0, t_final=0.1, dt=0.001, checkpoint=path, checkpoint_every=40)
    before = path.read_bytes()
    monkeypatch.setattr("numpy.savez", _full_disk)
    with pytest.raises(OSError, match=r"checkpoint: could not write .*No space left.*previous checkpoint"):
        memdiff.solve(JEFF, GRID, C0, t_final=0.1, dt=0.001, checkpoint=path, checkpoint_every=40)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.ckpt"]


def test_unwritable_places_fail_clearly(tmp_path, monkeypatch):
    sol = memdiff.solve(JEFF, GRID, C0, t_final=0.1, dt=0.01)
    with pytest.raises(ValueError, match="folder .* does not exist"):
        sol.save(tmp_path / "missing" / "x.nc")
    with pytest.raises(ValueError, match="path must be a file name, got the directory"):
        sol.save(tmp_path)
    with pytest.raises(ValueError, match="checkpoint: the folder .* does not exist"):
        memdiff.solve(JEFF, GRID, C0, t_final=0.1, dt=0.01, checkpoint=tmp_path / "missing" / "c")

    def denied(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr("tempfile.mkstemp", denied)
    with pytest.raises(OSError, match="could not write .*Permission denied"):
        sol.save(tmp_path / "x.nc")
    r = subprocess.run([sys.executable, "-m", "memdiff", "solve", "--kernel", "fickian", "--param", "D=1",
                        "--n-cells", "10", "--t-final", "0.1", "--dt", "0.01", "--out", "/proc/x.nc"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert Path("/proc/x.nc").exists() is False
