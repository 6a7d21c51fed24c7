"""Checkpoint and resume: killed for real, resumed, and equal to an uninterrupted run bit for bit."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import memdiff
from memdiff import kernels

CASES = {
    "jeffreys-exponential": ("kernels.Jeffreys(1.0, 200.0, 1/9)", "None", 400, 200_000, 10_000),
    "power_law-soe": ("kernels.PowerLaw(1.0, 0.6)", "'soe'", 200, 100_000, 5_000),
    "power_law-l1-direct": ("kernels.PowerLaw(1.0, 0.6)", "'l1'", 40, 8_000, 500),
}


def _script(kernel, scheme, n_cells, n_steps, every, path):
    return textwrap.dedent(f"""
        import numpy as np, memdiff
        from memdiff import kernels
        grid = memdiff.Grid({n_cells})
        c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
        memdiff.solve({kernel}, grid, c0, t_final=1.0, dt=1.0 / {n_steps}, scheme={scheme},
                      save_at=np.linspace(0, 1, 11), checkpoint={str(path)!r}, checkpoint_every={every})
        print("finished")
    """)


@pytest.mark.parametrize("case", list(CASES))
def test_kill_and_resume_is_bit_identical(case, tmp_path):
    kernel, scheme, n_cells, n_steps, every = CASES[case]
    ckpt = tmp_path / "run.ckpt"
    proc = subprocess.Popen([sys.executable, "-c", _script(kernel, scheme, n_cells, n_steps, every, ckpt)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while not ckpt.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline
        time.sleep(0.05)
    time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate()  # reap it and close the pipes
    assert proc.returncode == -signal.SIGKILL
    n_done = int(np.load(ckpt)["n"])
    assert 0 < n_done < n_steps
    resumed = memdiff.resume(ckpt)
    grid = memdiff.Grid(n_cells)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    ref = memdiff.solve(eval(kernel), grid, c0, t_final=1.0, dt=1.0 / n_steps, scheme=eval(scheme), save_at=np.linspace(0, 1, 11))
    assert np.array_equal(resumed.c, ref.c) and np.array_equal(resumed.t, ref.t)
    assert resumed.scheme == ref.scheme and resumed.n_steps == ref.n_steps


def test_checkpoint_arguments_and_bad_files(tmp_path):
    grid = memdiff.Grid(10)
    k = kernels.Fickian(1.0)
    with pytest.raises(ValueError, match="^checkpoint_every must be an integer >= 1"):
        memdiff.solve(k, grid, np.ones(10), t_final=1.0, dt=0.1, checkpoint=tmp_path / "a", checkpoint_every=0)
    with pytest.raises(TypeError, match="^checkpoint_every must be an int"):
        memdiff.solve(k, grid, np.ones(10), t_final=1.0, dt=0.1, checkpoint=tmp_path / "a", checkpoint_every="often")
    with pytest.raises(ValueError, match="^checkpoint: a run with a source cannot be checkpointed"):
        memdiff.solve(k, grid, np.ones(10), t_final=1.0, dt=0.1, checkpoint=tmp_path / "a", source=lambda t, z: 0 * z)
    with pytest.raises(ValueError, match="^checkpoint: the folder"):
        memdiff.solve(k, grid, np.ones(10), t_final=1.0, dt=0.1, checkpoint=tmp_path / "no" / "a", checkpoint_every=2)
    good = tmp_path / "good.ckpt"
    memdiff.solve(k, grid, np.ones(10), t_final=1.0, dt=0.01, checkpoint=good, checkpoint_every=30)
    cut = tmp_path / "cut.ckpt"
    cut.write_bytes(good.read_bytes()[:200])
    with pytest.raises(ValueError, match="is not a readable memdiff checkpoint"):
        memdiff.resume(cut)
    with pytest.raises(ValueError, match="^checkpoint: no file at"):
        memdiff.resume(tmp_path / "missing.ckpt")
    # resuming a finished run's last checkpoint completes it identically
    done = memdiff.resume(good)
    ref = memdiff.solve(k, grid, np.ones(10), t_final=1.0, dt=0.01)
    assert np.array_equal(done.c, ref.c)
