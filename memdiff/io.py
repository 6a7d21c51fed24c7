"""Self-describing files: a :class:`~memdiff.Solution` as an ``xarray.Dataset`` and as NetCDF.

The file holds the saved fields ``c(t, z)``, every step time of the run, and attributes
that record the kernel (registry name and parameters), the scheme, the grid, the memdiff
version and the creation time, and a SHA-256 digest of the variables and of the attributes that
describe the run (``data_sha256``), so :func:`load` rebuilds an equal ``Solution`` (arrays
bit-identical, kernel re-created from the registry) or says what changed. Files are NetCDF 3 with
64-bit offsets, written and read by :class:`scipy.io.netcdf_file` (the writer of xarray's
``scipy`` engine: no extra binary dependency, and no xarray import, which would cost every
``memdiff info`` a second or more), and written atomically: a temporary file in the same folder is
renamed over the target only once complete. ``xarray.open_dataset(path)`` reads them as it reads
its own; :func:`to_xarray` gives the same dataset without a file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._filecheck import Fields, quote
from ._netcdf import (DIGEST, DIGESTED_VARIABLES, FORMAT, MAX_PARAMS_CHARS, digest, read_netcdf3, save,
                      to_xarray, xarray_module)
from .solution import Solution
from .timegrid import TimeGrid

__all__ = ["to_xarray", "save", "load", "FORMAT", "xarray_module"]

#: the first bytes of a NetCDF 3 file (classic, 64-bit offsets, 64-bit data) and of HDF5 (NetCDF 4)
_NETCDF3 = (b"CDF\x01", b"CDF\x02", b"CDF\x05")
_HDF5 = b"\x89HDF\r\n\x1a\n"


def _check_signature(path: Path) -> None:
    """One clear sentence for a path that is not a NetCDF 3 file at all, before xarray or scipy
    (whose messages name their internals) look at it."""
    if path.is_dir():
        raise ValueError(f"path: {str(path)!r} is a directory, not a memdiff file")
    if not path.is_file():
        raise ValueError(f"path: no file at {str(path)!r}")
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except OSError as exc:
        raise OSError(exc.errno, f"path: cannot read {str(path)!r} ({exc.strerror or exc})") from None
    if not head:
        raise ValueError(f"{str(path)!r} is not a readable memdiff file (it is empty)")
    if head.startswith(_HDF5):
        raise ValueError(f"{str(path)!r} is not a readable memdiff file (NetCDF-4/HDF5; memdiff writes NetCDF 3)")
    if not head.startswith(_NETCDF3):
        raise ValueError(f"{str(path)!r} is not a readable memdiff file (not NetCDF: no NetCDF signature at its start)")


def load(path) -> Solution:
    """Read a file written by :func:`save` back into an equal :class:`Solution`.

    A file is input: every attribute and variable is checked against the others before the
    solution is built (kernel and scheme registered and compatible, the grid from ``n_cells``
    and ``L`` matching ``z`` and the width of ``c``, finite increasing step times with
    ``n_steps`` and ``dt`` agreeing, saved times among them, ``c`` finite of shape
    ``(n_t, n_cells)``, every attribute present); a ``ValueError`` of one line names the first
    field that is wrong, and a file that is no readable NetCDF (truncated, damaged) is named by
    its path. Last, the ``data_sha256`` digest recorded with the data must be the digest of what
    the file now holds (:func:`memdiff._netcdf.digest`): a datum one ulp off, or another valid
    scheme or parameter, is refused as "changed after writing". Files written before memdiff
    recorded a digest (no ``data_sha256`` attribute) load as before, with every other check.
    """
    path = Path(path)
    _check_signature(path)
    try:
        attrs, all_arrays = read_netcdf3(path)
        arrays = {name: all_arrays[name] for name in _VARIABLES if name in all_arrays}
    except Exception as exc:  # a damaged header can fail anywhere in scipy's parser (IndexError, struct.error, ...)
        reason = (" ".join(str(exc).split()) or type(exc).__name__)[:200]  # scipy's messages span lines
        raise ValueError(f"{str(path)!r} is not a readable memdiff file (damaged NetCDF: {reason})") from None
    if not isinstance(attrs.get("memdiff_format"), str) or attrs["memdiff_format"] != FORMAT:
        raise ValueError(f"{str(path)!r} is not a memdiff solution file (no {FORMAT!r} format attribute)")
    return _solution(path, attrs, arrays)


#: the variables of a solution file and their dimensions
_VARIABLES = {"c": ("t", "z"), "t": ("t",), "z": ("z",), "step_times": ("step",)}


def _solution(path: Path, attrs: dict, arrays: dict) -> Solution:
    """The :class:`Solution` a file's attributes and arrays describe, each checked against the others."""
    from . import kernels, schemes
    from .timegrid import MAX_STEPS

    a = Fields(f"{str(path)!r}: file attribute")
    v = Fields(f"{str(path)!r}: file variable")
    for name, dims in _VARIABLES.items():
        if name not in arrays:
            raise v.error(name, "present", "no such variable")
        if arrays[name][0] != dims:
            raise v.error(name, f"of dimensions {dims}", f"{arrays[name][0]}")

    def attr(key):
        if key not in attrs:
            raise a.error(key, "present", "no such attribute")
        return attrs[key]

    name = a.text("kernel", attr("kernel"))
    try:
        kernels.get_class(name)
    except ValueError:
        raise a.error("kernel", f"a registered kernel ({', '.join(kernels.available())})",
                      f"{quote(name)} (is the package that provides it installed?)") from None
    params_text = attr("kernel_params")
    params = a.table("kernel_params", params_text, max_chars=MAX_PARAMS_CHARS)
    try:
        kernel = kernels.get(name, **params)
    except (TypeError, ValueError, ArithmeticError) as exc:
        raise a.error("kernel_params", f"parameters that kernel {name!r} accepts", f"{quote(params)} ({exc})") from None
    scheme = a.text("scheme", attr("scheme"), schemes.available())
    if scheme not in schemes.available(kernel):
        a.fail("scheme", f"a scheme for kernel {name!r} ({', '.join(schemes.available(kernel))})", scheme)
    grid = a.cells("n_cells", attr("n_cells"), "L", attr("L"), width=arrays["z"][1].size, width_name="z")
    step_times = v.step_times("step_times", arrays["step_times"][1], max_steps=MAX_STEPS)
    n_steps = a.integer("n_steps", attr("n_steps"), 1)
    if n_steps != step_times.size - 1:
        a.fail("n_steps", f"len(step_times) - 1 = {step_times.size - 1}", attrs.get("n_steps"))
    grading = a.real("grading", attr("grading"), lo=1.0)
    uniform = a.integer("time_grid_uniform", attr("time_grid_uniform"), 0, 1)
    try:
        time_grid = TimeGrid(step_times, grading=grading, equal_steps=bool(uniform))
    except ValueError as exc:
        raise a.error("time_grid_uniform", "0 for step times that are not equal to rounding", f"1 ({exc})") from None
    if scheme in ("gl", "product") and not time_grid.is_uniform:
        a.fail("time_grid_uniform", f"1 for scheme {scheme!r} (uniform-only)", uniform)
    largest = float(time_grid.steps.max())
    dt = a.real("dt", attr("dt"), lo=0.0, lo_open=True)
    if abs(dt - largest) > 1e-9 * largest:
        a.fail("dt", f"the largest step of step_times, {largest!r}", attrs.get("dt"))
    wall_time = a.real("wall_time", attr("wall_time"), lo=0.0)
    tol = None
    if scheme == "soe" or ("tol" in attrs and "tol" in schemes.get(scheme).options):
        # soe always records its tolerance; a scheme with a tol option records it when it used one
        # (exponential with a sum fitted to a kernel without an exact one)
        tol = a.real("tol", attr("tol"), lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    elif "tol" in attrs:
        a.fail("tol", f"absent for scheme {scheme!r} (it takes no tolerance)", attrs["tol"])
    z = v.array("z", arrays["z"][1], shape=(grid.n_cells,), rule=f"(n_cells,) = ({grid.n_cells},)")
    if np.any(np.abs(z - grid.z) > 1e-9 * grid.dz):
        i = int(np.argmax(np.abs(z - grid.z)))
        raise v.error("z", f"the centres of {grid.n_cells} cells on [-L, L] = [-{grid.L:g}, {grid.L:g}]",
                      f"{float(z[i])!r} where the centre is {float(grid.z[i])!r}")
    v.kind("t", arrays["t"][1], np.float64)
    t = v.array("t", arrays["t"][1], shape=arrays["t"][1].shape)
    if t.size == 0:
        raise v.error("t", "at least one saved time", "none")
    v.increasing("t", t)
    if not np.all(np.isin(t, step_times)):
        v.fail("t", "saved times that are step times (of step_times)", t[~np.isin(t, step_times)][0])
    c = v.array("c", arrays["c"][1], shape=(t.size, grid.n_cells), rule=f"(len(t), n_cells) = ({t.size}, {grid.n_cells})")
    if DIGEST in attrs:  # absent from files written before memdiff recorded one
        run = {"memdiff_format": FORMAT, "kernel": name, "kernel_params": params_text, "scheme": scheme,
               "n_cells": grid.n_cells, "L": float(attrs["L"]), "dt": dt, "n_steps": n_steps, "wall_time": wall_time,
               "grading": grading, "time_grid_uniform": uniform, "tol": tol}
        _check_digest(a, attrs[DIGEST], dict(zip(DIGESTED_VARIABLES, (c, t, z, step_times))), run)
    return Solution(t=t, z=z, c=c, kernel=kernel, scheme=scheme, dt=dt, n_steps=n_steps, wall_time=wall_time,
                    grid=grid, time_grid=time_grid, tol=tol)


def _check_digest(a: Fields, recorded, variables: dict, run: dict) -> None:
    """The digest the file records is that of the checked variables and attributes it holds now."""
    if not isinstance(recorded, str) or len(recorded) != 64 or not set(recorded) <= set("0123456789abcdef"):
        a.fail(DIGEST, "a SHA-256 digest (64 hexadecimal digits)", recorded)
    now = digest(variables, run)
    if now != recorded:
        a.fail(DIGEST, "the SHA-256 of the variables and run attributes as written (the file changed after writing: "
                       f"they now hash to {now[:16]}...)", recorded)
