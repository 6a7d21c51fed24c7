"""Checkpoint and resume: the full solver state in one file, written atomically.

A checkpoint holds the fields and the whole history (the scheme's state, as
:meth:`memdiff.schemes.Scheme.dump_state` gives it), the snapshots saved so far, the step reached,
and what is needed to rebuild the run (kernel from the registry, grid, step times,
scheme, tolerance). :func:`memdiff.resume` continues it; the loops are deterministic and
chunking never changes their arithmetic, so the result equals an uninterrupted run's
bit for bit.

A checkpoint may also carry entries that describe the run to its caller rather than to the
solver: ``memdiff solve`` records the output file it was asked for (``"out"``), so that
``memdiff solve --resume CHECKPOINT`` needs nothing else. Pass such entries with a
:class:`Destination` in place of the checkpoint path.
"""

from __future__ import annotations

import json
import math
import os
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.lib import format as npy

from . import _validate
from ._filecheck import Archive, Fields, quote
from ._files import atomic_write, write_target
from .grid import Grid
from .quadrature.soe import SOE_MAX_NODES, SOE_MAX_RANGE, SOE_MIN_ALPHA, SOE_MIN_TOL, trapezoid_nodes
from .timegrid import MAX_STEPS, TimeGrid

FORMAT = "memdiff-checkpoint-1"
DEFAULT_SECONDS = 60.0
#: the longest config (JSON text) a checkpoint may hold: a reader refuses a longer one from its
#: header, before reading or parsing it, and a :class:`Writer` refuses to write one. It holds the
#: longest kernel_params a solution file may (10,000 characters), a path of 4096 bytes and the rest.
MAX_CONFIG_CHARS = 20_000


#: entries a caller may add to a checkpoint's configuration (see :class:`Destination`)
EXTRA_ENTRIES = ("out",)


class Destination(os.PathLike):
    """A checkpoint path together with extra entries to record in the checkpoint, e.g.
    ``Destination("run.ckpt", out="/data/run.nc")``; anything that takes a checkpoint path
    (``solve(checkpoint=...)``, :func:`resume`) takes one. The entries are strings, from
    :data:`EXTRA_ENTRIES`, and :func:`read_config` returns them with the rest."""

    def __init__(self, path, **extra):
        unknown = sorted(set(extra) - set(EXTRA_ENTRIES))
        if unknown:
            raise TypeError(f"checkpoint: unknown extra entries {', '.join(unknown)}; known: {', '.join(EXTRA_ENTRIES)}")
        self.path = Path(path)
        self.extra = {k: str(v) for k, v in extra.items()}

    def __fspath__(self) -> str:
        return os.fspath(self.path)

    def __repr__(self) -> str:
        return f"Destination({str(self.path)!r}, **{self.extra!r})"


class Writer:
    """Writes the state of ``run`` (a :class:`memdiff.schemes.Scheme`) to ``path`` (a path or a
    :class:`Destination`) every ``every`` steps (int) or seconds (float)."""

    def __init__(self, path, every, run, saves):
        from .kernels.registry import name_of, stored_params

        extra = path.extra if isinstance(path, Destination) else {}
        self.path = Path(path)
        _validate.existing_folder("checkpoint", self.path)
        write_target(self.path, "checkpoint")  # a symbolic link into a missing folder: refused before the run
        # a directory, or a folder that takes no new file (read-only, no permission): before the first step,
        # not at the first write minutes later
        _validate.writable_file("checkpoint", self.path)
        if every is None:
            every = DEFAULT_SECONDS
        if isinstance(every, bool) or not isinstance(every, (int, float, np.integer, np.floating)):
            raise TypeError(f"checkpoint_every must be an int (steps) or a float (seconds), got {every!r}")
        if isinstance(every, (int, np.integer)):
            self.every_steps, self.every_seconds = _validate.positive_int("checkpoint_every", every), None
        else:
            self.every_steps, self.every_seconds = None, _validate.positive("checkpoint_every", every)
        self.run, self.saves = run, saves
        self.config = {
            "format": FORMAT,
            "kernel": name_of(run.kernel),
            "kernel_params": stored_params(run.kernel, "checkpoint"),  # each keeps its type: 3 stays an int
            "scheme": run.name,
            "tol": run.settings.get("tol"),
            "n_cells": run.grid.n_cells,
            "L": run.grid.L,
            "grading": run.time_grid.grading,
            "every_steps": self.every_steps,
            "every_seconds": self.every_seconds,
            **extra,
        }
        size = len(json.dumps(self.config))
        if size > MAX_CONFIG_CHARS:
            raise ValueError(f"checkpoint: its config would be {size} characters, above the {MAX_CONFIG_CHARS} a checkpoint "
                             "may hold (resume refuses a longer one): a shorter out path, or fewer kernel parameters")
        self._last = time.perf_counter()
        self.n_written = 0

    def maybe_write(self, n, snapshots, wall):
        due = (self.every_steps is not None and n % self.every_steps == 0) or (
            self.every_seconds is not None and time.perf_counter() - self._last >= self.every_seconds
        )
        if due and n < self.run.time_grid.n_steps:
            self.write(n, snapshots, wall)

    def write(self, n, snapshots, wall):
        arrays = {f"state_{k}": v for k, v in self.run.dump_state().items()}
        n_cells = self.run.grid.n_cells
        arrays.update(
            snapshots=np.array(snapshots) if snapshots else np.zeros((0, n_cells)),
            t=self.run.time_grid.t,
            saves=np.asarray(self.saves),
            n=np.array(n),
            wall=np.array(wall),
            config=np.array(json.dumps(self.config)),
        )

        def write(tmp):
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)

        atomic_write(self.path, write, what="checkpoint", previous="previous checkpoint")
        self._last = time.perf_counter()
        self.n_written += 1


# -- reading: a checkpoint is input -----------------------------------------------------------
#
# Every field is checked against the ones checked before it, and the shapes of the state are
# derived from the validated grid, time grid, kernel and scheme, never from the arrays
# themselves: the compiled loops index without bounds checks, so a step counter or a history
# that does not fit the run would make them read and write outside their arrays.

#: the config entries every checkpoint has, besides the optional :data:`EXTRA_ENTRIES`
CONFIG_ENTRIES = ("format", "kernel", "kernel_params", "scheme", "tol", "n_cells", "L", "grading",
                  "every_steps", "every_seconds")
# An ``soe`` checkpoint's sum of exponentials is rebuilt from its alpha, tol and step times under
# the limits ``solve`` applies (memdiff.quadrature.soe: SOE_MIN_TOL, SOE_MAX_RANGE, SOE_MAX_NODES,
# SOE_MIN_ALPHA), so that every run solve accepts can be checkpointed and resumed; the checkpoint
# had stricter ones of its own (range 1e16, 1e7 nodes), and refused to resume runs solve had run.


@dataclass(frozen=True)
class Saved:
    """A checkpoint's content, every field validated; ``state`` holds the arrays named as in the run."""

    config: dict
    kernel: object
    grid: Grid
    time_grid: TimeGrid
    state: dict
    snapshots: np.ndarray
    saves: np.ndarray
    n: int
    wall: float


def _open(path):
    """``(archive, fields, config)`` with the config checked (:func:`_check_config`)."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"checkpoint: {str(path)!r} is a directory, not a checkpoint file")
    if not path.is_file():
        raise ValueError(f"checkpoint: no file at {str(path)!r}")
    if not zipfile.is_zipfile(path):  # one sentence for what is not an archive at all
        raise ValueError(f"{str(path)!r} is not a readable memdiff checkpoint (not a complete archive of arrays: "
                         "truncated, or another kind of file)")
    f = Fields(f"{str(path)!r}: checkpoint field")
    archive = Archive(path, f, lambda reason: ValueError(f"{str(path)!r} is not a readable memdiff checkpoint ({reason})"))
    try:
        return archive, f, _config(path, archive, f)
    except BaseException:
        archive.close()
        raise


def _config(path, archive: Archive, f: Fields) -> dict:
    """The ``config`` member: JSON text of a table with the format entry, then :func:`_check_config`."""
    if "config" not in archive.headers:
        raise ValueError(f"{str(path)!r} is not a readable memdiff checkpoint (no config entry)")
    rule = "a JSON table of the run's configuration"
    dtype = archive.headers["config"][0]
    if dtype.kind == "U" and dtype.itemsize // 4 > MAX_CONFIG_CHARS:  # from its header: before it is read or parsed
        raise f.error("config", f"{rule}, of at most {MAX_CONFIG_CHARS} characters", f"{dtype.itemsize // 4} characters")
    config = f.json("config", str(archive.read("config", "U", 0)[()]), rule, max_chars=MAX_CONFIG_CHARS)
    if not isinstance(config, dict) or config.get("format") != FORMAT:
        raise ValueError(f"{str(path)!r} is not a memdiff checkpoint (no {FORMAT!r} format entry)")
    return _check_config(f, config, archive)


def _check_config(f: Fields, cfg: dict, archive: Archive) -> dict:
    """The config with its kernel and grid (``"_kernel"``, ``"_grid"``) built: names registered,
    parameters accepted, the scheme supported for the kernel, every number in its range, and
    ``n_cells`` the length of the saved field (read from its header) before a grid is allocated."""
    from . import kernels, schemes

    for key in cfg:
        if key not in CONFIG_ENTRIES + EXTRA_ENTRIES:
            raise f.error(f"config.{key}", f"absent: not a {FORMAT} entry (those are {', '.join(CONFIG_ENTRIES + EXTRA_ENTRIES)})",
                          "an entry of that name")
    for key in CONFIG_ENTRIES:
        if key not in cfg:
            raise f.error(f"config.{key}", "present", "no such entry")
    name = f.text("config.kernel", cfg["kernel"])
    try:
        kernels.get_class(name)
    except ValueError:
        f.fail("config.kernel", f"a registered kernel ({', '.join(kernels.available())})", name)
    params = f.numbers("config.kernel_params", cfg["kernel_params"])
    try:
        kernel = kernels.get(name, **params)
    except (TypeError, ValueError, ArithmeticError) as exc:
        raise f.error("config.kernel_params", f"parameters that kernel {name!r} accepts", f"{quote(params)} ({exc})") from None
    scheme = f.text("config.scheme", cfg["scheme"], schemes.available())
    if scheme not in schemes.available(kernel):
        f.fail("config.scheme", f"a scheme for kernel {name!r} ({', '.join(schemes.available(kernel))})", scheme)
    if cfg["tol"] is not None:
        if "tol" not in schemes.get(scheme).options:
            f.fail("config.tol", f"null for scheme {scheme!r} (it takes no tolerance; soe does)", cfg["tol"])
        f.real("config.tol", cfg["tol"], lo=SOE_MIN_TOL, hi=1.0, hi_open=True)
    if "state_c" not in archive.headers:
        raise f.error("state_c", "present", "no such field")
    c_shape = archive.headers["state_c"][1]
    if len(c_shape) != 1:
        raise f.error("state_c", "an array of 1 dimension(s)", f"shape {c_shape}")
    grid = f.cells("config.n_cells", cfg["n_cells"], "config.L", cfg["L"], width=c_shape[0], width_name="state_c")
    f.real("config.grading", cfg["grading"], lo=1.0)
    steps, seconds = cfg["every_steps"], cfg["every_seconds"]
    if steps is None and seconds is None:
        f.fail("config.every_steps", "an integer >= 1 when config.every_seconds is null", steps)
    if steps is not None and seconds is not None:
        f.fail("config.every_seconds", f"null when config.every_steps is set ({quote(steps)})", seconds)
    if steps is not None:
        f.integer("config.every_steps", steps, 1)
    else:
        f.real("config.every_seconds", seconds, lo=0.0, lo_open=True)
    for key in EXTRA_ENTRIES:
        if key in cfg:
            f.text(f"config.{key}", cfg[key])
    return {**cfg, "_kernel": kernel, "_grid": grid}


def _state_shapes(f: Fields, cfg: dict, tg: TimeGrid) -> dict:
    """The shape of every state array of the run the config and the time grid describe, as the
    scheme allocates them (:meth:`memdiff.schemes.Scheme.state_shapes`)."""
    from . import schemes

    kernel, scheme = cfg["_kernel"], cfg["scheme"]
    cls = schemes.get(scheme)
    if not tg.is_uniform and not cls.graded:
        raise f.error("t", f"uniform step times for scheme {scheme!r}", "non-uniform steps")
    options = {} if cfg["tol"] is None else {"tol": cfg["tol"]}
    if issubclass(cls, schemes.SOEScheme):  # its sum of exponentials is built to know its state's size
        _check_soe_size(f, cfg, tg, options.get("tol", cls.default_tol))
    try:
        return cls.state_shapes(kernel, cfg["n_cells"], tg, **options)
    except (ValueError, ArithmeticError) as exc:
        if issubclass(cls, schemes.SOEScheme):
            tol = options.get("tol", cls.default_tol)
            raise f.error("config.tol", "a tolerance the sum of exponentials can meet", f"{tol!r} ({exc})") from None
        raise f.error("config.scheme", "a scheme whose state a checkpoint can restore", f"{scheme!r} ({exc})") from None


def _check_soe_size(f: Fields, cfg: dict, tg: TimeGrid, tol: float) -> None:
    """Refuse, naming the field, a sum of exponentials that ``solve`` would refuse to build
    (:func:`memdiff.quadrature.soe.check_soe_size`, :func:`memdiff.schemes._checks.check_soe_alpha`):
    the same conditions and limits (tol itself is checked with the config)."""
    alpha = cfg["_kernel"].riemann_liouville.alpha
    if alpha < SOE_MIN_ALPHA:
        raise f.error("config.kernel_params", f"an alpha >= {SOE_MIN_ALPHA:g} for scheme 'soe' (its sum of exponentials "
                      "needs ~1/alpha nodes)", f"alpha = {alpha!r}")
    if tg.n_steps < 2:
        return
    dt = float(tg.steps.min())
    if tg.t_final / dt > SOE_MAX_RANGE:
        raise f.error("t", f"step times whose t_final / smallest step is at most {SOE_MAX_RANGE:g} for scheme 'soe'",
                      f"{tg.t_final / dt:.3g}")
    nodes = trapezoid_nodes(1.0 - alpha, dt, tg.t_final, tol)
    if nodes > SOE_MAX_NODES:
        raise f.error("config.kernel_params", f"an alpha whose sum of exponentials starts from at most {SOE_MAX_NODES:.0e} "
                      f"nodes (scheme 'soe', tol = {tol:g})", f"alpha = {alpha!r}: {nodes:.3g} nodes")


def read_config(path) -> dict:
    """What the checkpoint at ``path`` records about its run: kernel, grid, scheme, interval,
    and the extra entries of its :class:`Destination` (e.g. ``"out"``), without its arrays;
    every entry checked (a ``ValueError`` names the first that is wrong)."""
    archive, _, cfg = _open(path)
    archive.close()
    return {k: v for k, v in cfg.items() if not k.startswith("_")}


def read(path, *, check=None) -> Saved:
    """The checkpoint at ``path``, every field checked against the others (see :class:`Saved`).

    ``check(config, time_grid, saves, nbytes)``, if given, is called once the config, the step times,
    the save steps and the step counter are read and checked, and every state array's header, but
    before any state array or the snapshots are read: ``nbytes`` is what those take (the
    :class:`Saved` holds them). :func:`memdiff.resume` checks its memory there."""
    archive, f, cfg = _open(path)
    with archive:
        return _read(archive, f, cfg, check)


def _read(archive: Archive, f: Fields, cfg: dict, check=None) -> Saved:

    t = f.step_times("t", archive.read("t", np.float64, 1), max_steps=MAX_STEPS)
    tg = TimeGrid(t, grading=float(cfg["grading"]))
    n_steps = tg.n_steps
    shapes = _state_shapes(f, cfg, tg)
    expected = {"config", "t", "saves", "n", "wall", "snapshots", *(f"state_{k}" for k in shapes)}
    for name in archive.headers:
        if name not in expected:
            raise f.error(name, f"absent: not a field of a {cfg['scheme']!r} checkpoint on this time grid "
                          f"(those are {', '.join(sorted(expected))})", "a field of that name")
    for name in sorted(expected - set(archive.headers)):
        raise f.error(name, "present", "no such field")
    for name, shape in shapes.items():  # every header before any data: sizes agree before allocating
        f.shape(f"state_{name}", archive.headers[f"state_{name}"][1], shape)
    saves = archive.read("saves", np.int64, 1)
    if saves.size == 0:
        raise f.error("saves", "at least one step to save", "none")
    if saves.min() < 0 or saves.max() > n_steps:
        bad = saves[(saves < 0) | (saves > n_steps)][0]
        f.fail("saves", f"step indices in [0, n_steps = {n_steps}]", bad)
    f.increasing("saves", saves)
    n = f.integer("n", archive.read("n", np.int64, 0), 0, n_steps, hi_text=f"n_steps = {n_steps}")
    done = int(np.count_nonzero(saves <= n))
    if check is not None:  # what the Saved holds, and the buffer numpy reads a member through (256 KiB)
        check(cfg, tg, saves.astype(np.int64), 8.0 * (sum(math.prod(shape) for shape in shapes.values())
                                                     + done * cfg["n_cells"]) + npy.BUFFER_SIZE)
    state = {name: f.array(f"state_{name}", archive.read(f"state_{name}", np.float64, len(shape)), shape=shape)
             for name, shape in shapes.items()}
    snaps = archive.read("snapshots", np.float64, 2)
    snaps = f.array("snapshots", snaps, shape=(done, cfg["n_cells"]),
                    rule=f"(number of saves <= n, n_cells) = ({done}, {cfg['n_cells']})")
    wall = f.real("wall", archive.read("wall", np.float64, 0), lo=0.0)
    config = {k: v for k, v in cfg.items() if not k.startswith("_")}
    return Saved(config, cfg["_kernel"], cfg["_grid"], tg, state, snaps, saves.astype(np.int64), n, wall)
