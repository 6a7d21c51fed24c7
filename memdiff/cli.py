"""The ``memdiff`` command line.

Bad arguments end with exit code 2 and a one-line message on stderr, never a
traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ._version import __version__
from .params import TumblerParameters

__all__ = ["main", "build_parser"]


def _cmd_params(args: argparse.Namespace) -> int:
    km = TumblerParameters.khan_morris_2005()
    values = {name: getattr(args, name) for name in ("R", "L", "omega", "phi", "delta0", "D")}
    p = TumblerParameters(**{k: (getattr(km, k) if v is None else v) for k, v in values.items()})
    source = "Khan & Morris (2005) example" if all(v is None for v in values.values()) else "given"
    print(f"Tumbler parameters ({source}; SI units, phi = {p.phi:g}):")
    for name in ("R", "L", "omega", "phi", "delta0", "D"):
        print(f"  {name:<22s} {getattr(p, name):.6g}")
    print("Derived numbers (Eq. beta, Eq. k as published, Da = D/(k L^2)):")
    for name, value in p.summary().items():
        print(f"  {name:<22s} {value:.6g}")
    return 0


FIGURES = ("fig2_published", "fig2_consistent", "fig3_kernels", "fig4_msd", "fig5_apparent_exponent")


def _figure_dir() -> Path:
    here = Path(__file__).resolve().parents[1] / "paper_figs"
    if not (here / "fig2_published.py").exists():
        raise ValueError(f"the figure scripts are not next to this installation ({here}); "
                         "run from a source checkout installed with 'pip install -e .'")
    return here


def _cmd_figures(args: argparse.Namespace) -> int:
    import importlib

    folder = _figure_dir()
    sys.path.insert(0, str(folder))
    try:
        for name in FIGURES:
            t0 = time.perf_counter()
            module = importlib.import_module(name)
            path = module.main(["--out", str(args.out), "--format", args.format] + (["--quick"] if args.quick else []))
            print(f"{path}  ({time.perf_counter() - t0:.1f} s)")
    finally:
        sys.path.remove(str(folder))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="memdiff",
        description="Memory-integral diffusion of grains in a rotating tumbler: "
        "Fickian, Jeffreys and fractional models.",
    )
    parser.add_argument("--version", action="version", version=f"memdiff {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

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
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return args.func(args)
    except (ValueError, TypeError) as exc:
        print(f"memdiff {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
