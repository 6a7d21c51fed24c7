"""The ``memdiff`` command line.

Bad arguments end with exit code 2 and a one-line message on stderr, never a
traceback.
"""

from __future__ import annotations

import argparse
import sys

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
