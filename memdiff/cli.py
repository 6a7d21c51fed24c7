"""The ``memdiff`` command line.

Subcommands: ``params`` (a tumbler's numbers), ``figures``, ``kernels`` (the registry),
``solve`` (a run to a NetCDF file), ``info`` and ``msd`` (what a run file holds), and ``fit``
(tracked grains from a CSV file, :func:`memdiff.tracks.read_tracks`, to a verdict: their MSD and
α₂ with errors, every candidate model fitted to both by :func:`memdiff.fit.compare`, ranked by BIC
and tested for adequacy; ``--json`` for one machine-readable object).

Bad arguments end with exit code 2 and a one-line message on stderr, never a
traceback; a bad tracks file is named with its line or column. ``memdiff fit`` exits with 0
whether or not a model is adequate (its verdict says which), and its fits' warnings go to stderr
as one line each. A solution that became non-finite ends with exit code 1; Ctrl-C during
``memdiff solve`` stops at a step boundary, writes a final checkpoint when
``--checkpoint`` was given, says how to resume, and exits with 130.

``memdiff solve`` checks every option by name before any work (:func:`_step_options`,
:func:`_initial_field`, :func:`_save_times`): ``--ell`` in (0, 1] and at least one cell wide;
step times that neither overflow (j·t_final stays a double) nor fall below
:data:`MIN_STEP` (the first step of a ``--grading`` grid included); ``--n-saves`` >= 2. The band
(``--ic pulse``) is the cell average of the unit-area band |z| < ell·L and the Gaussian is
normalised on the grid, so either has mass 1 on any grid. Its warnings are one line each
("memdiff solve: warning: ..."), printed as they arise. Ctrl-C during the set-up (before the
first step: e.g. the O(N²) weights of ``l1``) or any other command is one line and exit code
130, like Ctrl-C during the steps.

A kernel with a bed residence-time law (``mobile_immobile``) takes it with ``--bed LAW:NAME=VALUE,...``
(a law of :mod:`memdiff.residence` by its numbers, e.g. ``gamma:shape=0.5,mean=0.05``) or ``--bed drum``
(the Khan & Morris drum's geometric law); files and checkpoints keep it, so ``info``, ``msd`` and
``--resume`` need nothing more.

``memdiff msd`` on a file with fewer than 3 saved times prints its table (the local exponent
column is then NaN) and one warning line saying why; the moments' own warnings (a field without
mass) are one line each too.
"""

from __future__ import annotations

import argparse
import math
import re
import shlex
import sys
from pathlib import Path

from ._text import one_line, plain_text
from ._version import __version__

__all__ = ["main", "build_parser"]


#: the inputs of ``memdiff params``, with their units
_INPUTS = (("R", "R [m]"), ("L", "L [m] (half-length)"), ("omega", "omega [rad/s]"), ("phi", "phi [-]"),
           ("delta0", "delta0 [m]"), ("D", "D [m^2/s]"))


def _with_unit(key: str) -> str:
    """A summary key as printed: its unit in brackets, ``[-]`` for a pure number (keys without one)."""
    return key if "[" in key else f"{key} [-]"


def _cmd_params(args: argparse.Namespace) -> int:
    from .params import TumblerParameters

    km = TumblerParameters.khan_morris_2005()
    values = {name: getattr(args, name) for name, _ in _INPUTS}
    p = TumblerParameters(**{k: (getattr(km, k) if v is None else v) for k, v in values.items()})
    source = "Khan & Morris (2005) example" if all(v is None for v in values.values()) else "given"
    derived = {_with_unit(key): value for key, value in p.summary().items()}
    width = max(len(label) for label in [*dict(_INPUTS).values(), *derived]) + 2
    print(f"Tumbler parameters ({source}; SI units):")
    for name, label in _INPUTS:
        print(f"  {label:<{width}s} {getattr(p, name):.6g}")
    print("Derived numbers (beta by Eq. (8), k by Eq. (9) as published, Da = D/(k L^2)):")
    for label, value in derived.items():
        print(f"  {label:<{width}s} {value:.6g}")
    return 0


from . import figures as _figures  # noqa: E402  (light: no matplotlib until a figure is drawn)

FIGURES = _figures.FIGURES  # what `memdiff figures` writes


def _cmd_figures(args: argparse.Namespace) -> int:
    from .figures import render

    render(args.out, fmt=args.format, quick=args.quick, report=lambda path, seconds: print(f"{path}  ({seconds:.1f} s)"))
    return 0


#: Any negative float literal: -1, -.5, -1e-3, -2.5E+4, -inf, -nan. argparse's own pattern
#: (``^-\d+$|^-\d*\.\d+$`` up to Python 3.12) misses exponents and inf, so ``--dt -1e-3`` was read
#: as an unknown option ("expected one argument") instead of reaching memdiff's range check.
_NEGATIVE_NUMBER = re.compile(r"^-(?:\d[\d_]*(?:\.[\d_]*)?|\.\d[\d_]*)(?:e[+-]?\d+)?$|^-(?:inf|infinity|nan)$",
                              re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """Bad arguments: one line on stderr, exit code 2. A negative number is always a value
    (no memdiff option looks like one), whatever its notation."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse consults this (private, but stable since Python 2.7) pattern before taking an
        # argument that starts with '-' as a value; there is no public hook for it
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"--param takes name=value, got {text!r}")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--param {name}: not a number: {value!r}") from None


#: ``--bed`` names: the bed laws a file can store, lower case, and ``drum`` (the Khan-Morris drum's own)
_BED_HELP = ("a bed residence-time law for a kernel that takes one (mobile_immobile): LAW:NAME=VALUE,... with LAW one "
             "of exponential (mean), gamma (shape, mean), deterministic (tau), mittagleffler (gamma, tau), "
             "temperedpowerlaw (gamma, tau, cutoff), tumblerbed (R, omega, phi, delta0); or drum, the geometric law "
             "of the Khan & Morris (2005) drum (memdiff params)")


def _bed(text: str):
    """``--bed LAW:NAME=VALUE,...`` (or ``drum``) as ``(law name, {name: value})``, checked for form
    here; the law itself is built (and its numbers checked) when the run is set up."""
    from ._filecheck import STORED_LAWS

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
    from . import residence

    name, values = spec
    if name == "drum":
        from .params import TumblerParameters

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


def _every(text: str) -> int | float:
    """``--checkpoint-every``: digits count steps, a decimal number seconds."""
    text = text.strip()
    if text.isdigit():
        return int(text)
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--checkpoint-every takes an integer (steps) or a decimal number "
                                         f"(seconds), got {text!r}") from None


def _summary_line(cls) -> str:
    """The first docstring line, unless it is the signature a dataclass writes for a class without one."""
    doc = (cls.__doc__ or "").strip()
    first = doc.splitlines()[0] if doc else ""
    return "" if first.startswith(f"{cls.__name__}(") else plain_text(first)


def _bounds(cls, name: str) -> str:
    import dataclasses

    types = {f.name: f.type for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else {}
    if "ResidenceLaw" in str(types.get(name, "")):
        return f"{name} (a bed law: --bed LAW:NAME=VALUE,...)"
    lo, hi = getattr(cls, "parameter_bounds", {}).get(name, (float("-inf"), float("inf")))
    if lo == float("-inf") and hi == float("inf"):
        return name
    if hi == float("inf"):
        return f"{name} > {lo:g}"
    if lo == float("-inf"):
        return f"{name} < {hi:g}"
    return f"{lo:g} < {name} < {hi:g}"


def _cmd_kernels(args: argparse.Namespace) -> int:
    from . import kernels
    from .kernels.registry import parameter_names

    names = kernels.available()
    width = max(len(n) for n in names) + 2
    for name in names:
        cls = kernels.get_class(name)
        params = ", ".join(_bounds(cls, p) for p in parameter_names(cls)) or "none"
        summary = _summary_line(cls)
        print(f"{name:<{width}s}{summary}" if summary else name)
        print(f"{'':<{width}s}parameters: {params}")
    return 0


#: options that define a new run (a resumed run takes them from its checkpoint)
_RUN_OPTIONS = ("kernel", "param", "bed", "t_final", "dt", "n_steps", "grading", "n_cells", "L", "ic", "ell", "scheme",
                "tol", "n_saves")


def _option(name: str) -> str:
    return f"--{name.replace('_', '-')}"


def _check_out(out: Path, checkpoint: Path | None = None) -> None:
    """Up front, not after the solve: ``out`` (and the ``checkpoint``, when given) can be written
    (each folder exists and takes a new file, neither is a directory) and they are two files."""
    import os

    from . import _validate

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
    from . import _validate, integrator
    from .timegrid import TimeGrid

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

    from .grid import MAX_CELLS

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

    from . import _validate
    from .timegrid import check_memory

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


class _Interrupted(KeyboardInterrupt):
    """Ctrl-C outside the steps, with the sentence the command line prints."""


def _interrupted(exc: KeyboardInterrupt) -> KeyboardInterrupt:
    """A KeyboardInterrupt out of :func:`memdiff.solve` or :func:`memdiff.resume`, as one sentence:
    before the steps (the set-up), or a second Ctrl-C while stepping (the first one stops at a step
    boundary: :class:`memdiff.SolveInterrupted`, passed through)."""
    from . import integrator
    from .errors import SolveInterrupted

    if isinstance(exc, SolveInterrupted):
        return exc
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code is integrator.run.__code__:
            return _Interrupted("interrupted again while stepping: stopped at once, without a final checkpoint")
        tb = tb.tb_next
    return _Interrupted("interrupted during set-up, before the first step; nothing was written")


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


def _cmd_solve(args: argparse.Namespace) -> int:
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

    from . import kernels
    from ._checkpoint import Destination
    from .grid import Grid
    from .solver import solve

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
    from ._checkpoint import Destination, read_config
    from .solver import resume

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


def _cmd_info(args: argparse.Namespace) -> int:
    from .io import load

    sol = load(args.path)
    print(f"{args.path}: memdiff solution, kernel {sol.kernel!r}, scheme {sol.scheme}")  # the file's kernel_repr
    print(f"  grid: {sol.grid.n_cells} cells on [-{sol.grid.L:g}, {sol.grid.L:g}]")
    uniform = "uniform" if sol.time_grid.is_uniform else f"graded (r = {sol.time_grid.grading:g})"
    print(f"  time: {sol.n_steps} steps to t = {sol.time_grid.t_final:g}, {uniform}, largest step {sol.dt:g}")
    print(f"  saved: {sol.t.size} times from {sol.t[0]:g} to {sol.t[-1]:g}; mass {sol.mass()[0]:.12g} -> {sol.mass()[-1]:.12g}")
    print(f"  written by memdiff {_written_by(args.path)}; solve took {sol.wall_time:.3f} s")
    return 0


def _written_by(path) -> str:
    """The ``memdiff_version`` the file records (not the installed version, which ``to_xarray`` of the
    loaded solution gave): an attribute no check reads, so shown as text of at most 40 printable
    characters, or ``an unknown version``. Only the header is read (the data are mapped, not read)."""
    from scipy.io import netcdf_file

    try:  # the file has just been loaded and checked; this line must not fail on the version alone
        with netcdf_file(path, "r", mmap=True) as f:
            version = f._attributes.get("memdiff_version")  # where memdiff._netcdf.read_netcdf3 reads them
        if isinstance(version, bytes):
            version = version.decode("utf-8", "replace")
    except Exception:
        version = None
    if not isinstance(version, str) or not version.isprintable() or not version.strip():
        return "an unknown version"
    version = version.strip()
    return version if len(version) <= 40 else version[:37] + "..."


def _check_fit_window(t, fit) -> None:
    """``--fit T1 T2``: positive, ordered, inside the saved times, at least 3 of them."""
    t1, t2 = fit
    if not (0 < t1 < float("inf") and 0 < t2 < float("inf")):
        raise ValueError(f"--fit: T1 and T2 must be finite numbers > 0, got {t1:g} and {t2:g}")
    if not t1 < t2:
        raise ValueError(f"--fit: T1 must be < T2, got {t1:g} and {t2:g}")
    if t1 < t[0] or t2 > t[-1] * (1 + 1e-12):
        raise ValueError(f"--fit: the window [{t1:g}, {t2:g}] must lie inside the saved times [{t[0]:g}, {t[-1]:g}]")
    n = int(((t >= t1) & (t <= t2)).sum())
    if n < 3:
        raise ValueError(f"--fit: the window [{t1:g}, {t2:g}] holds {n} saved time{'s' if n != 1 else ''}; "
                         f"at least 3 are needed ({t.size} saved from {t[0]:g} to {t[-1]:g})")


def _cmd_msd(args: argparse.Namespace) -> int:
    import warnings

    import numpy as np

    from .analysis import fit_power_law, local_exponent, wall_time
    from .io import load

    sol = load(args.path)
    if sol.t[0] != 0.0:
        raise ValueError(f"{str(args.path)!r}: the spreading needs the state at t = 0, and the first saved time is "
                         f"{sol.t[0]:g}")
    if args.fit:
        _check_fit_window(sol.t, args.fit)
    fit = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        msd, spreading = sol.msd(), sol.spreading()  # a field without mass warns, naming the rows
        expo = np.full(sol.t.size, np.nan)
        finite = np.isfinite(spreading)  # not where a row has no mass (warned above)
        if sol.t.size >= 3:
            if finite.any():
                expo[finite] = local_exponent(sol.t[finite], spreading[finite])
        else:
            warnings.warn(f"the local exponent needs at least 3 saved times; {str(args.path)!r} has {sol.t.size}, so its "
                          "column is nan", RuntimeWarning, stacklevel=1)
        if args.fit:
            t1, t2 = args.fit
            if args.quantity == "spreading":
                fit = sol.fit_spreading(t1, t2)  # warns when the window reaches the walls
            else:
                fit = fit_power_law(sol.t, msd, t_min=t1, t_max=t2)
                t_wall = wall_time(sol.t, spreading, L=sol.grid.L)
                if t_wall is not None and t_wall <= t2:
                    warnings.warn(f"the fit window [{t1:g}, {t2:g}] reaches the walls, which shape the curve from "
                                  f"t = {t_wall:.4g} on", RuntimeWarning, stacklevel=1)
    warned = list(dict.fromkeys(one_line(w.message) for w in caught
                                if not issubclass(w.category, (DeprecationWarning, PendingDeprecationWarning))))
    if args.csv:
        print("t,msd,spreading,local_exponent")
        for row in zip(sol.t, msd, spreading, expo):
            print("{:.10e},{:.10e},{:.10e},{:.6f}".format(*row))  # NaN prints as nan: numpy, pandas and csv read it
    else:
        print("msd: variance about the centroid; spreading: msd - msd(t=0); local exponent: d ln(spreading) / d ln t")
        print(f"{'t':>14s}  {'msd':>14s}  {'spreading':>14s}  {'local exponent':>14s}")
        for row in zip(sol.t, msd, spreading, expo):
            print("{:14.6e}  {:14.6e}  {:14.6e}  {:14.4f}".format(*row))
    if fit is not None:
        line = (f"fit of the {fit.quantity} over [{fit.t_min:g}, {fit.t_max:g}]: {fit.quantity} ~ t^gamma, "
                f"gamma = {fit.exponent:.4f} +- {fit.stderr:.4f}, prefactor {fit.prefactor:.6g}, {fit.n_points} points")
        print(("# " if args.csv else "") + line)
    for message in warned:
        print(f"memdiff msd: warning: {message}", file=sys.stderr)
    return 0


def _names(roles: tuple[str, ...]):
    """An argparse type: ``a,b,...`` as len(roles) non-empty names."""

    def parse(text: str) -> tuple[str, ...]:
        names = tuple(n.strip() for n in text.split(","))
        if len(names) != len(roles) or not all(names):
            raise argparse.ArgumentTypeError(f"takes {len(roles)} comma-separated names {','.join(roles)}, got {text!r}")
        return names

    return parse


#: the units of the fitted parameters, from the file's length L and time T ("" is dimensionless)
_PARAMETER_UNITS = {"D": "{L}^2/{T}", "k": "1/{T}", "beta": "", "D_alpha": "{L}^2/{T}^alpha", "K": "{L}^2/{T}^alpha",
                    "alpha": ""}


def _parameter_unit(name: str, units: tuple[str, str]) -> str | None:
    """``name``'s unit in the file's units, "" for a pure number, None for a parameter it does not know."""
    form = _PARAMETER_UNITS.get(name)
    return None if form is None else form.format(L=units[0], T=units[1])


def _fit_models(names) -> tuple[str, ...]:
    """``--models``, checked before the file is read: each name one that :func:`memdiff.fit.compare`
    can fit, none twice."""
    from . import kernels
    from .fit import CANDIDATES
    from .fit._models import resolve

    if names is None:
        return CANDIDATES
    names = tuple(n.strip() for n in names.split(","))
    if not all(names):
        raise ValueError(f"--models takes comma-separated model names, got {','.join(names)!r}")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"--models names {', '.join(map(repr, twice))} twice")
    for name in names:
        try:
            resolve(name)
        except ValueError as exc:
            if name in kernels.available():
                raise ValueError(f"--models: {exc}") from None
            fittable = []
            for other in kernels.available():
                try:
                    resolve(other)
                except ValueError:
                    continue
                fittable.append(other)
            allowed = [*CANDIDATES, *(k for k in fittable if k not in CANDIDATES)]
            raise ValueError(f"--models: unknown model {name!r}; choose from {', '.join(allowed)}") from None
    return names


def _finite(value):
    """``value`` for JSON: numpy numbers as Python ones, NaN and inf as None, containers walked."""
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _finite(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _fit_report(tracks, moments, comparison, args, seed) -> dict:
    """Everything ``memdiff fit --json`` prints, in plain Python types (NaN still in). A model's
    ``units`` maps each parameter to its unit in the file's units, "" for a pure number and None
    for a parameter whose dimension memdiff does not know."""
    adequate = set(comparison.adequate)
    models = {}
    for r, delta, weight in zip(comparison.results, comparison.delta, comparison.weights):
        models[r.model] = {
            "params": dict(r.params), "stderr": dict(r.stderr),
            "units": {n: _parameter_unit(n, args.units) for n in r.params},
            "chi2": r.chi2, "dof": r.dof, "p_value": r.p_value, "p_resolution": r.p_resolution,
            "p_method": r.p_method, "bic": r.bic,
            "delta": float(delta), "weight": float(weight), "adequate": r.model in adequate,
            "converged": bool(r.success),
        }
    return {
        "file": str(args.path), "columns": dict(zip(("grain", "t", "z"), args.columns)), "grains": tracks.n_grains,
        "t0": tracks.t0, "times": tracks.t, "n": moments.n, "msd": moments.msd, "msd_stderr": moments.msd_stderr,
        "alpha2": moments.alpha2, "alpha2_stderr": moments.alpha2_stderr, "observer": args.observer,
        "units": {"length": args.units[0], "time": args.units[1]}, "criterion": comparison.criterion,
        "alpha": comparison.alpha, "seed": seed, "ranking": list(comparison.ranking), "models": models,
        "adequate": list(comparison.adequate), "verdict": comparison.verdict,
    }


_OBSERVERS = {"mobile": "grains seen only while in the flowing layer", "all": "every tagged grain, at every time"}


def _cmd_fit(args: argparse.Namespace) -> int:
    import json
    import warnings

    import numpy as np

    models = _fit_models(args.models)
    if not 0.0 < args.alpha < 1.0:
        raise ValueError(f"--alpha must be a number in (0, 1), got {args.alpha:g}")
    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed must be an integer >= 0, got {args.seed}")
    from .fit import compare
    from .tracks import read_tracks

    seed = int(np.random.SeedSequence().entropy % 2**63) if args.seed is None else args.seed
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tracks = read_tracks(args.path, columns=args.columns)
        moments = tracks.moments(covariance=True)
        comparison = compare(tracks.t, moments, models=models, observer=args.observer, alpha=args.alpha, seed=seed)
    for message in dict.fromkeys(one_line(w.message) for w in caught):  # each model's fit warns alike: once
        print(f"memdiff fit: warning: {message}", file=sys.stderr)
    report = _fit_report(tracks, moments, comparison, args, seed)
    if args.json:
        print(json.dumps(_finite(report), allow_nan=False))
        return 0
    length, time = args.units
    t = tracks.t
    print(f"{args.path}: {tracks.n_grains} grains tagged at t0 = {tracks.t0:g} {time}, seen at {t.size} times after it; "
          f"window t - t0 = {t[0]:.4g} .. {t[-1]:.4g} {time}")
    print(f"observer: {args.observer} ({_OBSERVERS[args.observer]}); units: length {length}, time {time} "
          "(labels: values are not converted); bootstrap seed " + (f"{seed}" if args.seed is not None else
                                                                    f"{seed} (random; --seed {seed} repeats this run)"))
    print()
    print("moments of the displacements x(t) - x(t0), +- standard error:")
    print(f"{'t - t0 [' + time + ']':>14s}  {'seen':>6s}  {'MSD [' + length + '^2]':>14s}  {'+- s.e.':>10s}  "
          f"{'alpha2':>10s}  {'+- s.e.':>10s}")
    for row in zip(t, moments.n, moments.msd, moments.msd_stderr, moments.alpha2, moments.alpha2_stderr):
        print("{:14.6g}  {:6d}  {:14.6g}  {:10.3g}  {:10.4f}  {:10.3g}".format(*row))
    print()
    print(f"models fitted to MSD and alpha2 together, ranked by {comparison.criterion.upper()}:")
    print(comparison)
    print()
    print("parameters, +- standard error:")
    for name, model in report["models"].items():
        status = "adequate" if model["adequate"] else "not adequate"
        if not model["converged"]:
            status += "; the optimiser did not converge"
        print(f"  {name} ({status}):")
        width = max(len(p) for p in model["params"])
        for p, value in model["params"].items():
            unit = model["units"][p]
            tail = "" if unit is None else f"  {unit}" if unit else "  (dimensionless)"
            print(f"    {p:<{width}s} = {value:.6g} +- {model['stderr'][p]:.2g}{tail}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="memdiff",
        description="Memory-integral diffusion of grains in a rotating tumbler: "
        "Fickian, Jeffreys and fractional models.",
    )
    parser.add_argument("--version", action="version", version=f"memdiff {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser(
        "params",
        help="print beta, k, Da, D_F and the time scales of a tumbler",
        description="Print the dimensionless numbers of a tumbler. Unset options take the "
        "Khan & Morris (2005) example values (phi = 0.5 assumed).",
    )
    for name, unit in (
        ("R", "drum radius [m]"),
        ("L", "axial half-length [m]"),
        ("omega", "angular velocity [rad/s]"),
        ("phi", "fill fraction in (0, 1]"),
        ("delta0", "flowing-layer depth [m]"),
        ("D", "flowing-layer diffusivity [m^2/s]"),
    ):
        p.add_argument(f"--{name}", type=float, default=None, help=unit)
    p.set_defaults(func=_cmd_params)

    f = sub.add_parser(
        "figures",
        help="reproduce the paper's figures and the model comparisons",
        description="Render Fig. 2 as published and as the two-species model gives it, the kernels "
        "(Fig. 3), the MSD comparison and the apparent-exponent map.",
    )
    f.add_argument("--out", type=Path, default=Path("figures"), help="output directory (default ./figures)")
    f.add_argument("--format", choices=("png", "pdf"), default="png")
    f.add_argument("--quick", action="store_true", help="reduced resolution, seconds")
    f.set_defaults(func=_cmd_figures)

    k = sub.add_parser("kernels", help="list the registered kernels (built-in and plug-in)",
                       description="List the kernels of the registry, with their parameters.")
    k.set_defaults(func=_cmd_kernels)

    s = sub.add_parser("solve", help="solve the memory-flux equation and write a NetCDF file",
                       description="Solve with any registered kernel; the result is a self-describing NetCDF file.")
    s.add_argument("--kernel", help="registry name (see 'memdiff kernels')")
    s.add_argument("--param", type=_param, action="append", metavar="NAME=VALUE", help="kernel parameter, repeatable")
    s.add_argument("--bed", type=_bed, metavar="LAW:NAME=VALUE,...", help=_BED_HELP)
    s.add_argument("--t-final", type=float)
    steps = s.add_mutually_exclusive_group()
    steps.add_argument("--dt", type=float)
    steps.add_argument("--n-steps", type=int)
    s.add_argument("--grading", type=float, help="t_j = T (j/N)^r with --n-steps (default 1: uniform)")
    s.add_argument("--n-cells", type=int)
    s.add_argument("--L", type=float, help="half-length (default 1)")
    s.add_argument("--ic", choices=("pulse", "gaussian"), help="unit-area band (default; its cell averages) or Gaussian "
                   "(normalised on the grid): mass 1 on any grid")
    s.add_argument("--ell", type=float, help="band half-width (Gaussian width) as a fraction of L, in (0, 1] and at least "
                   "one cell wide (default 0.2)")
    s.add_argument("--scheme", help="exponential, gl, l1, soe, product or time_change (default: chosen for the kernel "
                   "and step count)")
    s.add_argument("--tol", type=float, default=None, help="SOE tolerance (scheme soe)")
    s.add_argument("--n-saves", type=int, default=None, help="evenly spaced saved times, >= 2; more than the steps saves "
                   "every step (default: up to 1001)")
    s.add_argument("--out", type=Path, help="the NetCDF file to write (with --resume, default: the file the checkpoint "
                   "records)")
    s.add_argument("--checkpoint", type=Path, help="write the solver state here (atomically) while running")
    s.add_argument("--checkpoint-every", type=_every, help="an integer counts steps, a decimal seconds (default 60.0)")
    s.add_argument("--resume", type=Path, metavar="CHECKPOINT", help="continue the run saved in CHECKPOINT, writing "
                   "the file it records (or --out)")
    s.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar (default: on when stdout is a terminal)")
    s.set_defaults(func=_cmd_solve)

    i = sub.add_parser("info", help="what is in a memdiff file", description="Describe a file written by 'memdiff solve'.")
    i.add_argument("path", type=Path)
    i.set_defaults(func=_cmd_info)

    m = sub.add_parser("msd", help="MSD, spreading, local exponent and a power-law fit from a file",
                       description="Table (or CSV) of the MSD (variance about the centroid), the spreading "
                       "(MSD - MSD at t = 0, the growth a tracer experiment measures) and the local exponent "
                       "of the spreading; with --fit, a power law fitted over a window.")
    m.add_argument("path", type=Path)
    m.add_argument("--fit", type=float, nargs=2, metavar=("T1", "T2"),
                   help="fit QUANTITY ~ t^gamma over T1 <= t <= T2 (at least 3 saved times)")
    m.add_argument("--quantity", choices=("spreading", "msd"), default="spreading",
                   help="what --fit fits (default: spreading)")
    m.add_argument("--csv", action="store_true",
                   help="comma-separated, with a header row; the fit is a final '#' line")
    m.set_defaults(func=_cmd_msd)

    fit = sub.add_parser(
        "fit", help="tracked grains (CSV) to a verdict: MSD and alpha2 fitted by every candidate model",
        description="Read tracked grains from a CSV file (one row per sighting: grain id, time, position; the "
        "earliest time is the tagging time, where every grain needs a row), compute the MSD and the non-Gaussian "
        "parameter alpha2 of the displacements with their joint covariance, fit each model to both, rank the "
        "models by BIC and test each for adequacy. Exits with 0 whether or not a model is adequate: the verdict "
        "says which.")
    fit.add_argument("path", type=Path, metavar="TRACKS.csv")
    fit.add_argument("--columns", type=_names(("GRAIN", "T", "Z")), default=("grain", "t", "z"),
                     metavar="GRAIN,T,Z", help="the header names of the grain id, time and position columns "
                     "(default grain,t,z)")
    fit.add_argument("--observer", choices=("mobile", "all"), default="mobile",
                     help="mobile: grains are seen only while in the flowing layer (default); all: every tagged "
                     "grain is seen at every time")
    fit.add_argument("--models", metavar="NAME,...", help="the candidate models (default "
                     "fickian,jeffreys,fractional,gaussian_anomalous)")
    fit.add_argument("--units", type=_names(("LENGTH", "TIME")), default=("m", "s"), metavar="LENGTH,TIME",
                     help="the file's units, for the labels (default m,s; values are not converted)")
    fit.add_argument("--alpha", type=float, default=0.01, help="a model is adequate when its p-value is >= ALPHA "
                     "(default 0.01)")
    fit.add_argument("--seed", type=int, help="seed of the bootstrap over grains (default: random, and printed)")
    fit.add_argument("--json", action="store_true", help="one JSON object on stdout (NaN and inf as null)")
    fit.set_defaults(func=_cmd_fit)
    return parser


def _failure(exc: BaseException) -> tuple[int, str] | None:
    """Exit code and message for an exception the command line reports in one line, else None."""
    from .errors import NonFiniteStateError, SolveInterrupted  # a leaf module: no numba

    if isinstance(exc, SolveInterrupted):
        tail = "" if exc.checkpoint is None else f"; continue with: memdiff solve --resume {shlex.quote(str(exc.checkpoint))}"
        return 130, f"{exc}{tail}"
    if isinstance(exc, _Interrupted):
        return 130, str(exc)
    if isinstance(exc, KeyboardInterrupt):  # Ctrl-C anywhere else: one line, the shell's code for SIGINT
        return 130, "interrupted"
    if isinstance(exc, NonFiniteStateError):
        return 1, f"error: {exc}"
    if isinstance(exc, (ValueError, TypeError, ImportError, OSError)):
        return 2, f"error: {exc}"
    if isinstance(exc, ArithmeticError):  # an overflow deep in a kernel's set-up, from odd arguments: one line too
        return 2, f"error: {type(exc).__name__}: {exc}"
    if isinstance(exc, MemoryError):
        return 2, "error: not enough memory for this run (fewer cells, steps or saves?)"
    return None


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return args.func(args)
    except (Exception, KeyboardInterrupt) as exc:
        failure = _failure(exc)
        if failure is None:
            raise
        code, message = failure
        print(f"memdiff {args.command}: {one_line(message)}", file=sys.stderr)
        return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
