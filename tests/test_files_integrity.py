"""Files keep what they are given (issue 17, items 7 and 8, and the checkpoint's limits): kernel
parameters keep their type, a symlinked output is written through to its target, the temporaries a
killed writer left are cleaned on the next write of the same target (and never a live writer's),
every run ``solve`` accepts can be checkpointed and resumed, ``resume`` checks its memory before it
allocates, and a checkpoint's config is bounded before it is parsed."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import tracemalloc
from dataclasses import dataclass

import numpy as np
import pytest

import memdiff
from memdiff import _checkpoint, _validate, kernels, timegrid

xr = pytest.importorskip("xarray")

GRID = memdiff.Grid(16)
C0 = np.where(np.abs(GRID.z) < 0.3, 1.0, 0.0)


# --- item 7: kernel parameters keep their type ------------------------------------------------


@dataclass(frozen=True, repr=False)
class Terms(kernels.MemoryKernel):
    """A user kernel with an int and a bool parameter, each checked for its type as a careful
    kernel does: ``n`` exponentials of rates 10, 20, ..., 10 n (``n`` an int), halved if ``half``."""

    name = "test_terms"
    D: float = 1.0
    n: int = 3
    half: bool = False

    def __post_init__(self):
        _validate.positive("D", self.D)
        _validate.positive_int("n", self.n)
        if not isinstance(self.half, bool):
            raise TypeError(f"half must be a bool, got {self.half!r}")

    @property
    def local_diffusivity(self):
        return self.D

    def regular(self, t):
        return self.exponential_sum()(t)

    def exponential_sum(self):
        rates = 10.0 * np.arange(1, self.n + 1)
        scale = 0.05 if self.half else 0.1
        return kernels.ExponentialSum(-scale * self.D * rates / self.n, rates)


@dataclass(frozen=True, repr=False)
class Lenient(kernels.MemoryKernel):
    """A kernel that takes any number for ``n`` (as files written before types were kept gave it)."""

    name = "test_lenient"
    D: float = 1.0
    n: float = 3

    @property
    def local_diffusivity(self):
        return self.D

    def regular(self, t):
        return 0.0 * np.asarray(t, dtype=float)


def _register(cls):
    kernels.register(cls, replace=True)  # the registry is restored after each test (conftest)
    return cls


def test_a_user_kernel_with_int_and_bool_parameters_resumes_bit_for_bit(tmp_path):
    """It was stored as {"n": 3.0, "half": 1.0}: resume refused it ("n must be an integer >= 1, got 3.0")."""
    _register(Terms)
    kern = Terms(0.8, 4, True)
    ckpt = tmp_path / "run.ckpt"
    memdiff.solve(kern, GRID, C0, t_final=0.1, dt=0.002, checkpoint=ckpt, checkpoint_every=7)
    params = _checkpoint.read_config(ckpt)["kernel_params"]
    assert params == {"D": 0.8, "n": 4, "half": True}
    assert [type(v) for v in params.values()] == [float, int, bool]
    resumed = memdiff.resume(ckpt, checkpoint=tmp_path / "next.ckpt")
    ref = memdiff.solve(kern, GRID, C0, t_final=0.1, dt=0.002)
    assert np.array_equal(resumed.c, ref.c) and np.array_equal(resumed.t, ref.t)
    assert resumed.kernel == kern and type(resumed.kernel.n) is int and resumed.kernel.half is True


def test_a_user_kernel_with_int_and_bool_parameters_round_trips_through_a_file(tmp_path):
    """It was stored as floats: load refused it, or (without the kernel's own check) returned n = 3.0."""
    _register(Terms)
    _register(Lenient)
    sol = memdiff.solve(Terms(1.0, 3), GRID, C0, t_final=0.05, dt=0.005)
    back = memdiff.load(sol.save(tmp_path / "run.nc"))
    assert back.kernel == sol.kernel and type(back.kernel.n) is int and back.kernel.n == 3
    assert type(back.kernel.half) is bool and back.kernel.half is False and type(back.kernel.D) is float
    np.testing.assert_array_equal(back.c, sol.c)
    assert json.loads(xr.open_dataset(tmp_path / "run.nc", engine="scipy").attrs["kernel_params"]) == {
        "D": 1.0, "n": 3, "half": False}
    lenient = memdiff.load(memdiff.solve(Lenient(1.0, np.int64(7)), GRID, C0, t_final=0.05, dt=0.005)
                           .save(tmp_path / "lenient.nc"))
    assert type(lenient.kernel.n) is int and lenient.kernel.n == 7  # a NumPy int is stored as an int


def _old_style(path, out, params):
    """The file at ``path`` as memdiff wrote it before parameters kept their type (every one a float,
    and no digest)."""
    with xr.open_dataset(path, engine="scipy", mask_and_scale=False, decode_times=False) as ds:
        ds = ds.load()
    ds.attrs["kernel_params"] = json.dumps(params)
    del ds.attrs["data_sha256"]
    ds.to_netcdf(out, engine="scipy", format="NETCDF3_64BIT")
    return out


def test_files_written_before_parameters_kept_their_type_load_as_before(tmp_path):
    """Every parameter a float, as memdiff wrote them: a float comes back, in files and checkpoints."""
    _register(Lenient)
    sol = memdiff.solve(Lenient(1.0, 3), GRID, C0, t_final=0.05, dt=0.005)
    old = memdiff.load(_old_style(sol.save(tmp_path / "new.nc"), tmp_path / "old.nc", {"D": 1.0, "n": 3.0}))
    assert type(old.kernel.n) is float and old.kernel.n == 3.0
    ckpt = tmp_path / "run.ckpt"
    memdiff.solve(Lenient(1.0, 3), GRID, C0, t_final=0.05, dt=0.005, checkpoint=ckpt, checkpoint_every=4)
    with np.load(ckpt) as data:
        arrays = {k: data[k] for k in data.files}
    config = json.loads(str(arrays["config"]))
    arrays["config"] = np.array(json.dumps({**config, "kernel_params": {"D": 1.0, "n": 3.0}}))
    with open(tmp_path / "old.ckpt", "wb") as f:
        np.savez(f, **arrays)
    saved = _checkpoint.read(tmp_path / "old.ckpt")
    assert type(saved.kernel.n) is float and saved.kernel.n == 3.0


@pytest.mark.parametrize("value, kind, pattern", [
    ("three", TypeError, r"parameter 'n' = 'three' \(str\) cannot be stored in a file: memdiff files keep int, float "
                         r"and bool parameters"),
    (np.float32(3.0), TypeError, r"parameter 'n' = 3\.0 \(float32\) cannot be stored in a file"),
    ((1, 2), TypeError, r"parameter 'n' = \(1, 2\) \(tuple\) cannot be stored"),
    (2**70, ValueError, r"parameter 'n' = 1180591620717411303424 cannot be stored in a file: an int parameter must be "
                        r"in \[-2\*\*63, 2\*\*63\)"),
    (float("inf"), ValueError, r"parameter 'n' = inf cannot be stored in a file: a float parameter must be finite"),
])
def test_a_parameter_a_file_cannot_store_is_refused_at_write_time(tmp_path, value, kind, pattern):
    """Before, float(value) stored a float32 or a big int as another value, wrote inf as JSON Infinity
    (a file no reader takes), and failed on a string with float()'s own words after the whole run."""
    _register(Lenient)
    kern = Lenient(1.0, value)
    with pytest.raises(kind, match=r"^checkpoint: kernel 'test_lenient' " + pattern):
        memdiff.solve(kern, GRID, C0, t_final=0.05, dt=0.005, checkpoint=tmp_path / "run.ckpt", checkpoint_every=2)
    sol = memdiff.solve(kern, GRID, C0, t_final=0.05, dt=0.005)
    with pytest.raises(kind, match=r"^path: kernel 'test_lenient' " + pattern):
        sol.save(tmp_path / "run.nc")
    assert list(tmp_path.iterdir()) == []


# --- item 8a: a symlinked output is written through to its target -----------------------------


def _write(kind, path, tmp_path):
    """Write a solution file or a checkpoint at ``path``; returns how to read it back."""
    if kind == "solution":
        memdiff.solve(kernels.Fickian(1.0), GRID, C0, t_final=0.05, dt=0.005).save(path)
        return lambda p: memdiff.load(p).c[-1]
    memdiff.solve(kernels.Fickian(1.0), GRID, C0, t_final=0.05, dt=0.005, checkpoint=path, checkpoint_every=3)
    return lambda p: _checkpoint.read(p).state["c"]


@pytest.mark.parametrize("kind", ["solution", "checkpoint"])
def test_a_symlinked_output_is_written_through_to_its_target(tmp_path, kind):
    """It was replaced by a regular file (the link gone, the file it pointed to unchanged)."""
    (tmp_path / "data").mkdir()
    target = tmp_path / "data" / "run.out"
    target.write_bytes(b"old content")
    link = tmp_path / "run.link"
    link.symlink_to(os.path.join("data", "run.out"))  # relative, as ln -s makes them
    read = _write(kind, link, tmp_path)
    assert link.is_symlink() and os.readlink(link) == os.path.join("data", "run.out")
    assert target.read_bytes() != b"old content" and np.all(np.isfinite(read(target)))
    np.testing.assert_array_equal(read(link), read(target))
    assert sorted(p.name for p in (tmp_path / "data").iterdir()) == ["run.out"]  # no temporary left
    chain = tmp_path / "chain.link"  # a link to a link: followed to the end
    chain.symlink_to(link)
    _write(kind, chain, tmp_path)
    assert chain.is_symlink() and link.is_symlink() and not target.is_symlink()
    if kind == "checkpoint":  # resume goes on writing through the link
        memdiff.resume(link, checkpoint_every=2)
        assert link.is_symlink() and os.readlink(link) == os.path.join("data", "run.out")


@pytest.mark.parametrize("kind", ["solution", "checkpoint"])
def test_a_dangling_symlink_gets_its_target_or_a_clear_error(tmp_path, kind):
    """A link to a file not yet there: the file is created where the link points, in a folder that
    exists; a link into a missing folder (or a loop of links) is refused naming the link and its target."""
    (tmp_path / "data").mkdir()
    link = tmp_path / "new.link"
    link.symlink_to(tmp_path / "data" / "new.out")
    read = _write(kind, link, tmp_path)
    assert link.is_symlink() and os.readlink(link) == str(tmp_path / "data" / "new.out")
    assert np.all(np.isfinite(read(tmp_path / "data" / "new.out")))
    what = "path" if kind == "solution" else "checkpoint"
    nowhere = tmp_path / "nowhere.link"
    nowhere.symlink_to(tmp_path / "missing" / "x.out")
    with pytest.raises(ValueError, match=rf"^{what}: '{re.escape(str(nowhere))}' is a symbolic link to "
                                         rf"'{re.escape(str(tmp_path / 'missing' / 'x.out'))}', whose folder does not exist$"):
        _write(kind, nowhere, tmp_path)
    loop = tmp_path / "loop.link"
    loop.symlink_to(tmp_path / "loop2.link")
    (tmp_path / "loop2.link").symlink_to(loop)
    with pytest.raises(ValueError, match=rf"^{what}: '{re.escape(str(loop))}' is a symbolic link that leads to no file "
                                         r"\(a loop of links\)$"):
        _write(kind, loop, tmp_path)
    assert nowhere.is_symlink() and loop.is_symlink() and not (tmp_path / "missing").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data", "loop.link", "loop2.link", "new.link", "nowhere.link"]


# --- item 8b: temporaries of a killed writer are cleaned, never a live writer's ---------------

_WRITER = """
import sys, time
from pathlib import Path
from memdiff._files import atomic_write
target, release = Path(sys.argv[1]), Path(sys.argv[2])
def write(tmp):
    with open(tmp, "wb") as f:
        f.write(b"from the child")
    print("writing", flush=True)
    while not release.exists():
        time.sleep(0.01)
atomic_write(target, write, what="path", previous="previous file")
print("done", flush=True)
"""


def _writer(target, release):
    """A child process inside ``atomic_write(target)``, its temporary written, waiting for ``release``."""
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(target), str(release)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"
    return proc


def _killed_writer(target, tmp_path):
    """The temporary a writer of ``target`` leaves when SIGKILL ends it mid-write."""
    before = set(target.parent.iterdir())
    proc = _writer(target, tmp_path / "never")
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate()  # reaped: its pid is no longer alive
    assert proc.returncode == -signal.SIGKILL
    (left,) = set(target.parent.iterdir()) - before
    assert left.name.startswith(f".{target.name}.") and left.name.endswith(".tmp")
    return left


@pytest.mark.parametrize("kind", ["solution", "checkpoint"])
def test_temporaries_a_killed_writer_left_are_removed_by_the_next_write(tmp_path, kind):
    """SIGKILL left ``.NAME.*.tmp`` files in 9 of 28 trials and nothing removed them. The next write
    of the same target removes those whose writer is dead on this host (its pid is in the name) or
    that nothing has touched for an hour (old names without a pid, other hosts); a live writer's
    temporary, old-style ones still fresh, and those of other targets stay, and the live writer
    completes."""
    folder = tmp_path / "out"
    folder.mkdir()
    target = folder / ("run.nc" if kind == "solution" else "run.ckpt")
    dead = _killed_writer(target, tmp_path)
    other = _killed_writer(folder / "other.nc", tmp_path)  # another target
    longer = _killed_writer(folder / f"{target.name}.bak", tmp_path)  # a target whose name extends ours
    old_style_stale = folder / f".{target.name}.k2m9x_q1.tmp"  # as mkstemp named them before, an hour untouched
    old_style_fresh = folder / f".{target.name}.a7b3c9d0.tmp"
    for p in (old_style_stale, old_style_fresh):
        p.write_bytes(b"partial")
    hour_ago = time.time() - 3700
    os.utime(old_style_stale, (hour_ago, hour_ago))
    live = _writer(target, tmp_path / "release")
    try:
        (live_tmp,) = [p for p in folder.iterdir() if p.name.startswith(f".{target.name}.")
                       and p not in (dead, longer, old_style_stale, old_style_fresh)]
        _write(kind, target, tmp_path)
        left = sorted(p.name for p in folder.iterdir())
        assert left == sorted([target.name, other.name, longer.name, old_style_fresh.name, live_tmp.name])
        (tmp_path / "release").touch()
        assert live.communicate(timeout=60)[0].strip() == "done" and live.returncode == 0
    finally:
        if live.poll() is None:
            live.kill()
            live.communicate()
    assert target.read_bytes() == b"from the child"  # the live writer's file replaced ours, whole
    assert sorted(p.name for p in folder.iterdir()) == sorted([target.name, other.name, longer.name, old_style_fresh.name])


_SAVER = """
import sys
from pathlib import Path
from memdiff._files import atomic_write
target, tag = Path(sys.argv[1]), sys.argv[2].encode()
def write(tmp):
    with open(tmp, "wb") as f:
        f.write(tag * 20000)
for _ in range(40):
    atomic_write(target, write, what="path", previous="previous file")
print("ok", flush=True)
"""


def test_concurrent_writers_of_one_target_never_remove_each_others_temporaries(tmp_path):
    """Four processes write the same target 40 times each, each write cleaning first: none fails
    (a removed live temporary would fail its os.replace), the file is always one writer's whole
    content, and no temporary is left."""
    target = tmp_path / "shared.nc"
    procs = [subprocess.Popen([sys.executable, "-c", _SAVER, str(target), tag], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for tag in "abcd"]
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0] * 4, [err for _, err in outs]
    content = target.read_bytes()
    assert len(content) == 20000 and len(set(content)) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shared.nc"]


# --- item 4: every run solve accepts can be checkpointed ---------------------------------------


def test_a_soe_run_at_the_edge_solve_accepts_checkpoints_and_resumes_bit_for_bit(tmp_path):
    """The checkpoint had limits of its own, stricter than solve's (t_final / smallest step <= 1e16,
    1e7 nodes): this graded run at the smallest tolerance (range 1.7e19) was solved and checkpointed,
    then refused by resume. It now takes solve's (memdiff.quadrature.soe) and resumes bit for bit."""
    from memdiff.quadrature import soe

    grid = memdiff.Grid(8)
    c0 = np.where(np.abs(grid.z) < 0.3, 1.0, 0.0)
    tg = memdiff.TimeGrid.graded(0.1, 40, 12.0)
    assert tg.t_final / tg.steps.min() > 1e19
    run = dict(time_grid=tg, scheme="soe", tol=soe.SOE_MIN_TOL)
    ref = memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, c0, **run)
    ckpt = tmp_path / "edge.ckpt"
    memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, c0, checkpoint=ckpt, checkpoint_every=17, **run)
    resumed = memdiff.resume(ckpt, checkpoint=tmp_path / "next.ckpt")
    assert np.array_equal(resumed.c, ref.c) and resumed.tol == soe.SOE_MIN_TOL
    assert (_checkpoint.SOE_MIN_TOL, _checkpoint.SOE_MAX_RANGE, _checkpoint.SOE_MAX_NODES) == (
        soe.SOE_MIN_TOL, soe.SOE_MAX_RANGE, soe.SOE_MAX_NODES)


# --- item 5: resume checks its memory before it allocates --------------------------------------


POWER_LAW = kernels.PowerLaw(1.0, 0.5)


def _direct_checkpoint(path, n_cells=64, n_steps=1000, kern=POWER_LAW, scheme="l1", n_saves=11):
    """A run and its checkpoint at step n_steps // 2 + 1 (l1: the checkpoint holds the whole history)."""
    grid = memdiff.Grid(n_cells)
    run = lambda **kw: memdiff.solve(kern, grid, 1.0 + np.cos(np.pi * grid.z), t_final=1.0, dt=1.0 / n_steps,
                                     scheme=scheme, save_at=np.linspace(0.0, 1.0, n_saves), **kw)
    return run, run(checkpoint=path, checkpoint_every=n_steps // 2 + 1)


def test_resume_refuses_a_run_that_does_not_fit_before_it_allocates(tmp_path, monkeypatch):
    """resume ran no memory check: the checkpoint's arrays were read and the run rebuilt first. Now
    the same estimate as solve's, plus the checkpoint's own arrays it keeps, is checked after the
    config, step times and save steps are read and before any state array or the run."""
    from memdiff import _filecheck, solver

    path = tmp_path / "run.ckpt"
    run, _ = _direct_checkpoint(path)
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, "1e5")
    with pytest.raises(ValueError) as solved:
        run()
    read = []
    real_read = _filecheck.Archive.read
    monkeypatch.setattr(_filecheck.Archive, "read", lambda self, name, *a: read.append(name) or real_read(self, name, *a))
    monkeypatch.setattr(solver, "build_scheme", lambda *a, **k: pytest.fail("the run was built before the check"))
    with pytest.raises(ValueError) as info:
        memdiff.resume(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{str(path)!r}: path: this run needs 1.35 MiB ("), message
    assert message.endswith("above the memory limit of 97.7 KiB (MEMDIFF_MEMORY_LIMIT = 1e+05 bytes); resume it where "
                            "more memory is free"), message
    assert "(753 KiB for the checkpoint's state and saved fields, held while the run resumes, and a read buffer; " in message
    for part in ("493 KiB for the direct history of scheme 'l1' (the face gradients of 1001 steps on 64 cells)",
                 "62.6 KiB for the step times of 1000 steps (8 arrays of 8 bytes a step)",
                 "7.56 KiB for 11 saved fields of 64 cells", "above the memory limit of 97.7 KiB (MEMDIFF_MEMORY_LIMIT"):
        assert part in message and part in str(solved.value)  # solve's estimate, part for part
    assert not {name for name in read if name.startswith("state_") or name == "snapshots"}, read


@pytest.mark.parametrize("run", [dict(), dict(n_cells=4000, n_steps=200, kern=kernels.Fickian(1.0), scheme="exponential",
                                          n_saves=201)], ids=["l1-history", "exponential-saves"])
def test_the_resume_estimate_covers_the_measured_peak(tmp_path, monkeypatch, run):
    """A limit just below the peak tracemalloc measures refuses the resume; twice the peak resumes,
    bit for bit as without a limit (the checkpoint's history, or its saved fields, are held besides
    the run's own)."""
    path = tmp_path / "run.ckpt"
    _, ref = _direct_checkpoint(path, **run)
    memdiff.resume(path, checkpoint=tmp_path / "warm.ckpt")  # compiled before measuring
    tracemalloc.start()
    memdiff.resume(path, checkpoint=tmp_path / "a.ckpt")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, str(peak - 1))
    with pytest.raises(ValueError, match=r"this run needs .*, above the memory limit"):
        memdiff.resume(path, checkpoint=tmp_path / "b.ckpt")
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, str(2 * peak))
    assert np.array_equal(memdiff.resume(path, checkpoint=tmp_path / "c.ckpt").c, ref.c)


# --- item 6: a checkpoint's config is bounded before it is parsed ------------------------------


def test_an_oversized_checkpoint_config_is_refused_before_it_is_parsed(tmp_path, monkeypatch):
    """The config JSON was parsed whatever its size: a config padded to 10⁶ characters resumed. It is
    now refused from its header, before its text is read, like a NetCDF file's kernel_params."""
    from memdiff import _filecheck

    path = tmp_path / "run.ckpt"
    memdiff.solve(kernels.Fickian(1.0), GRID, C0, t_final=0.05, dt=0.005, checkpoint=path, checkpoint_every=3)
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["config"] = np.array(str(arrays["config"]) + " " * 10**6)
    with open(tmp_path / "big.ckpt", "wb") as f:
        np.savez(f, **arrays)
    real_read = _filecheck.Archive.read
    monkeypatch.setattr(_filecheck.Archive, "read", lambda self, name, *a: pytest.fail("read " + name) if name == "config"
                        else real_read(self, name, *a))
    pattern = (rf"^{re.escape(repr(str(tmp_path / 'big.ckpt')))}: checkpoint field 'config': must be a JSON table of the "
               rf"run's configuration, of at most {_checkpoint.MAX_CONFIG_CHARS} characters, got 1000\d\d\d characters$")
    for call in (memdiff.resume, _checkpoint.read_config):
        with pytest.raises(ValueError, match=pattern):
            call(tmp_path / "big.ckpt")
    monkeypatch.undo()
    arrays["config"] = np.array("[" * 5000 + "]" * 5000)  # within the limit, too deep for the parser
    with open(tmp_path / "deep.ckpt", "wb") as f:
        np.savez(f, **arrays)
    with pytest.raises(ValueError, match=r"checkpoint field 'config': must be a JSON table of the run's configuration, "
                                         r"got '\[\[\["):
        memdiff.resume(tmp_path / "deep.ckpt")
    with pytest.raises(ValueError, match=rf"^checkpoint: its config would be \d+ characters, above the "
                                         rf"{_checkpoint.MAX_CONFIG_CHARS} a checkpoint may hold"):
        memdiff.solve(kernels.Fickian(1.0), GRID, C0, t_final=0.05, dt=0.005,
                      checkpoint=_checkpoint.Destination(tmp_path / "long.ckpt", out="x" * 30_000))


def test_the_checkpoint_write_and_read_limits_agree():
    """What a Writer may write, a reader takes: the config limit holds the longest kernel_params a
    NetCDF file may hold and a path of PATH_MAX bytes besides."""
    from memdiff import io

    assert _checkpoint.MAX_CONFIG_CHARS >= io.MAX_PARAMS_CHARS + 4096 + 1000


# -- bed laws as kernel parameters --------------------------------------------------------------

def _beds():
    from memdiff import residence

    return [residence.Gamma(0.5, 0.05), residence.Exponential(0.1), residence.Deterministic(0.05),
            residence.MittagLeffler(0.6, 0.01), residence.TemperedPowerLaw(0.6, 0.01, 1.0)]


@pytest.mark.filterwarnings("ignore:the Fourier-series:RuntimeWarning")  # the atoms of Deterministic, Empirical
def test_a_residence_time_kernel_round_trips_through_a_file_with_its_bed_law(tmp_path):
    """A mobile-immobile kernel could not be saved at all ("bed cannot be stored"): its bed law is
    now stored by its numbers and rebuilt on load, so the file gives back the same kernel and field."""
    for i, bed in enumerate(_beds()):
        kern = kernels.MobileImmobile(1.0, 20.0, bed)
        sol = memdiff.solve(kern, GRID, C0, t_final=0.05, dt=0.005)
        back = memdiff.load(sol.save(tmp_path / f"run{i}.nc"))
        assert back.kernel == kern and type(back.kernel.bed) is type(bed) and back.kernel.bed == bed
        np.testing.assert_array_equal(back.c, sol.c)
    stored = json.loads(xr.open_dataset(tmp_path / "run0.nc", engine="scipy").attrs["kernel_params"])
    assert stored == {"D": 1.0, "k": 20.0, "bed": {"law": "Gamma", "shape": 0.5, "mean": 0.05}}


def test_a_residence_time_kernel_resumes_bit_for_bit(tmp_path):
    from memdiff import residence

    kern = kernels.MobileImmobile(1.0, 20.0, residence.Gamma(0.5, 0.05))
    ckpt = tmp_path / "run.ckpt"
    memdiff.solve(kern, GRID, C0, t_final=0.1, dt=0.002, checkpoint=ckpt, checkpoint_every=7)
    resumed = memdiff.resume(ckpt, checkpoint=tmp_path / "next.ckpt")
    ref = memdiff.solve(kern, GRID, C0, t_final=0.1, dt=0.002)
    assert resumed.kernel == kern and resumed.scheme == ref.scheme == "exponential"
    assert np.array_equal(resumed.c, ref.c) and np.array_equal(resumed.t, ref.t)


@pytest.mark.parametrize("bed, why", [
    ({"law": "Empirical", "samples": 1.0}, "Empirical"),
    ({"law": "os.system", "mean": 1.0}, "os.system"),
    ({"law": "Gamma", "shape": -1.0, "mean": 0.05}, "shape"),
    ({"law": "Gamma", "shape": "0.5", "mean": 0.05}, "'0.5'"),
    ({"law": "Gamma", "shape": 0.5}, "mean"),
    ({"law": "Gamma", "shape": 0.5, "mean": 0.05, "extra": 1.0}, "extra"),
])
def test_a_stored_bed_law_is_checked_when_read(tmp_path, bed, why):
    """A stored law is one of memdiff's own, with its own finite numbers, which its class checks: one
    line naming the file and kernel_params otherwise (and never a lookup of an arbitrary name)."""
    from memdiff import residence

    sol = memdiff.solve(kernels.MobileImmobile(1.0, 20.0, residence.Gamma(0.5, 0.05)), GRID, C0, t_final=0.02, dt=0.005)
    variables, attrs = memdiff._netcdf.contents(sol)
    attrs["kernel_params"] = json.dumps({"D": 1.0, "k": 20.0, "bed": bed})
    del attrs["data_sha256"]  # the edit would be refused by the digest first: here the field's own check
    path = tmp_path / "edited.nc"
    memdiff._netcdf.write_netcdf3(path, variables, attrs)
    with pytest.raises(ValueError) as info:
        memdiff.load(path)
    message = str(info.value)
    assert "\n" not in message and "file attribute 'kernel_params'" in message and why in message, message


@pytest.mark.filterwarnings("ignore:the Fourier-series:RuntimeWarning")  # the atoms of Deterministic, Empirical
def test_a_bed_law_of_data_is_refused_when_written(tmp_path):
    from memdiff import residence

    bed = residence.Empirical(np.array([0.01, 0.02, 0.05]))
    sol = memdiff.solve(kernels.MobileImmobile(1.0, 20.0, bed), GRID, C0, t_final=0.02, dt=0.005)
    with pytest.raises(TypeError, match=r"^path: kernel 'mobile_immobile' parameter 'bed' = .*cannot be stored in a "
                                        r"file: .*the bed laws Exponential, Gamma, .* of memdiff.residence$"):
        sol.save(tmp_path / "run.nc")
    assert not (tmp_path / "run.nc").exists()
