"""Argument checks shared by the public API.

Every check raises :class:`ValueError` (or :class:`TypeError` for a value that
is not a number at all) whose message names the argument, the value it got and
the allowed range, e.g. ``"dt must be a finite number > 0, got -0.1"``.
Checks are plain code, never ``assert`` or ``if __debug__``, so they survive
``python -O``.
"""

from __future__ import annotations

import math
import numbers
from pathlib import Path

import numpy as np

__all__ = [
    "real_scalar",
    "positive",
    "nonnegative",
    "in_interval",
    "positive_int",
    "real_array",
    "nonnegative_array",
    "boolean",
    "nonnegative_times",
    "existing_folder",
    "writable_file",
]


def real_scalar(name: str, value) -> float:
    """Return ``value`` as a finite float, or raise naming ``name``."""
    return _real_or_raise(name, value, "")


def positive(name: str, value) -> float:
    """A finite float ``> 0``."""
    v = _real_or_raise(name, value, " > 0")
    if not v > 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def nonnegative(name: str, value) -> float:
    """A finite float ``>= 0``."""
    v = _real_or_raise(name, value, " >= 0")
    if not v >= 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def in_interval(name: str, value, lo: float, hi: float, *, closed: str = "neither") -> float:
    """A finite float in the interval (lo, hi); ``closed`` is 'neither', 'left', 'right' or 'both'."""
    left = "[" if closed in ("left", "both") else "("
    right = "]" if closed in ("right", "both") else ")"
    rng = f"in {left}{lo:g}, {hi:g}{right}"
    v = _real_or_raise(name, value, " " + rng)
    ok_lo = v >= lo if left == "[" else v > lo
    ok_hi = v <= hi if right == "]" else v < hi
    if not (ok_lo and ok_hi):
        raise ValueError(f"{name} must be a finite number {rng}, got {value!r}")
    return v


def positive_int(name: str, value, *, minimum: int = 1) -> int:
    """An integer ``>= minimum`` (bools and non-integral floats are refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iu":
            value = value.item()
        else:
            raise TypeError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def real_array(name: str, value, *, ndim: tuple[int, ...] | None = None) -> np.ndarray:
    """A float64 array with only finite entries; ``ndim`` restricts the dimensions allowed."""
    if np.iscomplexobj(value):
        raise TypeError(f"{name} must be an array of real numbers, got complex values")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of real numbers, got {value!r}") from None
    if ndim is not None and arr.ndim not in ndim:
        allowed = " or ".join(str(d) for d in ndim)
        raise ValueError(f"{name} must have {allowed} dimension(s), got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must not be empty, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = float(arr[~np.isfinite(arr)].ravel()[0])
        raise ValueError(f"{name} must contain only finite values, got {bad!r} in it")
    return arr


def nonnegative_array(name: str, value) -> np.ndarray:
    """A float64 array of finite entries ``>= 0`` (any shape)."""
    arr = real_array(name, value)
    if np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0, got {float(arr[arr < 0].ravel()[0])!r} in it")
    return arr


def nonnegative_times(name: str, t, *, ndim: tuple[int, ...] = (0, 1), increasing: str | None = None) -> np.ndarray:
    """Times: a float64 array (as :func:`real_array`, not copied) of finite entries ``>= 0``.

    ``ndim`` restricts the dimensions allowed; ``increasing`` is None (any order),
    ``"strictly"`` or ``"weakly"`` (non-decreasing). A message names ``name`` and the first
    bad entry, e.g. ``"t must be >= 0, got -0.5 in it"`` or
    ``"t must be strictly increasing, got t[1] = 2.0 >= t[2] = 1.0"``.

    >>> nonnegative_times("t", [0.0, 1.0, 1.0], increasing="weakly")
    array([0., 1., 1.])
    >>> nonnegative_times("T", -0.5)
    Traceback (most recent call last):
    ...
    ValueError: T must be >= 0, got -0.5
    """
    if increasing not in (None, "strictly", "weakly"):
        raise ValueError(f"increasing must be None, 'strictly' or 'weakly', got {increasing!r}")
    arr = real_array(name, t, ndim=ndim)
    negative = arr < 0
    if np.any(negative):
        where = " in it" if arr.ndim else ""
        raise ValueError(f"{name} must be >= 0, got {float(arr[negative].ravel()[0])!r}{where}")
    if increasing is not None and arr.ndim == 1:
        steps = np.diff(arr)
        bad = steps <= 0 if increasing == "strictly" else steps < 0
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            words, op = ("strictly increasing", ">=") if increasing == "strictly" else ("non-decreasing", ">")
            raise ValueError(f"{name} must be {words}, got {name}[{i}] = {float(arr[i])!r} {op} "
                             f"{name}[{i + 1}] = {float(arr[i + 1])!r}")
    return arr


def existing_folder(name: str, path):
    """The folder that holds (or will hold) the file ``path``, as a :class:`pathlib.Path`
    (``.`` for a bare file name); a ValueError naming ``name`` if that folder does not exist.

    >>> str(existing_folder("out", "results.nc"))
    '.'
    >>> existing_folder("out", "/no/such/folder/results.nc")
    Traceback (most recent call last):
    ...
    ValueError: out: the folder '/no/such/folder' does not exist
    """
    parent = Path(path).parent
    folder = parent if str(parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"{name}: the folder {str(folder)!r} does not exist")
    return folder


def writable_file(name: str, path) -> Path:
    """``path`` as a :class:`pathlib.Path` after checking, before any work, that a file can be
    written there: its folder exists (:func:`existing_folder`; for a symbolic link, the folder
    of the file it points to, where the write goes), ``path`` is not a directory, and a file
    can be created in that folder (tried: permission bits do not tell for root, read-only
    mounts or full quotas). A ValueError naming ``name`` otherwise.

    >>> writable_file("out", "/")
    Traceback (most recent call last):
    ...
    ValueError: out: '/' is a directory; give a file name
    """
    import os
    import tempfile

    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{name}: {str(path)!r} is a directory; give a file name")
    folder = existing_folder(name, os.path.realpath(path) if path.is_symlink() else path)
    try:
        fd, probe = tempfile.mkstemp(prefix=".memdiff-write-test.", dir=folder)
    except OSError as exc:
        raise ValueError(f"{name}: cannot write a file in the folder {str(folder)!r} ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return path


def registrable(what: str, cls, base: type, base_name: str) -> str:
    """``cls.name`` after checking that ``cls`` is a concrete subclass of ``base`` with an
    identifier for a name (``TypeError`` naming ``what`` otherwise): what a registry accepts."""
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise TypeError(f"{what} must be a subclass of {base_name}, got {cls!r}")
    if getattr(cls, "__abstractmethods__", None):
        raise TypeError(f"{what} {cls.__name__} is abstract: it must define {', '.join(sorted(cls.__abstractmethods__))}")
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name.isidentifier():
        raise TypeError(f"{what} {cls.__name__} needs a class attribute name, an identifier string, got {name!r}")
    return name


def boolean(name: str, value) -> bool:
    """``True`` or ``False`` (numpy bools too); anything else is a TypeError."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise TypeError(f"{name} must be True or False, got {value!r}")


def _real_or_raise(name: str, value, rng: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise TypeError(f"{name} must be a real number{rng}, got {value!r}")
    if isinstance(value, np.ndarray):
        if value.ndim != 0 or not np.isrealobj(value):
            raise TypeError(f"{name} must be a real number{rng}, got {value!r}")
        value = value.item()
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number{rng}, got {value!r}")
    return v
