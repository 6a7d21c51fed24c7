"""Checkpoint and resume: killed for real, resumed, and equal to an uninterrupted run bit for bit."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import memdiff
from memdiff import _checkpoint, kernels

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


def test_a_destination_records_extra_entries_and_resume_keeps_them(tmp_path):
    """``memdiff solve`` records its --out in the checkpoint through a Destination; a resumed run's
    checkpoints keep the entry, unless the resume gives a Destination of its own."""
    from memdiff._checkpoint import Destination, read_config

    grid, k = memdiff.Grid(10), kernels.Fickian(1.0)
    ckpt, out = tmp_path / "a.ckpt", tmp_path / "run.nc"
    memdiff.solve(k, grid, np.ones(10), t_final=1.0, dt=0.01, checkpoint=Destination(ckpt, out=out), checkpoint_every=30)
    config = read_config(ckpt)
    assert config["out"] == str(out) and config["kernel"] == "fickian"
    again = tmp_path / "b.ckpt"
    memdiff.resume(ckpt, checkpoint=again, checkpoint_every=5)  # a plain path: no extra entries
    assert "out" not in read_config(again)
    memdiff.resume(ckpt, checkpoint_every=40)  # its own file: keeps "out"
    assert read_config(ckpt)["out"] == str(out)
    moved = tmp_path / "moved.nc"
    memdiff.resume(ckpt, checkpoint=Destination(again, out=moved), checkpoint_every=5)
    assert read_config(again)["out"] == str(moved)
    plain = tmp_path / "plain.ckpt"
    memdiff.solve(k, grid, np.ones(10), t_final=1.0, dt=0.01, checkpoint=plain, checkpoint_every=30)
    assert "out" not in read_config(plain)
    with pytest.raises(TypeError, match=r"^checkpoint: unknown extra entries colour; known: out$"):
        Destination(ckpt, colour="red")


def test_foreign_checkpoint_files_give_one_clear_line(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    (tmp_path / "empty.ckpt").write_bytes(b"")
    np.save(tmp_path / "one.npy", np.arange(3))
    np.savez(tmp_path / "other.npz", x=np.arange(3))
    (tmp_path / "folder").mkdir()
    cases = {
        "notes.txt": r"^'.*notes.txt' is not a readable memdiff checkpoint \(not a complete archive of arrays: truncated, "
                     r"or another kind of file\)$",
        "empty.ckpt": r"^'.*empty.ckpt' is not a readable memdiff checkpoint \(not a complete archive",
        "one.npy": r"^'.*one.npy' is not a readable memdiff checkpoint \(not a complete archive",
        "other.npz": r"^'.*other.npz' is not a readable memdiff checkpoint \(no config entry\)$",
        "folder": r"^checkpoint: '.*folder' is a directory, not a checkpoint file$",
    }
    for name, pattern in cases.items():
        with pytest.raises(ValueError, match=pattern):
            memdiff.resume(tmp_path / name)


# --- a checkpoint is input: crafted files are refused before compiled code sees them ------------

_RESUME_CHILD = """
import json, sys
import memdiff
try:
    sol = memdiff.resume(sys.argv[1], checkpoint=sys.argv[1] + ".again")
    print(json.dumps(["ok", sol.c.shape[0]]))
except Exception as exc:
    print(json.dumps([type(exc).__name__, str(exc)]))
"""


def _small_checkpoint(path, scheme, *, graded=False):
    """A real checkpoint at step 5 of 10 on 8 cells (power law for gl/l1/soe, Jeffreys otherwise)."""
    grid = memdiff.Grid(8)
    c0 = np.where(np.abs(grid.z) < 0.3, 1.0, 0.0)
    kern = kernels.PowerLaw(1.0, 0.5) if scheme in ("gl", "l1", "soe") else kernels.Jeffreys(1.0, 20.0, 0.2)
    steps = dict(time_grid=memdiff.TimeGrid.graded(0.1, 10, 2.0)) if graded else dict(t_final=0.1, dt=0.01)
    memdiff.solve(kern, grid, c0, scheme=scheme, save_at=[0.0, 0.03, 0.07, 0.1], checkpoint=path, checkpoint_every=5,
                  **steps)
    return path


def _with(path, out, **fields):
    """The checkpoint at ``path`` with ``fields`` replaced, written to ``out``."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(fields)
    with open(out, "wb") as f:  # a file object: np.savez would add ".npz" to a name
        np.savez(f, **arrays)
    return out


@pytest.mark.parametrize("scheme, graded, n", [("gl", False, -10**9), ("gl", False, -22), ("l1", True, -10**4),
                                               ("product", False, -22), ("exponential", False, 11)])
def test_a_crafted_step_counter_is_refused_without_a_crash(tmp_path, scheme, graded, n):
    """Issue 13: a step counter of -1e9 made resume die by SIGSEGV, and -22 … -1e4 in a direct-history
    checkpoint made the compiled loop write before the start of its array. Run in a child: a crash
    there is a failed test here, not a dead test runner."""
    bad = _with(_small_checkpoint(tmp_path / "run.ckpt", scheme, graded=graded), tmp_path / "bad.ckpt", n=np.array(n))
    r = subprocess.run([sys.executable, "-c", _RESUME_CHILD, str(bad)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"the child died with return code {r.returncode} (signal {-r.returncode})"
    kind, message = json.loads(r.stdout.strip().splitlines()[-1])
    assert kind == "ValueError", message
    assert message == f"{str(bad)!r}: checkpoint field 'n': must be an integer in [0, n_steps = 10], got {n}"


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """Real checkpoints at step 5 of 10 on 8 cells, by scheme (``l1g``: l1 on a graded grid)."""
    folder = tmp_path_factory.mktemp("checkpoints")
    out = {s: _small_checkpoint(folder / f"{s}.ckpt", s) for s in ("exponential", "gl", "soe", "product")}
    out["l1g"] = _small_checkpoint(folder / "l1g.ckpt", "l1", graded=True)
    return out


def _members(path):
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def _write(out, members, compression=None):
    """An archive of ``members`` (name -> array, or raw .npy bytes) as np.savez lays it out."""
    import io
    import zipfile

    with zipfile.ZipFile(out, "w", compression or zipfile.ZIP_STORED) as zf:
        for name, value in members:
            if not isinstance(value, bytes):
                buf = io.BytesIO()
                np.save(buf, value, allow_pickle=True)  # an object array is pickled, as np.savez would
                value = buf.getvalue()
            zf.writestr(f"{name}.npy", value)
    return out


def _refused(path, pattern):
    """``resume(path)`` raises a one-line ValueError that names the file and matches ``pattern``."""
    with pytest.raises(ValueError) as info:
        memdiff.resume(path, checkpoint=str(path) + ".next")
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{str(path)!r}"), message
    assert re.search(pattern, message), message
    return message


def _changed(saved, tmp_path, scheme, entries=None, drop=(), **fields):
    """``saved[scheme]`` with config ``entries`` and array ``fields`` replaced and fields ``drop`` left out."""
    arrays = _members(saved[scheme])
    if entries is not None:
        arrays["config"] = np.array(json.dumps({**json.loads(str(arrays["config"])), **entries}))
    arrays.update(fields)
    return _write(tmp_path / "bad.ckpt", [(k, v) for k, v in arrays.items() if k not in drop])


_T = np.linspace(0.0, 0.1, 11)
ARRAY_CASES = [  # (scheme, changed fields, what the message says)
    ("gl", dict(n=np.array(11)), r"'n': must be an integer in \[0, n_steps = 10\], got 11$"),
    ("gl", dict(n=np.array(5.0)), r"'n': must be an array of int64, got dtype float64$"),
    ("gl", dict(n=np.array([5])), r"'n': must be an array of 0 dimension\(s\), got shape \(1,\)$"),
    ("exponential", dict(t=np.r_[_T[:3], np.nan, _T[4:]]), r"'t': must be finite, got nan at flat index 3$"),
    ("exponential", dict(t=_T + 0.001), r"'t': must be step times starting at 0, got 0.001$"),
    ("exponential", dict(t=np.r_[_T[:3], _T[2], _T[4:]]), r"'t': must be strictly increasing, got 0.02 then 0.02 at index 2$"),
    ("exponential", dict(t=_T[:1]), r"'t': must be 2 to 1000000001 step times in one dimension, got shape \(1,\)$"),
    ("gl", dict(t=0.1 * np.linspace(0, 1, 11) ** 2), r"'t': must be uniform step times for scheme 'gl', got non-uniform steps$"),
    ("gl", dict(t=np.r_[_T, 0.11]), r"'state_G': must be of shape \(12, 7\), got shape \(11, 7\)$"),
    ("l1g", dict(t=_T), r"'state_g_prev': must be absent: not a field of a 'l1' checkpoint on this time grid"),
    ("gl", dict(saves=np.zeros(0, dtype=np.int64)), r"'saves': must be at least one step to save, got none$"),
    ("gl", dict(saves=np.array([0, 3, 7, 11])), r"'saves': must be step indices in \[0, n_steps = 10\], got 11$"),
    ("gl", dict(saves=np.array([-1, 3, 7, 10])), r"'saves': must be step indices in \[0, n_steps = 10\], got -1$"),
    ("gl", dict(saves=np.array([0, 7, 3, 10])), r"'saves': must be strictly increasing, got 7 then 3 at index 1$"),
    ("gl", dict(saves=np.array([0.0, 3, 7, 10])), r"'saves': must be an array of int64, got dtype float64$"),
    ("gl", dict(saves=np.array([0, 1, 2, 3, 7, 10])), r"'snapshots': must be of shape \(number of saves <= n, n_cells\) = "
                                                    r"\(4, 8\), got shape \(2, 8\)$"),
    ("gl", dict(snapshots=np.full((2, 8), np.inf)), r"'snapshots': must be finite, got inf at flat index 0$"),
    ("gl", dict(wall=np.array(-1.0)), r"'wall': must be a finite number >= 0, got -1.0$"),
    ("gl", dict(wall=np.array(np.nan)), r"'wall': must be a finite number >= 0, got nan$"),
    ("gl", dict(state_c=np.ones(9)), r"'config.n_cells': must be the length of state_c, 9, got 8$"),
    ("gl", dict(state_c=np.ones((8, 1))), r"'state_c': must be an array of 1 dimension\(s\), got shape \(8, 1\)$"),
    ("gl", dict(state_c=np.r_[np.ones(7), np.nan]), r"'state_c': must be finite, got nan at flat index 7$"),
    ("gl", dict(state_c=np.ones(8, dtype=complex)), r"'state_c': must be an array of float64, got dtype complex128$"),
    ("gl", dict(state_G=np.zeros((10, 7))), r"'state_G': must be of shape \(11, 7\), got shape \(10, 7\)$"),
    ("gl", dict(state_delta=np.zeros(7)), r"'state_delta': must be of shape \(8,\), got shape \(7,\)$"),
    ("product", dict(state_G=np.zeros((11, 8))), r"'state_G': must be of shape \(11, 7\), got shape \(11, 8\)$"),
    ("exponential", dict(state_H=np.zeros((2, 7))), r"'state_H': must be of shape \(1, 7\), got shape \(2, 7\)$"),
    ("exponential", dict(state_g_prev=np.zeros(8)), r"'state_g_prev': must be of shape \(7,\), got shape \(8,\)$"),
    ("l1g", dict(state_Fh=np.zeros((10, 7))), r"'state_Fh': must be of shape \(11, 7\), got shape \(10, 7\)$"),
    ("soe", dict(state_U=np.zeros((3, 7))), r"'state_U': must be of shape \(\d+, 7\), got shape \(3, 7\)$"),
    ("soe", dict(state_U=np.zeros((17, 7), dtype=np.float32)), r"'state_U': must be an array of float64, got dtype float32$"),
    ("gl", dict(state_G=np.zeros((11, 7), dtype=object)), r"'state_G': must be an array of numbers or text, got an array of "
                                                         r"Python objects \(dtype object\)$"),
    ("gl", dict(junk=np.arange(3.0)), r"'junk': must be absent: not a field of a 'gl' checkpoint on this time grid"),
    ("gl", dict(config=np.array(3.0)), r"'config': must be text \(a numpy str array\), got dtype float64$"),
    ("gl", dict(config=np.array("{")), r"'config': must be a JSON table of the run's configuration, got '\{'$"),
]


@pytest.mark.parametrize("scheme, fields, pattern", ARRAY_CASES, ids=[f"{s}-{','.join(f)}-{i}" for i, (s, f, _) in
                                                                       enumerate(ARRAY_CASES)])
def test_checkpoint_arrays_are_checked_against_the_run(saved, tmp_path, scheme, fields, pattern):
    """Counters, step times, save indices, snapshots and every state array of every scheme, each
    against the shapes the validated grid, time grid, kernel and scheme imply."""
    message = _refused(_changed(saved, tmp_path, scheme, **fields), pattern)
    assert "checkpoint field '" in message


@pytest.mark.parametrize("name", ["n", "t", "saves", "snapshots", "wall", "state_c", "state_G", "state_delta", "config"])
def test_every_checkpoint_field_must_be_present(saved, tmp_path, name):
    pattern = "no config entry" if name == "config" else rf"checkpoint field '{name}': must be present, got no such field$"
    _refused(_changed(saved, tmp_path, "gl", drop=(name,)), pattern)


CONFIG_CASES = [  # (scheme, config entries changed, what the message says)
    ("gl", dict(colour="red"), r"'config.colour': must be absent: not a memdiff-checkpoint-1 entry"),
    ("gl", dict(format="memdiff-checkpoint-2"), r"is not a memdiff checkpoint \(no 'memdiff-checkpoint-1' format entry\)$"),
    ("gl", dict(kernel="nope"), r"'config.kernel': must be a registered kernel \(" + re.escape(", ".join(kernels.available()))
     + r"\), got 'nope'$"),
    ("gl", dict(kernel=3), r"'config.kernel': must be a non-empty string, got 3$"),
    ("gl", dict(kernel="jeffreys"), r"'config.kernel_params': must be parameters that kernel 'jeffreys' accepts, got .*missing"),
    ("gl", dict(kernel_params=[1.0]), r"'config.kernel_params': must be a table of names and finite numbers, got \[1.0\]$"),
    ("gl", dict(kernel_params={"D_alpha": float("nan"), "alpha": 0.5}), r"'config.kernel_params': must be a table of names "
                                                                         r"and finite numbers, got 'D_alpha': nan$"),
    ("gl", dict(kernel_params={"D_alpha": 1.0, "alpha": 1.5}), r"'config.kernel_params': must be parameters that kernel "
                                                              r"'power_law' accepts, got .* \(alpha must be a finite number in"),
    ("gl", dict(kernel_params={"D_alpha": 1.0}), r"accepts, got \{'D_alpha': 1.0\} \(kernel 'power_law' needs parameters "
                                                 r"D_alpha, alpha; missing: alpha\)$"),
    ("gl", dict(scheme="nope"), r"'config.scheme': must be one of 'exponential', 'gl', 'l1', 'product', 'soe', 'time_change', got 'nope'$"),
    ("exponential", dict(scheme="gl"), r"'config.scheme': must be a scheme for kernel 'jeffreys' \(exponential, product\), "
                                       r"got 'gl'$"),
    ("gl", dict(tol=1e-8), r"'config.tol': must be null for scheme 'gl' \(it takes no tolerance; soe does\), got 1e-08$"),
    ("soe", dict(tol=1e-15), r"'config.tol': must be a finite number >= 1e-14 and < 1, got 1e-15$"),
    ("soe", dict(tol=1.0), r"'config.tol': must be a finite number >= 1e-14 and < 1, got 1.0$"),
    ("gl", dict(n_cells=1), r"'config.n_cells': must be an integer >= 2, got 1$"),
    ("gl", dict(n_cells=8.0), r"'config.n_cells': must be an integer >= 2, got 8.0$"),
    ("gl", dict(n_cells=10**18), r"'config.n_cells': must be the length of state_c, 8, got 1000000000000000000$"),
    ("gl", dict(L=0.0), r"'config.L': must be a finite number > 0, got 0.0$"),
    ("gl", dict(L=1e-320), r"'config.L': must be a number whose cells .* have a width with a normal float square, got 1e-320$"),
    ("gl", dict(L=float("inf")), r"'config.L': must be a finite number > 0, got inf$"),
    ("gl", dict(L=10**400), r"'config.L': must be a finite number > 0, got 1000000000\d+\.\.\.$"),
    ("gl", dict(kernel_params={"D_alpha": 10**400, "alpha": 0.5}), r"'config.kernel_params': must be a table of names and "
                                                                  r"finite numbers, got 'D_alpha': 10000\d+\.\.\.$"),
    ("gl", dict(grading=0.5), r"'config.grading': must be a finite number >= 1, got 0.5$"),
    ("gl", dict(every_steps=0), r"'config.every_steps': must be an integer >= 1, got 0$"),
    ("gl", dict(every_steps=True), r"'config.every_steps': must be an integer >= 1, got True$"),
    ("gl", dict(every_steps=None), r"'config.every_steps': must be an integer >= 1 when config.every_seconds is null, got None$"),
    ("gl", dict(every_seconds=1.0), r"'config.every_seconds': must be null when config.every_steps is set \(5\), got 1.0$"),
    ("gl", dict(every_steps=None, every_seconds=-1.0), r"'config.every_seconds': must be a finite number > 0, got -1.0$"),
    ("gl", dict(out=""), r"'config.out': must be a non-empty string, got ''$"),
    ("gl", dict(out="a\x00b"), r"'config.out': must be a non-empty string, got 'a\\x00b'$"),
]


@pytest.mark.parametrize("scheme, config, pattern", CONFIG_CASES, ids=[f"{s}-{','.join(c)}-{i}" for i, (s, c, _) in
                                                                       enumerate(CONFIG_CASES)])
def test_checkpoint_config_entries_are_checked(saved, tmp_path, scheme, config, pattern):
    """Every config entry: kernel registered with parameters it accepts, the scheme supported for it,
    tolerance, grid, grading, interval and the destination's entries in range. ``read_config`` (what
    ``memdiff solve --resume`` reads first) checks them too."""
    path = _changed(saved, tmp_path, scheme, entries=config)
    _refused(path, pattern)
    with pytest.raises(ValueError, match=pattern):
        _checkpoint.read_config(path)


def test_checkpoint_config_entries_must_be_present(saved, tmp_path):
    for key in _checkpoint.CONFIG_ENTRIES[1:]:
        arrays = _members(saved["gl"])
        cfg = json.loads(str(arrays["config"]))
        del cfg[key]
        arrays["config"] = np.array(json.dumps(cfg))
        _refused(_write(tmp_path / "bad.ckpt", arrays.items()), rf"'config.{key}': must be present, got no such entry$")


def test_checkpoint_members_are_read_header_first(saved, tmp_path):
    """A header cannot make the reader allocate more than the file holds (absurd shapes are refused
    before a byte of data is read); compressed, pickled, duplicate members are refused; the reader
    never unpickles (np.load with allow_pickle=False)."""
    import zipfile

    arrays = _members(saved["gl"])
    header = repr({"descr": "<f8", "fortran_order": False, "shape": (10**12, 7)})
    header += " " * (-(len(header) + 11) % 64) + "\n"
    absurd = b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + np.zeros(7).tobytes()
    members = [(k, absurd if k == "state_G" else v) for k, v in arrays.items()]
    _refused(_write(tmp_path / "a.ckpt", members), r"'state_G': must be as long as its header declares "
                                                   r"\(56000000000000 bytes of data for shape \(1000000000000, 7\)\), got 56 bytes$")
    _refused(_write(tmp_path / "b.ckpt", arrays.items(), zipfile.ZIP_DEFLATED),
             r"'\w+': must be stored uncompressed, as np.savez writes it, got a compressed member$")
    with pytest.warns(UserWarning, match="Duplicate name"):
        dup = _write(tmp_path / "c.ckpt", [*arrays.items(), ("n", np.array(0))])
    _refused(dup, r"'n': must be present once, got two members of that name$")
    header = repr({"descr": "<i8", "fortran_order": False, "shape": (-4,)})
    header += " " * (-(len(header) + 11) % 64) + "\n"
    negative = b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode()
    members = [(k, negative if k == "saves" else v) for k, v in arrays.items()]
    _refused(_write(tmp_path / "e.ckpt", members), r"'saves': must be an array of non-negative dimensions, got shape \(-4,\)$")
    many = [*arrays.items(), *((f"x{i}", np.zeros(1)) for i in range(60))]
    _refused(_write(tmp_path / "f.ckpt", many), r"is not a readable memdiff checkpoint \(69 members, more than the 64 a memdiff "
                                                r"file has\)$")
    pickled = [(k, np.array([object()] * 4, dtype=object) if k == "saves" else v) for k, v in arrays.items()]
    _refused(_write(tmp_path / "d.ckpt", pickled), r"'saves': must be an array of numbers or text, got an array of Python objects")
    src = (Path(_checkpoint.__file__).parent / "_filecheck.py").read_text()
    assert "allow_pickle=False" in src and "allow_pickle=True" not in src


def test_a_soe_checkpoint_that_would_take_minutes_to_rebuild_is_refused(saved, tmp_path):
    """The sum of exponentials is rebuilt from the file's alpha, tol and step times: each is bounded,
    by solve's own limits (memdiff.quadrature.soe), so that the rebuild cannot allocate gigabytes or
    search for minutes (tol = 1e-15 searched for 107 s; alpha = 1e-6 took 34 s, 1e-9 asks for 1e10 nodes;
    t_final / smallest step beyond 1e100 takes minutes)."""
    for alpha in (1e-9, 9.9e-6):
        _refused(_changed(saved, tmp_path, "soe", entries=dict(kernel_params={"D_alpha": 1.0, "alpha": alpha})),
                 r"'config.kernel_params': must be an alpha >= 1e-05 for scheme 'soe' \(its sum of exponentials needs "
                 rf"~1/alpha nodes\), got alpha = {alpha!r}$")
    _refused(_changed(saved, tmp_path, "soe", t=np.r_[0.0, 1e-120, np.linspace(0.02, 0.1, 9)]),
             r"'t': must be step times whose t_final / smallest step is at most 1e\+100 for scheme 'soe', got 1e\+119$")


def test_a_run_that_cannot_be_rebuilt_is_refused_by_its_fields(saved, tmp_path, monkeypatch):
    """Fields each valid alone may still describe a run the solver refuses to set up (weights that
    overflow, a start-up that cannot be resolved): the error names the fields the run is rebuilt from."""
    from memdiff import solver

    def refuse(*args, **kwargs):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(solver, "build_scheme", refuse)
    _refused(saved["exponential"], r": the run of checkpoint fields config.kernel, config.kernel_params, config.scheme and t "
                                   r"cannot be rebuilt \(float division by zero\)$")


def test_a_checkpoint_at_step_zero_resumes_like_the_run(tmp_path):
    """Ctrl-C before the first step writes n = 0 with the initial state saved; resuming it saves that
    state once (the loop saves step 0 itself), as the uninterrupted run does."""
    path = _small_checkpoint(tmp_path / "run.ckpt", "gl")
    arrays = _members(path)
    arrays.update(n=np.array(0), state_c=arrays["snapshots"][0], snapshots=arrays["snapshots"][:1],
                  state_G=np.r_[np.diff(arrays["snapshots"][0])[None] / 0.25, np.zeros((10, 7))], state_delta=np.zeros(8))
    resumed = memdiff.resume(_write(tmp_path / "zero.ckpt", arrays.items()), checkpoint=tmp_path / "next.ckpt")
    grid = memdiff.Grid(8)
    ref = memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, np.where(np.abs(grid.z) < 0.3, 1.0, 0.0), t_final=0.1, dt=0.01,
                        scheme="gl", save_at=[0.0, 0.03, 0.07, 0.1])
    np.testing.assert_array_equal(resumed.c, ref.c)


def test_a_valid_edit_of_a_checkpoint_resumes_finite(saved, tmp_path):
    """A mutation that leaves a consistent file is no error: fewer saves ahead, a state of zeros."""
    arrays = _members(saved["exponential"])
    arrays.update(saves=arrays["saves"][:-1], state_c=np.zeros(8), state_g_prev=np.zeros(7), state_H=np.zeros((1, 7)),
                  state_delta=np.zeros(8))
    sol = memdiff.resume(_write(tmp_path / "edit.ckpt", arrays.items()), checkpoint=tmp_path / "next.ckpt")
    assert sol.c.shape == (3, 8) and np.all(np.isfinite(sol.c)) and np.all(sol.c[2] == 0.0)
