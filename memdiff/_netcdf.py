"""Writing a solution: an ``xarray.Dataset`` with provenance attributes, and an atomic NetCDF file.

The writing half of :mod:`memdiff.io`, apart so that :class:`~memdiff.Solution` can save itself
without an import circle (``io`` reads files into Solutions; this module only reads a
Solution's attributes). Each file records a SHA-256 :func:`digest` of its variables and of the
attributes that describe the run, which :func:`memdiff.load` checks.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
from pathlib import Path

import numpy as np

from . import _validate
from ._files import atomic_write
from ._version import __version__
from .timegrid import TimeGrid

__all__ = ["DIGEST", "ENGINE", "FORMAT", "MAX_PARAMS_CHARS", "contents", "digest", "read_netcdf3", "save", "to_xarray",
           "write_netcdf3", "xarray_module"]

FORMAT = "memdiff-solution-1"
#: the xarray engine that writes and reads memdiff files (NetCDF 3, no binary dependency)
ENGINE = "scipy"
#: the attribute holding the digest of a file's content (:func:`digest`)
DIGEST = "data_sha256"
#: the variables a digest covers, in its order
DIGESTED_VARIABLES = ("c", "t", "z", "step_times")
#: the longest attribute ``kernel_params`` (a handful of numbers as JSON) may be: :func:`memdiff.load` checks
#: it before parsing, and :func:`to_xarray` refuses to write a longer one
MAX_PARAMS_CHARS = 10_000
#: the attributes a digest covers, in its order: every one :func:`memdiff.load` reads (not the
#: informative ``memdiff_version``, ``created`` and ``kernel_repr``)
DIGESTED_ATTRIBUTES = ("memdiff_format", "kernel", "kernel_params", "scheme", "n_cells", "L", "dt", "n_steps",
                       "wall_time", "grading", "time_grid_uniform", "tol")


def digest(variables: dict, attrs: dict) -> str:
    """The SHA-256 (hex) of a solution file's content, written as its ``data_sha256`` attribute.

    It hashes ``b"memdiff-solution-digest-1\n"``, then for each of ``c``, ``t``, ``z`` and
    ``step_times`` the line ``"<name> <shape>\n"`` and the values as big-endian float64 (the bytes
    NetCDF 3 stores), then the UTF-8 JSON list ``[[name, value], ...]`` of
    :data:`DIGESTED_ATTRIBUTES` (Python ints, floats and strings; ``null`` for an absent ``tol``).
    ``attrs`` maps names to those values.
    """
    h = hashlib.sha256(b"memdiff-solution-digest-1\n")
    for name in DIGESTED_VARIABLES:
        arr = np.ascontiguousarray(variables[name], dtype=">f8")
        h.update(f"{name} {arr.shape}\n".encode())
        h.update(arr.tobytes())
    h.update(json.dumps([[name, attrs.get(name)] for name in DIGESTED_ATTRIBUTES]).encode())
    return h.hexdigest()


def xarray_module():
    """The ``xarray`` module, or an ImportError saying how to install it."""
    try:
        import xarray
    except ImportError:  # pragma: no cover - the io extra is part of the test extra
        raise ImportError("saving and loading need xarray: pip install 'memdiff[io]'") from None
    return xarray


def contents(sol) -> tuple[dict, dict]:
    """``(variables, attrs)`` of the file that holds ``sol``: variables ``name -> (dims, values,
    attributes)`` for ``c``, ``step_times``, ``t`` and ``z``, and the global attributes (plain
    Python str, int and float), :data:`DIGEST` last. :func:`to_xarray` and :func:`save` both write
    exactly these."""
    from .kernels.registry import name_of, stored_params

    kernel = sol.kernel
    name = name_of(kernel)
    params = json.dumps(stored_params(kernel, "path"))  # each parameter keeps its type: 3 stays an int
    if len(params) > MAX_PARAMS_CHARS:
        raise ValueError(f"path: the parameters of kernel {name!r} take {len(params)} characters as JSON, above the "
                         f"{MAX_PARAMS_CHARS} a memdiff file may hold (memdiff.load refuses a longer kernel_params)")
    tg = sol.time_grid if sol.time_grid is not None else TimeGrid(sol.t)
    variables = {
        "c": (("t", "z"), sol.c, {"long_name": "concentration (cell values)", "units": "per unit length"}),
        "step_times": (("step",), tg.t, {"long_name": "all step times of the run", "units": "time"}),
        "t": (("t",), sol.t, {"long_name": "time", "units": "same as the kernel's"}),
        "z": (("z",), sol.z, {"long_name": "cell centre", "units": "same as the grid's L"}),
    }
    attrs = {
        "memdiff_format": FORMAT,
        "memdiff_version": __version__,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "kernel": name,
        "kernel_params": params,
        "kernel_repr": repr(kernel),
        "scheme": sol.scheme,
        "dt": float(sol.dt),
        "n_steps": int(sol.n_steps),
        "wall_time": float(sol.wall_time),
        "n_cells": int(sol.grid.n_cells),
        "L": float(sol.grid.L),
        "time_grid_uniform": int(tg.is_uniform),
        "grading": float(tg.grading),
    }
    if sol.tol is not None:
        attrs["tol"] = float(sol.tol)
    attrs[DIGEST] = digest({"c": sol.c, "t": sol.t, "z": sol.z, "step_times": tg.t}, attrs)
    return variables, attrs


def to_xarray(sol):
    """The solution as an ``xarray.Dataset`` with dims ``(t, z)`` and provenance attributes: the
    variables and attributes a file written by :func:`save` holds (``t`` and ``z`` as coordinates)."""
    xr = xarray_module()
    variables, attrs = contents(sol)
    coords = {name: variables.pop(name) for name in ("t", "z")}
    return xr.Dataset(data_vars=variables, coords=coords, attrs=attrs)


def _nc3_value(value):
    """An attribute value as NetCDF 3 stores it (as xarray's NetCDF 3 writers encode it): text as
    UTF-8 bytes, an int as a 32-bit integer, a float as a double."""
    if isinstance(value, str):
        return value.encode("utf-8")
    if isinstance(value, (bool, int, np.integer)):
        if not -(2**31) <= value < 2**31:
            raise ValueError(f"an integer attribute of a NetCDF 3 file must fit 32 bits, got {value}")
        return np.atleast_1d(np.int32(value))
    return np.atleast_1d(np.float64(value))


def write_netcdf3(path, variables: dict, attrs: dict) -> None:
    """Write ``variables`` (``name -> (dims, values, attributes)``, float64) and the global
    ``attrs`` to ``path`` as NetCDF 3 with 64-bit offsets, by :class:`scipy.io.netcdf_file` (the
    writer xarray's ``engine="scipy"`` uses; without xarray and its array libraries, which cost a
    command line seconds of imports). ``xarray.open_dataset`` reads the file as it reads one
    written by ``Dataset.to_netcdf``."""
    from scipy.io import netcdf_file

    with netcdf_file(path, "w", version=2) as f:
        for dims, values, _ in variables.values():
            for dim, size in zip(dims, np.shape(values)):
                if dim not in f.dimensions:
                    f.createDimension(dim, size)
        for key, value in attrs.items():
            setattr(f, key, _nc3_value(value))
        for name, (dims, values, var_attrs) in variables.items():
            var = f.createVariable(name, "d", dims)
            var[...] = values
            for key, value in var_attrs.items():
                setattr(var, key, _nc3_value(value))


def read_netcdf3(path) -> tuple[dict, dict]:
    """``(attrs, arrays)`` of the NetCDF 3 file ``path``, read whole by :class:`scipy.io.netcdf_file`:
    the global attributes (text decoded from UTF-8, undecodable bytes replaced, as xarray decodes
    them; numbers as scipy gives them) and ``name -> (dims, values)`` for every variable. Whatever a
    damaged file makes the parser raise is passed on."""
    from scipy.io import netcdf_file

    def text(value):
        return value.decode("utf-8", "replace") if isinstance(value, bytes) else value

    with netcdf_file(path, "r", mmap=False) as f:
        # a file's attributes are in the reader's _attributes (xarray's scipy backend reads them there too)
        attrs = {key: text(value) for key, value in f._attributes.items()}
        # in native byte order (NetCDF stores big-endian), as xarray gives them
        arrays = {name: (tuple(var.dimensions), var.data.astype(var.data.dtype.newbyteorder("=")))
                  for name, var in f.variables.items()}
    return attrs, arrays


def save(sol, path) -> Path:
    """Write ``sol`` to NetCDF at ``path`` atomically; returns the path."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"path must be a file name, got the directory {str(path)!r}")
    _validate.existing_folder("path", path)
    variables, attrs = contents(sol)
    atomic_write(path, lambda tmp: write_netcdf3(tmp, variables, attrs), what="path", previous="previous file")
    return path
