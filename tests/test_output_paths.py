"""Every output of a run is checked before its first step (issue 17, item 5): a folder that
cannot take the file, a directory given as a file, or a checkpoint that is the output itself is
refused in one line, and the solver never starts."""

from __future__ import annotations

import os

import numpy as np
import pytest

import memdiff
from memdiff import cli, kernels, solver

NEW_RUN = ["solve", "--kernel", "fickian", "--param", "D=1", "--t-final", "0.01", "--dt", "0.001", "--n-cells", "20"]


def _unwritable_folders(tmp_path):
    """Folders no file can be created in, for whoever runs the tests: a kernel file system
    (refuses even root) and, for an ordinary user, a folder without write permission."""
    folders = [d for d in ("/proc", "/sys") if os.path.isdir(d)]
    if os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o555)
        folders.append(str(locked))
    return folders


@pytest.fixture
def no_solve(monkeypatch):
    """The solver, replaced by one that fails the test if the command reaches it."""

    def reached(*args, **kwargs):
        raise AssertionError("the solver started although an output cannot be written")

    monkeypatch.setattr(solver, "solve", reached)
    monkeypatch.setattr(solver, "resume", reached)


def _error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err.strip()


def test_an_out_folder_that_takes_no_file_is_refused_before_the_solve(tmp_path, capsys, no_solve):
    folders = _unwritable_folders(tmp_path)
    assert folders, "no unwritable folder on this machine to try"
    for folder in folders:
        out = os.path.join(folder, "run.nc")
        assert cli.main([*NEW_RUN, "--out", out]) == 2
        err = _error(capsys)
        assert err.startswith(f"memdiff solve: error: --out: cannot write a file in the folder {folder!r}"), err


def test_an_unwritable_checkpoint_is_refused_before_the_first_step(tmp_path, capsys, no_solve):
    for folder in _unwritable_folders(tmp_path):
        ckpt = os.path.join(folder, "run.ckpt")
        assert cli.main([*NEW_RUN, "--out", str(tmp_path / "run.nc"), "--checkpoint", ckpt]) == 2
        assert _error(capsys).startswith(f"memdiff solve: error: --checkpoint: cannot write a file in the folder {folder!r}")


@pytest.mark.parametrize("option", ["--out", "--checkpoint"])
def test_a_directory_is_not_a_file_name(tmp_path, capsys, no_solve, monkeypatch, option):
    monkeypatch.chdir(tmp_path)
    args = {"--out": "run.nc", "--checkpoint": "run.ckpt", option: "."}
    assert cli.main([*NEW_RUN, "--out", args["--out"], "--checkpoint", args["--checkpoint"]]) == 2
    assert _error(capsys) == f"memdiff solve: error: {option}: '.' is a directory; give a file name"
    assert os.listdir(tmp_path) == []


def test_the_checkpoint_cannot_be_the_output(tmp_path, capsys, no_solve, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    assert cli.main([*NEW_RUN, "--out", "run.nc", "--checkpoint", "sub/../run.nc"]) == 2
    assert _error(capsys) == ("memdiff solve: error: --checkpoint and --out name the same file 'run.nc'; the checkpoint "
                              "needs its own")


def test_resume_checks_its_outputs_before_continuing(tmp_path, capsys, monkeypatch):
    ckpt = tmp_path / "run.ckpt"
    memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(10), np.ones(10), t_final=1.0, dt=0.01, checkpoint=ckpt,
                  checkpoint_every=30)
    before = ckpt.read_bytes()
    monkeypatch.setattr(solver, "resume", lambda *a, **k: pytest.fail("resume started with an unwritable --out"))
    folder = _unwritable_folders(tmp_path)[0]
    assert cli.main(["solve", "--resume", str(ckpt), "--out", os.path.join(folder, "run.nc")]) == 2
    assert _error(capsys).startswith("memdiff solve: error: --out: cannot write a file in the folder")
    assert ckpt.read_bytes() == before


def test_the_write_test_leaves_nothing_behind(tmp_path, capsys):
    out = tmp_path / "run.nc"
    assert cli.main([*NEW_RUN, "--out", str(out), "--checkpoint", str(tmp_path / "run.ckpt")]) == 0
    assert os.listdir(tmp_path) == ["run.nc"]  # no probe left; the run ended before its first checkpoint
    assert memdiff.io.load(out).mass()[-1] == pytest.approx(1.0, rel=1e-12)


def test_the_api_checks_a_checkpoint_before_the_first_step(tmp_path, monkeypatch):
    """solve(checkpoint=...) refuses a directory or a folder that takes no file before stepping,
    not at its first write (a minute into the run by default)."""
    from memdiff import integrator

    monkeypatch.setattr(integrator, "run", lambda *a, **k: pytest.fail("the run started with an unwritable checkpoint"))
    run = dict(t_final=1.0, dt=0.01)
    for bad, message in [(tmp_path, f"checkpoint: {str(tmp_path)!r} is a directory; give a file name"),
                         *((os.path.join(d, "run.ckpt"), f"checkpoint: cannot write a file in the folder {d!r}")
                           for d in _unwritable_folders(tmp_path))]:
        with pytest.raises(ValueError) as info:
            memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(10), np.ones(10), checkpoint=bad, **run)
        assert str(info.value).startswith(message), info.value
