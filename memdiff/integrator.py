"""The time loop, written once, for every scheme: step counts, first-step sub-steps, save
points, sources, chunks, progress, Ctrl-C, non-finite replay and checkpoints.

A scheme (:mod:`memdiff.schemes`) advances a chunk of steps; this module decides the chunks
(save points, progress ticks, checkpoint intervals, source-buffer size), copies the saved
states, writes checkpoints between chunks, and turns a status or a Ctrl-C into an exception
that keeps what was computed (:mod:`memdiff.errors`). :func:`integrate` is the whole run;
:func:`run` the bare loop (also driving :func:`memdiff.solve_two_species`).

Data flow: parameters -> kernel -> scheme -> **integrator** -> :class:`~memdiff.Solution`.
The integrator knows no scheme by name and imports none.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Callable

import numpy as np
from numpy.polynomial.legendre import leggauss

from . import _validate
from .errors import Interrupted, NonFiniteStateError, SolveInterrupted
from .grid import Grid
from .timegrid import MAX_STEPS

#: the status a loop returns when every step of a chunk finished with a finite state
OK = -1
MAX_DEFAULT_SAVES = 1001
_SOURCE_BUFFER = 1 << 22  # floats of source step-integrals held at once
_GAUSS3 = leggauss(3)
_EPS = float(np.finfo(float).eps)




def step_count(t_final, dt) -> tuple[float, int, float]:
    """Validate; return ``(t_final, n_steps, dt_used)`` with ``dt_used = t_final / n_steps <= dt``."""
    t_final = _validate.positive("t_final", t_final)
    dt = _validate.positive("dt", dt)
    ratio = t_final / dt
    if not ratio <= MAX_STEPS:
        raise ValueError(f"dt must be >= t_final / {MAX_STEPS:.0e} = {t_final / MAX_STEPS:.3g} (at most "
                         f"{MAX_STEPS:.0e} steps), got {dt!r}: t_final / dt = {ratio:.3g} steps")
    # a ratio within rounding (a few ulps) above an integer N is N steps; 1e-9 of the ratio was a whole
    # step at 1e9 steps (dt = 1e-9 gave 999999999 steps, each above dt)
    n_steps = max(1, math.ceil(ratio - 4.0 * _EPS * ratio))
    return t_final, n_steps, t_final / n_steps


def start_substeps(dt: float, stiffness: float, n_steps: int) -> list[float]:
    """Geometric sub-steps that replace the first step: ``h1, h1, 2 h1, ..., dt/2`` (sum ``dt``).

    Non-smooth data excite modes whose rate ``x`` (up to ``stiffness``, the largest
    eigenvalue of the local operator plus the fastest memory rate) makes ``x dt >> 1``.
    Their fast decay is a boundary layer in time that one step cannot resolve: a
    Crank-Nicolson step multiplies them by about -1, a backward-Euler step misplaces
    the part of them that a memory keeps, and with memory that error lives on the
    slow exchange time. Sub-steps that grow geometrically from
    ``h1 = min(1/(4 stiffness), dt/n_steps)`` resolve the layer (by the time the
    sub-step has grown to ``h`` a mode with ``x h >> 1`` has decayed by about
    ``exp(-x h)``), and keep the start-up error O(dt²): the local error of the first
    sub-step is O(h1²) = O(dt²/n_steps²), that of the rest sums to O(dt²). They cost
    about ``log2(dt/h1)`` extra steps, once. ``[dt]`` when no refinement is needed.
    """
    h1 = min(0.25 / stiffness if stiffness > 0 else dt, dt / n_steps, dt)
    K = min(math.ceil(math.log2(dt / h1) - 1e-12), 60)
    if K <= 0:
        return [dt]
    return [dt / 2**K] + [dt / 2**j for j in range(K, 0, -1)]


def save_steps(save_at, t: np.ndarray) -> np.ndarray:
    """Step indices to save, sorted and unique; requested times snap to the nearest step time."""
    n_steps = t.size - 1
    if save_at is None:
        if n_steps + 1 <= MAX_DEFAULT_SAVES:
            return np.arange(n_steps + 1)
        return np.unique(np.round(np.linspace(0, n_steps, MAX_DEFAULT_SAVES)).astype(np.int64))
    req = _validate.real_array("save_at", save_at, ndim=(0, 1)).ravel()
    t_final = float(t[-1])
    tol = 1e-12 * t_final
    bad = (req < -tol) | (req > t_final + tol)
    if np.any(bad):
        raise ValueError(f"save_at must lie in [0, t_final] = [0, {t_final:g}], got {float(req[bad][0])!r}")
    right = np.clip(np.searchsorted(t, req), 1, n_steps)
    nearest = np.where(np.abs(t[right - 1] - req) <= np.abs(t[right] - req), right - 1, right)
    return np.unique(nearest.astype(np.int64))


def initial_field(name: str, c0, grid: Grid) -> np.ndarray:
    """Cell values from an array or a callable of z; checked for shape and finiteness."""
    if callable(c0):
        c0 = c0(grid.z.copy())
    arr = _validate.real_array(name, c0)
    if arr.shape != (grid.n_cells,):
        raise ValueError(f"{name} must have shape ({grid.n_cells},) to match the grid, got {arr.shape}")
    return arr.astype(float, copy=True)


def source_values(source: Callable, grid: Grid, t: np.ndarray) -> np.ndarray:
    """``s(t_j, z_i)``, shape (len(t), n_cells)."""
    t = np.asarray(t, dtype=float).reshape(-1, 1)
    try:
        vals = np.asarray(source(t, grid.z[None, :]), dtype=float)
        out = np.array(np.broadcast_to(vals, (t.shape[0], grid.n_cells)))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"source(t, z) must return real values broadcastable to (len(t), n_cells) = "
                         f"({t.shape[0]}, {grid.n_cells}) for t of shape (m, 1) and z of shape (1, n_cells) "
                         f"({type(exc).__name__}: {exc})") from None
    if not np.all(np.isfinite(out)):
        i = int(np.argwhere(~np.isfinite(out))[0, 0])
        raise ValueError(f"source(t, z) must be finite, got {float(out[~np.isfinite(out)][0])!r} at t = {float(t[i, 0]):.6g}")
    return out


def source_integrals(source: Callable, grid: Grid, t: np.ndarray, n0: int, n1: int) -> np.ndarray:
    """Step integrals :math:`\\int_{t_{n-1}}^{t_n} s(t, z_i)\\,dt` for steps n0+1 .. n1 (3-point Gauss)."""
    x, w = _GAUSS3
    lo, tau = t[n0:n1], np.diff(t[n0:n1 + 1])
    nodes = lo[:, None] + 0.5 * (x[None, :] + 1.0) * tau[:, None]
    vals = source_values(source, grid, nodes.ravel()).reshape(n1 - n0, 3, grid.n_cells)
    return 0.5 * tau[:, None] * np.einsum("k,mki->mi", w, vals)


def run(advance: Callable[[int, int], int], state: Callable[[], tuple], grid: Grid,
        t: np.ndarray, saves: np.ndarray, *, with_source=False, progress=False,
        n_start: int = 0, snapshots: list | None = None, on_chunk=None, chunk_every: int | None = None):
    """Drive ``advance(n0, n1) -> status`` through all steps.

    Chunks end at save points, progress ticks, multiples of ``chunk_every`` and, when
    a source is evaluated per chunk, hold at most ~4M source values; chunking never
    changes the result. ``n_start`` and ``snapshots`` continue a run (resume);
    ``on_chunk(n, snapshots, wall)`` is called after every chunk (checkpoints).
    Returns ``(snapshots, wall_time)`` with one copy of ``state()`` per saved step.
    """
    n_steps = t.size - 1
    bar = _progress_bar(progress, n_steps)
    if bar is not None:
        bar.update(n_start)
    # Ctrl-C is deferred to the next chunk boundary, where the state is consistent: at most
    # n_steps/200 steps away (chunking never changes the result). A second Ctrl-C interrupts
    # at once, as usual.
    guard = _SigintGuard()
    tick = max(1, n_steps // 200) if (bar is not None or on_chunk is not None or guard.active) else n_steps
    max_chunk = max(1, _SOURCE_BUFFER // (3 * grid.n_cells)) if with_source else n_steps
    snapshots = [] if snapshots is None else snapshots
    save_iter = iter([s for s in saves.tolist() if s > n_start or (s == 0 and n_start == 0)])
    next_save = next(save_iter, None)
    n = n_start
    start = time.perf_counter()
    try:
        if next_save == 0 and n_start == 0:
            snapshots.append(state())
            next_save = next(save_iter, None)
        while n < n_steps:
            if guard.pressed:
                raise Interrupted(n, snapshots)
            stop = min(n_steps, n + tick, n + max_chunk, next_save if next_save is not None else n_steps)
            if chunk_every:
                stop = min(stop, (n // chunk_every + 1) * chunk_every)
            status = advance(n, stop)
            if status != OK:
                raise NonFiniteStateError(int(status), float(t[min(int(status), n_steps)]))
            n = stop
            if bar is not None:
                bar.update(stop - bar.n)
            if n == next_save:
                snapshots.append(state())
                next_save = next(save_iter, None)
            if on_chunk is not None:
                on_chunk(n, snapshots, time.perf_counter() - start)
        if guard.pressed and n < n_steps:
            raise Interrupted(n, snapshots)
    finally:
        guard.release()
        if bar is not None:
            bar.close()
    return snapshots, time.perf_counter() - start


class _SigintGuard:
    """Turns the first SIGINT into a flag (main thread only; elsewhere inactive)."""

    def __init__(self):
        self.pressed = False
        self.active = False
        self._previous = None
        if threading.current_thread() is not threading.main_thread():
            return
        if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
            return  # someone else (a notebook kernel, a test runner) handles SIGINT: leave it
        self._previous = signal.signal(signal.SIGINT, self._handle)
        self.active = True

    def _handle(self, signum, frame):
        if self.pressed:  # the second Ctrl-C: interrupt now
            raise KeyboardInterrupt
        self.pressed = True

    def release(self):
        if self.active:
            signal.signal(signal.SIGINT, self._previous)
            self.active = False


def _progress_bar(progress, n_steps):
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=n_steps, unit="step", desc="memdiff", dynamic_ncols=True)


def integrate(scheme, saves, *, snapshots=None, n_start: int = 0, wall_before: float = 0.0, progress=False,
              checkpoint=None, rebuild=None):
    """Run ``scheme`` from step ``n_start`` to its last step, saving at ``saves``; a :class:`~memdiff.Solution`.

    ``snapshots`` are the rows saved before ``n_start`` (a resumed run). ``checkpoint`` is a writer
    (``every_steps``, ``maybe_write(n, snapshots, wall)``, ``write(...)``, ``path``;
    :class:`memdiff._checkpoint.Writer`) called between chunks. A non-finite state raises
    :class:`~memdiff.NonFiniteStateError` whose ``last_good`` is rebuilt by replaying
    ``rebuild() -> (scheme, snapshots, n_start)`` deterministically up to the last finite step;
    Ctrl-C raises :class:`~memdiff.SolveInterrupted` after a final checkpoint, with the solution so far.
    """
    c = scheme.state["c"]
    tg = scheme.time_grid
    # every saved row is written into one array allocated up front, never stacked at the end: the
    # saved fields are held once (np.array of a list of rows held them twice, and a run of 16 GiB of
    # saves failed with MemoryError after all its steps)
    rows = [] if snapshots is None else snapshots
    saved = np.empty((saves.size, c.size))
    for i, row in enumerate(rows):
        saved[i] = row
        rows[i] = saved[i]

    def state():
        row = saved[len(rows)]
        row[:] = c
        return row

    try:
        snaps, wall = run(
            scheme.advance, state, scheme.grid, tg.t, saves, with_source=scheme.source is not None, progress=progress,
            n_start=n_start, snapshots=rows, on_chunk=None if checkpoint is None else checkpoint.maybe_write,
            chunk_every=None if checkpoint is None else checkpoint.every_steps,
        )
    except Interrupted as stop:
        path = None
        if checkpoint is not None:
            checkpoint.write(stop.n, stop.snapshots, wall_before)
            path = checkpoint.path
        steps, kept = _with_state(saves[: len(stop.snapshots)], stop.snapshots, stop.n, c)
        partial = solution(scheme, steps, kept, wall_before)
        raise SolveInterrupted(stop.n, float(tg.t[stop.n]), partial, path) from None
    except NonFiniteStateError as err:
        if rebuild is not None and err.last_good is None:
            err.last_good = _replay(rebuild, saves, err.step - 1)
        raise
    return solution(scheme, saves, saved[: len(snaps)], wall_before + wall)


def _replay(rebuild, saves, last):
    """Re-run deterministically up to step ``last`` (the last finite one)."""
    try:
        scheme, snapshots, n_start = rebuild()
        keep = saves[saves <= last]
        c = scheme.state["c"]
        snaps, wall = run(scheme.advance, c.copy, scheme.grid, scheme.time_grid.t[: last + 1], keep,
                          with_source=scheme.source is not None, n_start=n_start, snapshots=snapshots)
    except (ValueError, OSError, NonFiniteStateError):
        return None
    steps, rows = _with_state(keep, snaps, last, c)
    return solution(scheme, steps, rows, wall)


def _with_state(steps_saved, snaps, n, c):
    """The saved rows plus the current state at step ``n`` (unless step n was just saved)."""
    steps = [int(s) for s in steps_saved]
    rows = list(snaps)
    if not steps or steps[-1] != n:
        steps.append(int(n))
        rows.append(c.copy())
    return steps, rows


def solution(scheme, steps, snaps, wall):
    """The :class:`~memdiff.Solution` of ``scheme``'s run with rows ``snaps`` (a list of rows, or an
    array taken as it is) at step indices ``steps``."""
    from .solution import Solution

    steps = np.asarray(steps, dtype=np.int64)
    tg = scheme.time_grid
    return Solution(
        t=tg.t[steps],
        z=scheme.grid.z.copy(),
        c=snaps if isinstance(snaps, np.ndarray) else np.array(snaps),
        kernel=scheme.kernel,
        scheme=scheme.name,
        dt=float(tg.steps.max()),
        n_steps=tg.n_steps,
        wall_time=wall,
        grid=scheme.grid,
        time_grid=tg,
        tol=scheme.settings.get("tol"),
    )
