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
``--checkpoint`` was given, says how to resume, and exits with 130. Output into a pipe whose reader
has gone (``memdiff msd run.nc | head``) stops quietly with exit code 141, the shell's code for SIGPIPE.

``memdiff solve`` checks every option by name before any work (``_step_options``,
``_initial_field``, ``_save_times`` of ``memdiff.cli._solve``): ``--ell`` in (0, 1] and at least one cell wide;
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
import sys
from pathlib import Path

from .. import figures as _figures  # light: no matplotlib until a figure is drawn
from .._text import one_line, plain_text
from .._version import __version__
from . import _files, _fit, _solve
from ._common import Parser, failure

__all__ = ["main", "build_parser"]


#: the inputs of ``memdiff params``, with their units
_INPUTS = (("R", "R [m]"), ("L", "L [m] (half-length)"), ("omega", "omega [rad/s]"), ("phi", "phi [-]"),
           ("delta0", "delta0 [m]"), ("D", "D [m^2/s]"))


def _with_unit(key: str) -> str:
    """A summary key as printed: its unit in brackets, ``[-]`` for a pure number (keys without one)."""
    return key if "[" in key else f"{key} [-]"


def _cmd_params(args: argparse.Namespace) -> int:
    from ..params import TumblerParameters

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


FIGURES = _figures.FIGURES  # what `memdiff figures` writes


def _cmd_figures(args: argparse.Namespace) -> int:
    from ..figures import render

    render(args.out, fmt=args.format, quick=args.quick, report=lambda path, seconds: print(f"{path}  ({seconds:.1f} s)"))
    return 0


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
    from .. import kernels
    from ..kernels.registry import ALIASES, parameter_names

    names = kernels.available()
    width = max(len(n) for n in names) + 2
    for name in names:
        cls = kernels.get_class(name)
        params = ", ".join(_bounds(cls, p) for p in parameter_names(cls)) or "none"
        summary = _summary_line(cls)
        print(f"{name:<{width}s}{summary}" if summary else name)
        print(f"{'':<{width}s}parameters: {params}")
        also = [alias for alias, target in ALIASES.items() if target == name and alias not in names]
        if also:
            print(f"{'':<{width}s}also named: {', '.join(also)} (--kernel {also[0]})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="memdiff",
        description="Memory-integral diffusion of grains in a rotating tumbler: "
        "Fickian, Jeffreys and fractional models.",
    )
    parser.add_argument("--version", action="version", version=f"memdiff {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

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
    s.add_argument("--kernel", help="registry name, e.g. fickian, jeffreys, fractional (see 'memdiff kernels')")
    s.add_argument("--param", type=_solve.param, action="append", metavar="NAME=VALUE", help="kernel parameter, repeatable")
    s.add_argument("--bed", type=_solve.bed, metavar="LAW:NAME=VALUE,...", help=_solve.BED_HELP)
    s.add_argument("--t-final", type=float, help="the final time (a new run needs it)")
    steps = s.add_mutually_exclusive_group()
    steps.add_argument("--dt", type=float, help="uniform step (or --n-steps)")
    steps.add_argument("--n-steps", type=int, help="number of steps (or --dt); with --grading, "
                       "of a graded grid")
    s.add_argument("--grading", type=float, help="t_j = T (j/N)^r with --n-steps (default 1: uniform)")
    s.add_argument("--n-cells", type=int, help="finite-volume cells on [-L, L]")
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
    s.add_argument("--checkpoint-every", type=_solve.every, help="an integer counts steps, a decimal seconds (default 60.0)")
    s.add_argument("--resume", type=Path, metavar="CHECKPOINT", help="continue the run saved in CHECKPOINT, writing "
                   "the file it records (or --out)")
    s.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar (default: on when stdout is a terminal)")
    s.set_defaults(func=_solve.command)

    i = sub.add_parser("info", help="what is in a memdiff file", description="Describe a file written by 'memdiff solve'.")
    i.add_argument("path", type=Path, help="a file written by 'memdiff solve'")
    i.set_defaults(func=_files.info)

    m = sub.add_parser("msd", help="MSD, spreading, local exponent and a power-law fit from a file",
                       description="Table (or CSV) of the MSD (variance about the centroid), the spreading "
                       "(MSD - MSD at t = 0, the growth a tracer experiment measures) and the local exponent "
                       "of the spreading; with --fit, a power law fitted over a window.")
    m.add_argument("path", type=Path, help="a file written by 'memdiff solve'")
    m.add_argument("--fit", type=float, nargs=2, metavar=("T1", "T2"),
                   help="fit QUANTITY ~ t^gamma over T1 <= t <= T2 (at least 3 saved times)")
    m.add_argument("--quantity", choices=("spreading", "msd"), default="spreading",
                   help="what --fit fits (default: spreading)")
    m.add_argument("--csv", action="store_true",
                   help="comma-separated, with a header row; the fit is a final '#' line")
    m.set_defaults(func=_files.msd)

    fit = sub.add_parser(
        "fit", help="tracked grains (CSV) to a verdict: MSD and alpha2 fitted by every candidate model",
        description="Read tracked grains from a CSV file (one row per sighting: grain id, time, position; the "
        "earliest time is the tagging time, where every grain needs a row), compute the MSD and the non-Gaussian "
        "parameter alpha2 of the displacements with their joint covariance, fit each model to both, rank the "
        "models by BIC and test each for adequacy. Exits with 0 whether or not a model is adequate: the verdict "
        "says which.")
    fit.add_argument("path", type=Path, metavar="TRACKS.csv", help="one row per sighting: grain id, time, position")
    fit.add_argument("--columns", type=_fit.names(("GRAIN", "T", "Z")), default=("grain", "t", "z"),
                     metavar="GRAIN,T,Z", help="the header names of the grain id, time and position columns "
                     "(default grain,t,z)")
    fit.add_argument("--observer", choices=("mobile", "all"), default="mobile",
                     help="mobile: grains are seen only while in the flowing layer (default); all: every tagged "
                     "grain is seen at every time")
    fit.add_argument("--models", metavar="NAME,...", help="the candidate models (default "
                     "fickian,jeffreys,fractional,gaussian_anomalous)")
    fit.add_argument("--units", type=_fit.names(("LENGTH", "TIME")), default=("m", "s"), metavar="LENGTH,TIME",
                     help="the file's units, for the labels (default m,s; values are not converted)")
    fit.add_argument("--alpha", type=float, default=0.01, help="a model is adequate when its p-value is >= ALPHA "
                     "(default 0.01)")
    fit.add_argument("--seed", type=int, help="seed of the bootstrap over grains (default: random, and printed)")
    fit.add_argument("--json", action="store_true", help="one JSON object on stdout (NaN and inf as null)")
    fit.set_defaults(func=_fit.command)
    return parser


def _drop_stdout() -> None:
    """Point standard output at the null device, so that the interpreter's flush at exit finds no
    broken pipe to complain about (Python's documented recipe for SIGPIPE)."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no file descriptor (a test's StringIO): nothing to flush
        pass


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return args.func(args)
    except BrokenPipeError:  # the reader has gone (memdiff msd run.nc | head): stop quietly, like other tools
        _drop_stdout()
        return 141  # the shell's code for SIGPIPE (128 + 13)
    except (Exception, KeyboardInterrupt) as exc:
        outcome = failure(exc)
        if outcome is None:
            raise
        code, message = outcome
        print(f"memdiff {args.command}: {one_line(message)}", file=sys.stderr)
        return code

