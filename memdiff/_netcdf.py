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

__all__ = ["DIGEST", "ENGINE", "FORMAT", "MAX_PARAMS_CHARS", "digest", "save", "to_xarray", "xarray_module"]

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


def to_xarray(sol):
    """The solution as an ``xarray.Dataset`` with dims ``(t, z)`` and provenance attributes."""
    from .kernels.registry import name_of, stored_params

    xr = xarray_module()
    kernel = sol.kernel
    name = name_of(kernel)
    params = json.dumps(stored_params(kernel, "path"))  # each parameter keeps its type: 3 stays an int
    if len(params) > MAX_PARAMS_CHARS:
        raise ValueError(f"path: the parameters of kernel {name!r} take {len(params)} characters as JSON, above the "
                         f"{MAX_PARAMS_CHARS} a memdiff file may hold (memdiff.load refuses a longer kernel_params)")
    tg = sol.time_grid if sol.time_grid is not None else TimeGrid(sol.t)
    ds = xr.Dataset(
        data_vars={
            "c": (("t", "z"), sol.c, {"long_name": "concentration (cell values)", "units": "per unit length"}),
            "step_times": (("step",), tg.t, {"long_name": "all step times of the run", "units": "time"}),
        },
        coords={
            "t": ("t", sol.t, {"long_name": "time", "units": "same as the kernel's"}),
            "z": ("z", sol.z, {"long_name": "cell centre", "units": "same as the grid's L"}),
        },
        attrs={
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
        },
    )
    if sol.tol is not None:
        ds.attrs["tol"] = float(sol.tol)
    ds.attrs[DIGEST] = digest({"c": sol.c, "t": sol.t, "z": sol.z, "step_times": tg.t}, ds.attrs)
    return ds


def save(sol, path) -> Path:
    """Write ``sol`` to NetCDF at ``path`` atomically; returns the path."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"path must be a file name, got the directory {str(path)!r}")
    _validate.existing_folder("path", path)
    ds = to_xarray(sol)
    atomic_write(path, lambda tmp: ds.to_netcdf(tmp, engine=ENGINE, format="NETCDF3_64BIT"),
                 what="path", previous="previous file")
    return path
