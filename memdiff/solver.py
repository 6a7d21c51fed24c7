r"""The memory-integral flux solver.

.. math::

    \partial_t c + \partial_z q = s(z,t),\qquad
    q(z,t) = -\int_0^t K(t-t')\,\partial_z c(z,t')\,dt',\qquad z\in[-L,L],\ q(\pm L,t)=0.

Finite volumes in space (cell averages, face gradients, zero wall flux, so
:math:`\sum_i c_i\Delta z` is conserved to round-off). In time, per step one
tridiagonal solve with a matrix factored once,
:math:`(I - W_0 L)\,\delta^n = \ell\,\delta^{n-1} + \nabla\!\cdot(H^n + W_0 g^{n-1}) + S^n`,
:math:`\delta^n = c^n - c^{n-1}`, with :math:`W_0` and the history :math:`H^n` from the
convolution rule (:mod:`memdiff.quadrature`):

- exponential-sum kernels: variable-step BDF2 (ℓ = r²/(1+2r), r the step ratio), L-stable
  and second order; the first step is taken as geometric backward-Euler sub-steps
  (:func:`memdiff.integrator.start_substeps`);
- power law: L1 (direct or with a sum-of-exponentials history) or GL, ℓ = 0;
- product rule: BDF2 after one backward-Euler step;
- a local flux with a time-dependent diffusivity (a kernel's ``time_change`` θ(t)): the heat
  equation in the clock θ, by the exponential scheme at the step times θ(t_n).

The schemes live in :mod:`memdiff.schemes` (one module each), the time loop in
:mod:`memdiff.integrator`; this module chooses, builds and runs them, and resumes checkpoints.

Uniform and graded time grids (:class:`memdiff.TimeGrid`) are accepted by the
``exponential``, ``l1``, ``soe`` and ``time_change`` schemes; ``gl`` and ``product`` are uniform-only.

The history starts empty: no flux memory before t = 0, so :math:`q(0) = -D_\text{loc}\partial_z c`.
"""

from __future__ import annotations

import warnings

import numpy as np

from . import _backend, _checkpoint, _validate, integrator, schemes
from ._stack import caller_stacklevel
from .grid import Grid
from .quadrature.fitted import MAX_TERMS
from .quadrature.soe import check_soe_size, soe_terms_bound
from .schemes._checks import (MAX_HISTORY_ROUNDING, MAX_IMPLICIT_COEFFICIENT, SOE_MIN_ALPHA, check_soe_alpha,
                              faster_than_direct)
from .schemes._direct import DirectScheme
from .schemes.base import refusal, time_changed
from .solution import Solution
from .timegrid import TimeGrid, check_memory, format_bytes

__all__ = ["MAX_HISTORY_ROUNDING", "MAX_IMPLICIT_COEFFICIENT", "SOE_MIN_ALPHA", "build_scheme", "resume", "solve"]


def solve(kernel, grid, c0, *, t_final=None, dt=None, time_grid=None, scheme=None, save_at=None,
          progress=False, source=None, tol=None, checkpoint=None, checkpoint_every=None, backend=None) -> Solution:
    r"""Solve the memory-flux diffusion equation with no-flux walls.

    Parameters
    ----------
    kernel : MemoryKernel
        E.g. ``kernels.Jeffreys(D, k, beta)``, ``kernels.PowerLaw(D_alpha, alpha)``, or a user kernel.
    grid : Grid
    c0 : array_like, shape (n_cells,), or callable
        Initial cell values, or a function of the cell centres ``z``.
    t_final, dt : float
        End time and requested step (> 0), for a uniform grid. The step used is
        ``t_final / ceil(t_final / dt)`` so that the last step lands on ``t_final``;
        it is reported as ``Solution.dt``.
    time_grid : TimeGrid, optional
        Instead of ``t_final`` and ``dt``: any step times, e.g.
        ``TimeGrid.graded(t_final, n_steps, grading)`` (schemes exponential, l1, soe, time_change).
    scheme : str, optional
        ``"exponential"``, ``"gl"``, ``"l1"``, ``"soe"``, ``"product"``, ``"time_change"`` or any scheme registered
        with :func:`memdiff.schemes.register` (see :mod:`memdiff.schemes`). ``None`` picks the natural rule for the kernel:
        ``"exponential"`` for an exponential sum (Fickian, Jeffreys), and with a fitted sum
        (:func:`memdiff.quadrature.fit_exponential_sum`, to ``tol``) for a residence-time kernel
        whose bed law is completely monotone; for a power law ``"l1"``
        up to ``quadrature.SOE_ABOVE_STEPS`` (2500) steps and ``"soe"`` beyond, where direct
        L1's O(n²) history is slower (the two agree to ``tol``), and ``"soe"`` whenever ``tol``
        is given; else ``"product"`` (delayed bed laws, which have no short sum, included; a
        kernel whose fitted sum cannot meet ``tol`` falls back to it with a warning); and
        ``"time_change"`` for a kernel with a ``time_change`` (:class:`~memdiff.kernels.GaussianAnomalous`),
        which no other scheme runs. ``Solution.scheme`` names the rule that ran.
    save_at : array_like, optional
        Times in [0, t_final] to save; each snaps to the nearest step time. Default:
        every step, or 1001 evenly spaced steps when there are more than 1000.
    progress : bool
        Show a tqdm progress bar (rate and ETA).
    source : callable, optional
        ``s(t, z)`` on the right-hand side of the conservation law, vectorised: called
        with ``t`` of shape (m, 1) and ``z`` of shape (1, n_cells).
    tol : float, optional
        In (0, 1): the relative tolerance of the sum-of-exponentials history of ``"soe"``
        (default 1e-10), or of the fitted exponential sum of ``"exponential"`` for a kernel
        without an exact one (default 1e-8); refused for the other schemes.
    checkpoint : path, optional
        Write the full solver state (fields, history, saved snapshots) to this file,
        atomically, every ``checkpoint_every``; :func:`memdiff.resume` continues from it
        and gives the same result bit for bit.
    checkpoint_every : int or float
        An int counts steps, a float seconds of wall time (default: 60.0 seconds).
    backend : {"numba", "numpy"}, optional
        The compiled loops (default) or their pure-NumPy twins (slow; same results to rounding).

    Returns
    -------
    Solution

    Raises
    ------
    ValueError, TypeError
        Bad arguments (the message names the argument, its value and the range). Also, before
        anything is allocated, a run whose estimated memory (saved fields, step times, history,
        working fields) exceeds :func:`memdiff.timegrid.memory_limit` (half the physical memory,
        or ``$MEMDIFF_MEMORY_LIMIT`` bytes), and an ``soe`` run whose sum of exponentials cannot be
        met or built (:func:`memdiff.quadrature.soe.check_soe_size`: tol >= 1e-14, ...); each
        names the argument, the estimate and the way out.
    memdiff.NonFiniteStateError
        The state became non-finite (step and time in the message); its ``last_good``
        holds the snapshots saved before and the last finite state.
    memdiff.SolveInterrupted
        Ctrl-C: the run stopped at a step boundary; a final checkpoint is written when
        one was requested, and ``partial`` holds the solution so far.
    """
    if not isinstance(grid, Grid):
        raise TypeError(f"grid must be a memdiff.Grid, got {grid!r}")
    progress = _validate.boolean("progress", progress)
    _backend.get(backend)  # a bad name is refused before anything is built
    if source is not None and not callable(source):
        raise TypeError(f"source must be a callable s(t, z) or None, got {source!r}")
    if checkpoint is not None and source is not None:
        raise ValueError("checkpoint: a run with a source cannot be checkpointed (a callable cannot be saved)")
    # everything that can be refused without allocating is, before the time grid is built
    tg, t_final, n_steps = _time_grid_size(t_final, dt, time_grid)
    cls = schemes.select(kernel, scheme, n_steps=n_steps, tol=tol)
    options = _options(cls, tol)
    modes = _memory_modes(cls, kernel, scheme, tg, t_final, n_steps, options)  # refuses an SOE that cannot be built
    _check_memory(cls, kernel, grid.n_cells, n_steps, save_at, modes, time_arg="dt" if tg is None else "time_grid")
    if tg is None:
        tg = TimeGrid.uniform(t_final, n_steps)
    saves = integrator.save_steps(save_at, tg.t)
    c = integrator.initial_field("c0", c0, grid)
    _warn_if_ill_posed(kernel)

    def build():
        return build_scheme(cls, kernel, grid, tg, c.copy(), source=source, backend=backend, **options)

    run = build()
    ckpt = None if checkpoint is None else _checkpoint.Writer(checkpoint, checkpoint_every, run, saves)
    return integrator.integrate(run, saves, progress=progress, checkpoint=ckpt, rebuild=lambda: (build(), [], 0))


def build_scheme(cls, kernel, grid, time_grid, c, *, source=None, backend=None, **options):
    """``cls(kernel, grid, time_grid, c, ...)`` after the checks every scheme shares: the kernel is
    accepted (:meth:`memdiff.schemes.Scheme.accepts`: supported, and a kernel with a ``time_change``
    only by a scheme that runs one) and a uniform-only scheme gets uniform steps (``ValueError``
    naming both otherwise)."""
    if not cls.accepts(kernel):
        ok = schemes.available(kernel)
        why = (f"{refusal(cls.name, kernel)}; " if time_changed(kernel) and not cls.runs_time_change else
               f"scheme {cls.name!r} does not support kernel {type(kernel).__name__}; ")
        raise ValueError(f"{why}schemes for it: {', '.join(ok) if ok else 'none'}")
    if not time_grid.is_uniform and not cls.graded:
        graded = [n for n in schemes.available(kernel) if schemes.get(n).graded]
        raise ValueError(f"time_grid: scheme {cls.name!r} supports uniform time grids only, got a non-uniform one "
                         f"for kernel {type(kernel).__name__}; schemes for it on graded grids: "
                         f"{', '.join(graded) if graded else 'none'}")
    return cls(kernel, grid, time_grid, c, source=source, backend=backend, **options)


def _options(cls, tol) -> dict:
    if tol is None:
        return {}
    if "tol" not in cls.options:
        raise ValueError(f"tol applies to scheme 'soe' only, not to {cls.name!r} (and to 'exponential' where it fits "
                         "a sum to a kernel without an exact one)")
    return {"tol": _validate.in_interval("tol", tol, 0.0, 1.0)}


def resume(path, *, checkpoint=None, checkpoint_every=None, progress=False, backend=None):
    """Continue the run saved in the checkpoint ``path``; returns its :class:`~memdiff.Solution`.

    By default the resumed run goes on writing checkpoints to the same file at the same
    interval, keeping the checkpoint's extra entries (see :class:`memdiff._checkpoint.Destination`);
    ``checkpoint`` and ``checkpoint_every`` override that. Every field of the file is
    checked first (:func:`memdiff._checkpoint.read`): a file that does not describe a consistent
    run is a ``ValueError`` naming the field, never a crash. The result equals an
    uninterrupted run's bit for bit.

    Before any state array is read or the run rebuilt, its memory is estimated as ``solve``
    estimates it, plus the checkpoint's state and saved fields (held while the run resumes), and a
    run above :func:`memdiff.timegrid.memory_limit` is refused with ``solve``'s message, after the path.
    """

    def fits(cfg, tg, saves, held):
        cls = schemes.get(cfg["scheme"])
        options = {} if cfg["tol"] is None else {"tol": cfg["tol"]}
        extra = {"checkpoint": (held, "the checkpoint's state and saved fields, held while the run resumes, and a read "
                                "buffer", "path", "resume it where more memory is free")}
        try:
            modes = _memory_modes(cls, cfg["_kernel"], cfg["scheme"], tg, tg.t_final, tg.n_steps, options)
            _check_memory(cls, cfg["_kernel"], cfg["n_cells"], tg.n_steps, saves, modes,
                          time_arg="dt" if tg.is_uniform else "time_grid", extra=extra)
        except ValueError as exc:
            raise ValueError(f"{str(path)!r}: {exc}") from None

    saved = _checkpoint.read(path, check=fits)
    cfg = saved.config
    cls = schemes.get(cfg["scheme"])
    options = {} if cfg["tol"] is None else {"tol": cfg["tol"]}

    def rebuild():
        try:
            run = build_scheme(cls, saved.kernel, saved.grid, saved.time_grid, saved.state["c"].copy(),
                               backend=backend, **options)
        except (ValueError, TypeError, ArithmeticError) as exc:
            raise ValueError(f"{str(path)!r}: the run of checkpoint fields config.kernel, config.kernel_params, config.scheme "
                             f"and t cannot be rebuilt ({' '.join(str(exc).split())})") from None
        try:
            run.load_state(saved.state)  # read() derived the same shapes from the same description
        except ValueError:
            raise ValueError(f"{str(path)!r}: the saved state does not fit the rebuilt run") from None
        # at step 0 the loop saves the initial state itself; the rows are views (the loop copies them
        # into its own array and never writes to them), not copies the estimate above would not count
        snapshots = list(saved.snapshots) if saved.n > 0 else []
        return run, snapshots, saved.n

    run, snapshots, n_start = rebuild()
    every = checkpoint_every
    if every is None:
        every = cfg["every_steps"] if cfg["every_steps"] is not None else cfg["every_seconds"]
    if checkpoint is None:
        checkpoint = _checkpoint.Destination(path, **{k: cfg[k] for k in _checkpoint.EXTRA_ENTRIES if k in cfg})
    writer = _checkpoint.Writer(checkpoint, every, run, saved.saves)
    return integrator.integrate(run, saved.saves, snapshots=snapshots, n_start=n_start, wall_before=saved.wall,
                                progress=progress, checkpoint=writer, rebuild=rebuild)


def _time_grid_size(t_final, dt, time_grid) -> tuple[TimeGrid | None, float, int]:
    """``(time_grid, t_final, n_steps)``; ``time_grid`` is None when it is still to be built, uniform."""
    if time_grid is not None:
        if not isinstance(time_grid, TimeGrid):
            raise TypeError(f"time_grid must be a memdiff.TimeGrid, got {time_grid!r}")
        if t_final is not None or dt is not None:
            raise ValueError("give either t_final and dt, or time_grid, not both")
        return time_grid, time_grid.t_final, time_grid.n_steps
    if t_final is None or dt is None:
        raise ValueError("t_final and dt are required (or pass time_grid)")
    t_final, n_steps, _ = integrator.step_count(t_final, dt)
    return None, t_final, n_steps


#: What a run holds at its peak, estimated before anything is allocated (measured with tracemalloc,
#: 2 .. 10⁵ cells, 10 .. 2·10⁴ steps; tests/test_limits.py checks that the estimate covers the peak):
#: arrays of its step times (the grid's, the scheme's writable copy, one of step sizes) ...
TIME_COPIES = 3
#: ... of a direct-history scheme (gl, l1, product: also its weights; measured 7.3-7.6) ...
DIRECT_TIME_COPIES = 8
#: ... working fields of n_cells (the state, the tridiagonal factors, z, the initial field; measured 10-11) ...
FIELD_COPIES = 12
#: ... per saved field, besides its 8·n_cells bytes (the row's array object, list slot, step and time) ...
SAVE_OVERHEAD = 192
#: ... and the bookkeeping of any run (small arrays and Python objects).
FIXED_BYTES = 64 * 2**10


def _memory_modes(cls, kernel, scheme, tg, t_final: float, n_steps: int, options: dict) -> int:
    """How many memory modes per face the scheme keeps (at most); for ``soe``, after refusing a sum of
    exponentials that cannot be met or built (:func:`memdiff.quadrature.soe.check_soe_size`)."""
    if issubclass(cls, schemes.SOEScheme):
        check_soe_alpha(kernel, scheme)
        if n_steps < 2:
            return 0
        one_minus, tol = 1.0 - kernel.riemann_liouville.alpha, options.get("tol", cls.default_tol)
        dt_min = t_final / n_steps if tg is None else float(tg.steps.min())
        check_soe_size(one_minus, dt_min, t_final, tol)
        return soe_terms_bound(one_minus, dt_min, t_final, tol)
    if issubclass(cls, schemes.ExponentialScheme) and not cls.runs_time_change:
        es = kernel.exponential_sum()
        return MAX_TERMS if es is None else es.weights.size
    return 0


def _check_memory(cls, kernel, n_cells: int, n_steps: int, save_at, modes: int, time_arg: str, extra=None) -> None:
    """Refuse a run whose arrays cannot fit in :func:`memdiff.timegrid.memory_limit`, with the estimate
    by part and the argument behind the largest: saved fields (``save_at``), step times (``dt`` or
    ``time_grid``), a direct history (``scheme``), working fields (``grid``); ``extra`` adds parts
    (name: (bytes, what they are, argument, the way out); :func:`resume`: the checkpoint's arrays)."""
    n_saves = min(n_steps + 1, integrator.MAX_DEFAULT_SAVES if save_at is None else max(int(np.size(save_at)), 1))
    direct = issubclass(cls, (DirectScheme, schemes.L1Scheme))
    steps = 8.0 * (n_steps + 1)
    parts = {  # name: (bytes, what they are, argument, the way out)
        "saves": (n_saves * (8.0 * n_cells + SAVE_OVERHEAD), f"{n_saves} saved fields of {n_cells} cells",
                  "save_at" if save_at is not None else f"save_at (default: {n_saves} saves)", None),
        "time": ((DIRECT_TIME_COPIES if direct else TIME_COPIES) * steps,
                 f"the step times of {n_steps} steps ({DIRECT_TIME_COPIES if direct else TIME_COPIES} arrays of 8 bytes "
                 "a step)", time_arg, "use fewer steps" + (" (a larger dt)" if time_arg == "dt" else "")),
        "fields": (8.0 * n_cells * (FIELD_COPIES + modes) + FIXED_BYTES, f"the working fields of {n_cells} cells"
                   + (f" with at most {modes} memory modes" if modes else ""), "grid", "use fewer cells"),
    }
    if direct:
        parts["history"] = (steps * (n_cells - 1), f"the direct history of scheme {cls.name!r} (the face gradients of "
                            f"{n_steps + 1} steps on {n_cells} cells)", f"{time_arg}, scheme",
                            f"{faster_than_direct(kernel)}; or use fewer steps or cells")
    parts.update(extra or {})
    total = sum(p[0] for p in parts.values())
    largest = max(parts, key=lambda k: parts[k][0])
    argument, advice = parts[largest][2], parts[largest][3]
    if largest == "saves":
        rest = total - parts["saves"][0]
        advice = lambda limit: (f"save fewer times (at most {max(int((limit - rest) // (8.0 * n_cells + SAVE_OVERHEAD)), 0)} "
                                f"fields of {n_cells} cells fit) or use fewer cells")
    detail = "; ".join(f"{format_bytes(p[0])} for {p[1]}" for p in sorted(parts.values(), key=lambda p: -p[0]))
    check_memory(f"{argument}: this run", total, advice, detail=detail)


def _warn_if_ill_posed(kernel) -> None:
    """A kernel whose memory takes away more than its local part gives, D_loc + ∫K_reg < 0, has a
    negative long-time diffusivity: the continuum problem is then ill-posed (short waves grow
    without bound) and no scheme can converge. Checked for exponential sums, where the
    integral is exact. A kernel with a ``time_change`` has no constant local part to weigh: its
    diffusivity dθ/dt > 0 is well posed by the contract (θ strictly increasing)."""
    if time_changed(kernel):
        return
    es = kernel.exponential_sum()
    if es is None or es.weights.size == 0:
        return
    if np.any((es.rates == 0) & (es.weights != 0)):
        total = -np.inf if np.any(es.weights[es.rates == 0] < 0) else np.inf
    else:
        total = float(np.sum(es.weights / es.rates))
    d_long = kernel.local_diffusivity + total
    scale = abs(kernel.local_diffusivity) + (float(np.sum(np.abs(es.weights / es.rates))) if np.isfinite(total) else 0.0)
    if d_long < -1e-12 * scale:  # beyond rounding: Jeffreys with beta -> 0 gives D beta/(1+beta) - eps
        warnings.warn(f"kernel {kernel!r}: its long-time diffusivity D_loc + integral of K_reg = {d_long:.4g} is "
                      "negative, so the problem is ill-posed (anti-diffusion: fine-scale modes grow); "
                      "the solution will not converge as the grid is refined", RuntimeWarning, stacklevel=caller_stacklevel())
