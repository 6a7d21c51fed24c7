"""``memdiff info`` and ``memdiff msd``: what a run file holds."""

from __future__ import annotations

import argparse
import sys

from .._text import one_line

def info(args: argparse.Namespace) -> int:
    from ..io import load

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


def msd(args: argparse.Namespace) -> int:
    import warnings

    import numpy as np

    from ..analysis import fit_power_law, local_exponent, wall_time
    from ..io import load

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
