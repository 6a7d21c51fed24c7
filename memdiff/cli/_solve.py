"""``memdiff solve``: a new run from its options, each checked by name before any work, or a resumed one
from its checkpoint; the argparse types of its options."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .._text import one_line
from ._common import Interrupted


def param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"--param takes name=value, got {text!r}")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--param {name}: not a number: {value!r}") from None


#: ``--bed`` names: the bed laws a file can store, lower case, and ``drum`` (the Khan-Morris drum's own)
BED_HELP = ("a bed residence-time law for a kernel that takes one (mobile_immobile): LAW:NAME=VALUE,... with LAW one "
            "of exponential (mean), gamma (shape, mean), deterministic (tau), mittagleffler (gamma, tau), "
            "temperedpowerlaw (gamma, tau, cutoff), tumblerbed (R, omega, phi, delta0); or drum, the geometric law "
            "of the Khan & Morris (2005) drum (memdiff params)")


def bed(text: str):
    """``--bed LAW:NAME=VALUE,...`` (or ``drum``) as ``(law name, {name: value})``, checked for form
    here; the law itself is built (and its numbers checked) when the run is set up."""
    from .._filecheck import STORED_LAWS

    law, _, rest = text.strip().partition(":")
    names = {n.lower(): n for n in STORED_LAWS}
    if law.lower() == "drum" and not rest:
        return "drum", {}
    if law.lower() not in names:
        raise argparse.ArgumentTypeError(f"--bed takes LAW:NAME=VALUE,... with LAW one of {', '.join(names)} (or "
                                         f"drum), got {text!r}")
    values = {}
    for item in filter(None, (i.strip() for i in rest.split(","))):
        name, sep, value = item.partition("=")
        try:
            number = float(value) if sep and name else None
        except ValueError:
            number = None
        if number is None:
            raise argparse.ArgumentTypeError(f"--bed {law}: takes NAME=VALUE numbers separated by commas, got {item!r}")
        if name in values:
            raise argparse.ArgumentTypeError(f"--bed {law}: {name} is given twice")
        values[name.strip()] = number
    return names[law.lower()], values


def _bed_law(spec):
    """The :mod:`memdiff.residence` law of a parsed ``--bed``, or a ValueError naming ``--bed``."""
    from .. import residence

    name, values = spec
    if name == "drum":
        from ..params import TumblerParameters

        return residence.TumblerBed.from_parameters(TumblerParameters.khan_morris_2005())
    import dataclasses

    cls = getattr(residence, name)
    takes = [f.name for f in dataclasses.fields(cls) if f.init]
    missing = [n for n in takes if n not in values]
    unknown = [n for n in values if n not in takes]
    if missing or unknown:
        problems = ([f"missing: {', '.join(missing)}"] if missing else []) + (
            [f"unknown: {', '.join(unknown)}"] if unknown else [])
        raise ValueError(f"--bed {name.lower()} takes {', '.join(takes)}; {'; '.join(problems)}")
    try:
        return cls(**values)
    except (TypeError, ValueError, ArithmeticError) as exc:
        raise ValueError(f"--bed {name.lower()}: {exc}") from None


def every(text: str) -> int | float:
    """``--checkpoint-every``: digits count steps, a decimal number seconds."""
    text = text.strip()
    if text.isdigit():
        return int(text)
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--checkpoint-every takes an integer (steps) or a decimal number "
                                         f"(seconds), got {text!r}") from None


#: options that define a new run (a resumed run takes them from its checkpoint)
_RUN_OPTIONS = ("kernel", "param", "bed", "t_final", "dt", "n_steps", "grading", "n_cells", "L", "ic", "ell", "scheme",
                "tol", "n_saves")


def _option(name: str) -> str:
    return f"--{name.replace('_', '-')}"


def _check_out(out: Path, checkpoint: Path | None = None) -> None:
    """Up front, not after the solve: ``out`` (and the ``checkpoint``, when given) can be written
    (each folder exists and takes a new file, neither is a directory) and they are two files."""
    import os

    from .. import _validate

    _validate.writable_file("--out", out)
    if checkpoint is not None:
        _validate.writable_file("--checkpoint", checkpoint)
        if os.path.realpath(out) == os.path.realpath(checkpoint):
            raise ValueError(f"--checkpoint and --out name the same file {str(out)!r}; the checkpoint needs its own")


#: the smallest step ``memdiff solve`` takes: measured, every scheme at t_final/dt = 10 and 1000 gives
#: the numbers of t_final = 1 (rates scaled) to 3e-15 down to steps of 1e-306; at 1e-308 the
#: exponential scheme divides by zero and soe overflows. 1e-300 leaves a margin of 1e6
MIN_STEP = 1e-300
_DBL_MAX = sys.float_info.max


def _step_options(args: argparse.Namespace):
    """``(keywords for solve, n_steps)`` from --t-final, --dt or --n-steps, --grading: each checked by
    name, and the step times they make neither overflow nor fall below :data:`MIN_STEP`."""
    from .. import _validate, integrator
    from ..timegrid import TimeGrid

    if args.n_steps is None:
        if args.grading is not None and args.grading != 1.0:
            raise ValueError("--grading needs --n-steps (a graded grid is defined by its number of steps)")
        t_final, n_steps, _ = integrator.step_count(args.t_final, args.dt)
        grading = 1.0
    else:
        t_final = _validate.positive("t_final", args.t_final)
        n_steps = _validate.positive_int("n_steps", args.n_steps)
        grading = 1.0 if args.grading is None else _validate.real_scalar("--grading", args.grading)
        if not grading >= 1.0:
            raise ValueError(f"--grading must be a finite number >= 1, got {args.grading!r}")
    steps = f"{n_steps} step{'s' if n_steps != 1 else ''}"
    if grading == 1.0 and not t_final * n_steps <= _DBL_MAX:  # TimeGrid.uniform forms j * t_final, j <= n_steps
        raise ValueError(f"--t-final {t_final:g} with {steps}: the step times j t_final / n_steps overflow (j t_final "
                         f"must stay below {_DBL_MAX:.4g}); use --t-final <= {_DBL_MAX / n_steps:.4g} or rescale time")
    # the first step is the smallest (t_j = T (j/N)^r, r >= 1); in logarithms, where it underflows
    log_first = math.log10(t_final) - grading * math.log10(n_steps)
    if log_first < math.log10(MIN_STEP):
        first = f"{10.0 ** log_first:.3g}" if log_first > -300 else (
            f"1e{math.floor(log_first)}" if log_first > -1e6 else f"10^({log_first:.3g})")
        r_max = (math.log10(t_final) - math.log10(MIN_STEP)) / math.log10(n_steps) if n_steps > 1 else math.inf
        rescale = "rescale time (the model is invariant under t -> t/T with its rates times T)"
        if grading == 1.0 or r_max < 1.0:
            what = "t_final / n_steps" if grading == 1.0 else f"t_final (1/n_steps)^grading (grading {grading:g})"
            raise ValueError(f"--t-final {t_final:g} with {steps}: the {'' if grading == 1.0 else 'first '}step {what} = "
                             f"{first} is below {MIN_STEP:g}, where products of times and rates underflow; {rescale}")
        raise ValueError(f"--grading {grading:g} with --n-steps {n_steps} and --t-final {t_final:g}: the first step "
                         f"t_final (1/n_steps)^grading = {first} is below {MIN_STEP:g}, where the step times underflow; "
                         f"use --grading <= {math.floor(r_max * 1e4) / 1e4:g}")
    if args.n_steps is None:
        return dict(t_final=args.t_final, dt=args.dt), n_steps
    return dict(time_grid=TimeGrid.graded(t_final, n_steps, grading)), n_steps


def _initial_field(ic: str | None, ell: float | None, grid):
    """The band (cell averages of the unit-area band |z| < ell L) or the Gaussian of width ell L
    (normalised on the grid): mass 1 on any grid. ``--ell`` in (0, 1], and at least one cell wide."""
    import numpy as np

    from ..grid import MAX_CELLS

    pulse = ic in (None, "pulse")
    what = "band" if pulse else "Gaussian"
    ell = 0.2 if ell is None else ell
    if not 0.0 < ell <= 1.0:
        raise ValueError(f"--ell must be a finite number in (0, 1] (the {what}'s {'half-width' if pulse else 'width'} as a "
                         f"fraction of L), got {ell!r}")
    if ell * grid.n_cells < 1.0 - 1e-12:  # 2 ell L < dz: the field would be a cell or two wider than asked
        need = 1.0 / ell  # inf for a subnormal ell
        if need > MAX_CELLS:
            raise ValueError(f"--ell {ell:g}: a {what} narrower than one cell; one cell this narrow needs {need:.3g} cells, "
                             f"more than the {MAX_CELLS:.0e} a grid may have: use --ell >= {1.0 / MAX_CELLS:g}")
        need = math.ceil(need - 1e-9)
        raise ValueError(f"--ell {ell:g} with --n-cells {grid.n_cells}: the {what} (2 ell L = {2.0 * ell * grid.L:g}) is "
                         f"narrower than one cell (dz = {grid.dz:g}); use --n-cells >= {need} or --ell >= "
                         f"{1.0 / grid.n_cells:g}")
    half = ell * grid.L
    if pulse:
        lo, hi = grid.edges[:-1], grid.edges[1:]
        weight = np.clip(np.minimum(hi, half) - np.maximum(lo, -half), 0.0, None)
        weight[(lo >= -half) & (hi <= half)] = grid.dz  # whole cells: equal values, bit for bit
        weight[weight < 1e-9 * grid.dz] = 0.0  # slivers of rounding where an edge meets a face
    else:
        weight = np.exp(-0.5 * (grid.z / half) ** 2)
    return weight / (weight.sum() * grid.dz)


def _save_times(n_saves: int | None, step_options: dict, n_steps: int, n_cells: int):
    """``save_at`` for --n-saves: evenly spaced times from 0 to t_final (they snap to step times);
    more than the steps save every step."""
    import numpy as np

    from .. import _validate
    from ..timegrid import check_memory

    if n_saves is None:
        return None
    if isinstance(n_saves, bool) or not isinstance(n_saves, int) or n_saves < 2:
        raise ValueError(f"--n-saves must be an integer >= 2 (t = 0 and t_final are always saved), got {n_saves!r}")
    tg = step_options.get("time_grid")
    if n_saves > n_steps:  # every step
        if tg is not None:
            return tg.t
        n_saves = n_steps + 1
    check_memory(f"--n-saves {n_saves}", 8.0 * n_saves * (n_cells + 1), "save fewer times",
                 detail=f"{n_saves} saved fields of {n_cells} cells")
    t_final = _validate.positive("t_final", step_options.get("t_final", tg.t_final if tg is not None else None))
    return np.linspace(0.0, t_final, n_saves)


def _interrupted(exc: KeyboardInterrupt) -> KeyboardInterrupt:
    """A KeyboardInterrupt out of :func:`memdiff.solve` or :func:`memdiff.resume`, as one sentence:
    before the steps (the set-up), or a second Ctrl-C while stepping (the first one stops at a step
    boundary: :class:`memdiff.SolveInterrupted`, passed through)."""
    from .. import integrator
    from ..errors import SolveInterrupted

    if isinstance(exc, SolveInterrupted):
        return exc
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code is integrator.run.__code__:
            return Interrupted("interrupted again while stepping: stopped at once, without a final checkpoint")
        tb = tb.tb_next
    return Interrupted("interrupted during set-up, before the first step; nothing was written")


class _OneLineWarnings:
    """Within it, each warning is printed at once as one line "memdiff CMD: warning: ..." on stderr
    (once per text), not in Python's two-line format with a source line."""

    def __init__(self, command: str):
        import warnings

        self._command, self._seen = command, set()
        self._context = warnings.catch_warnings()

    def _show(self, message, category, filename, lineno, file=None, line=None):
        text = one_line(message)
        if text not in self._seen:
            self._seen.add(text)
            print(f"memdiff {self._command}: warning: {text}", file=sys.stderr)

    def __enter__(self):
        import warnings

        self._context.__enter__()
        warnings.showwarning = self._show
        return self

    def __exit__(self, *exc):
        return self._context.__exit__(*exc)


def command(args: argparse.Namespace) -> int:
    progress = sys.stdout.isatty() if args.progress is None else args.progress
    if args.resume is not None:
        return _resume(args, progress)
    missing = [_option(n) for n in ("kernel", "t_final", "n_cells", "out") if getattr(args, n) is None]
    if args.dt is None and args.n_steps is None:
        missing.append("--dt or --n-steps")
    if missing:
        raise ValueError(f"a new run needs {', '.join(missing)} (or --resume CHECKPOINT to continue a saved one)")
    if args.checkpoint is None and args.checkpoint_every is not None:
        raise ValueError("--checkpoint-every needs --checkpoint (the file to write)")
    _check_out(args.out, args.checkpoint)

    from .. import kernels
    from .._checkpoint import Destination
    from ..grid import Grid
    from ..solver import solve

    params = {}
    for name, value in args.param or []:
        if name in params:
            raise ValueError(f"--param {name} is given twice ({params[name]:g} and {value:g})")
        params[name] = value
    if args.bed is not None:
        if "bed" in params:
            raise ValueError("--param bed: a bed law is given with --bed LAW:NAME=VALUE,..., not as a number")
        params["bed"] = _bed_law(args.bed)
    with _OneLineWarnings("solve"):
        try:
            try:
                kernel = kernels.get(args.kernel, **params)
            except TypeError as exc:  # a missing or unknown parameter
                bed = "; a bed law with --bed" if "bed" in str(exc) else ""
                raise TypeError(f"{exc} (give them with --param NAME=VALUE{bed})") from None
            kw, n_steps = _step_options(args)
            grid = Grid(args.n_cells, L=1.0 if args.L is None else args.L)
            c0 = _initial_field(args.ic, args.ell, grid)
            save_at = _save_times(args.n_saves, kw, n_steps, grid.n_cells)
            # the checkpoint remembers where the result goes, so that --resume needs nothing else
            checkpoint = None if args.checkpoint is None else Destination(args.checkpoint, out=args.out.resolve())
            sol = solve(kernel, grid, c0, scheme=args.scheme, save_at=save_at, progress=progress, tol=args.tol,
                        checkpoint=checkpoint, checkpoint_every=args.checkpoint_every, **kw)
        except KeyboardInterrupt as exc:
            raise _interrupted(exc) from None
    path = sol.save(args.out)
    chosen = " (automatic choice)" if args.scheme is None else ""
    print(f"{path}: {sol.c.shape[0]} saved times, {sol.n_steps} steps, scheme {sol.scheme}{chosen}, {sol.wall_time:.2f} s")
    return 0


def _resume(args: argparse.Namespace, progress: bool) -> int:
    from .._checkpoint import Destination, read_config
    from ..solver import resume

    given = [_option(n) for n in _RUN_OPTIONS if getattr(args, n) is not None]
    if given:
        raise ValueError(f"--resume takes the run from its checkpoint: drop {', '.join(given)}")
    config = read_config(args.resume)
    out = args.out
    if out is None:
        if "out" not in config:
            raise ValueError(f"the checkpoint {str(args.resume)!r} does not record an output file (it was written by the "
                             "Python API or an older memdiff); give --out")
        out = Path(config["out"])
    _check_out(out, args.resume if args.checkpoint is None else args.checkpoint)
    checkpoint = Destination(args.resume if args.checkpoint is None else args.checkpoint, out=out.resolve())
    with _OneLineWarnings("solve"):
        try:
            sol = resume(args.resume, checkpoint=checkpoint, checkpoint_every=args.checkpoint_every, progress=progress)
        except KeyboardInterrupt as exc:
            raise _interrupted(exc) from None
    path = sol.save(out)
    print(f"{path}: resumed from {args.resume}; {sol.c.shape[0]} saved times, {sol.n_steps} steps, scheme {sol.scheme}")
    return 0
