"""Files are input: the field checks shared by checkpoints and solution files.

Everything read from a file is checked before any compiled loop or later method sees it:
type, dtype, shape, finiteness and range, each against the fields already checked. Every
refusal is one ``ValueError`` line that names the file, the field, the rule and the value,
e.g. ``"'run.ckpt': checkpoint field 'n': must be an integer in [0, n_steps = 10], got -22"``.
A file's content is a value, never a type error of the caller's: hence ``ValueError``
throughout. :class:`Archive` reads an ``np.savez`` file member by member, checking each
header (dtype, shape, size against the bytes actually stored) before a byte of its data is
allocated, so that no header can make memdiff allocate more than the file holds.
"""

from __future__ import annotations

import json
import math
import numbers
import sys
import zipfile
from pathlib import Path

import numpy as np
from numpy.lib import format as npy

#: the longest value an error message quotes (a crafted string field can be any length)
_QUOTE = 80


def quote(value) -> str:
    """A short one-line rendering of ``value`` for an error message."""
    if isinstance(value, np.ndarray) and value.ndim > 0:
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    text = repr(value.item() if isinstance(value, np.generic) else value)
    return text if len(text) <= _QUOTE else text[:_QUOTE - 3] + "..."


#: the ints a file stores as a kernel parameter (NumPy's int64, so that a kernel may use them in
#: arrays); :func:`memdiff.kernels.registry.stored_params` writes no other
STORED_INT_RANGE = (-2**63, 2**63)
#: the bed laws of :mod:`memdiff.residence` a file stores as a kernel parameter, by their numbers
STORED_LAWS = ("Exponential", "Gamma", "Deterministic", "MittagLeffler", "TemperedPowerLaw", "TumblerBed")


class Fields:
    """Checks of one file's fields; ``where`` starts each message, e.g. ``"'run.ckpt': checkpoint field"``."""

    def __init__(self, where: str):
        self.where = where

    def error(self, name: str, rule: str, got: str) -> ValueError:
        """``"<where> 'name': must be <rule>, got <got>"``, ``got`` as given (:meth:`fail` quotes a value)."""
        return ValueError(f"{self.where} {name!r}: must be {rule}, got {got}")

    def fail(self, name: str, rule: str, value):
        """Raise :meth:`error` with ``value`` quoted."""
        raise self.error(name, rule, quote(value))

    def integer(self, name: str, value, lo: int, hi: int | None = None, *, hi_text: str | None = None) -> int:
        """An int (Python or NumPy, never a bool or a float) in [lo, hi]; ``hi_text`` names hi (``"n_steps = 10"``)."""
        rule = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi_text or hi}]"
        if isinstance(value, np.ndarray) and value.ndim == 0:
            value = value[()]
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
            self.fail(name, rule, value)
        if value < lo or (hi is not None and value > hi):
            self.fail(name, rule, value)
        return int(value)

    def real(self, name: str, value, *, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False,
             rule: str | None = None) -> float:
        """A finite real number (not a bool) in the interval given."""
        if rule is None:
            parts = [f"> {lo:g}" if lo_open else f">= {lo:g}"] if lo > -math.inf else []
            parts += [f"< {hi:g}" if hi_open else f"<= {hi:g}"] if hi < math.inf else []
            rule = "a finite number" + (" " + " and ".join(parts) if parts else "")
        if isinstance(value, np.ndarray) and value.ndim == 0:
            value = value[()]
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            self.fail(name, rule, value)
        try:
            v = float(value)
        except OverflowError:  # a JSON integer of 400 digits
            self.fail(name, rule, value)
        ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not ok:
            self.fail(name, rule, value)
        return v

    def text(self, name: str, value, choices=None) -> str:
        """A non-empty str without NUL characters; with ``choices``, one of them."""
        rule = "a non-empty string" if choices is None else "one of " + ", ".join(map(repr, choices))
        if not isinstance(value, str) or not value or "\x00" in value or (choices is not None and value not in choices):
            self.fail(name, rule, value)
        return value

    def table(self, name: str, text, *, max_chars: int | None = None) -> dict:
        """A JSON object (``{"name": number, ...}``) given as a string, of at most ``max_chars``
        characters if given (checked before parsing; nesting too deep for the parser is refused too);
        its values keep their JSON types (:meth:`numbers`)."""
        rule = 'a JSON object of names and finite numbers, e.g. {"D": 1.0}'
        return self.numbers(name, self.json(name, text, rule, max_chars=max_chars), rule)

    def json(self, name: str, text, rule: str, *, max_chars: int | None = None):
        """The value of the JSON ``text`` (a str), of at most ``max_chars`` characters if given: the
        length is checked before parsing, and a text the parser cannot take (malformed, nested too
        deep) is refused by ``rule``, as is one too long (its length named)."""
        if not isinstance(text, str):
            self.fail(name, rule, text)
        if max_chars is not None and len(text) > max_chars:
            raise self.error(name, f"{rule}, of at most {max_chars} characters", f"{quote(text)} ({len(text)} characters)")
        try:
            return json.loads(text)
        except (ValueError, RecursionError, MemoryError):
            self.fail(name, rule, text)

    def numbers(self, name: str, value, rule: str = "a table of names and finite numbers") -> dict:
        """A dict of str -> a finite float, an int in int64's range, or a bool, each kept as its type
        (a kernel's parameters as :func:`memdiff.kernels.registry.stored_params` writes them, ints in
        :data:`STORED_INT_RANGE`: JSON
        tells an int from a float by its point or exponent; files written before stored floats only)."""
        if not isinstance(value, dict):
            self.fail(name, rule, value)
        out = {}
        lo, hi = STORED_INT_RANGE
        for key, v in value.items():
            if isinstance(v, bool) or (isinstance(v, int) and lo <= v < hi) or (isinstance(v, float) and math.isfinite(v)):
                out[key] = v
            elif isinstance(v, dict) and "law" in v:
                out[key] = self._law(name, key, v)
            else:  # NaN, inf, a JSON integer of 400 digits, a string, a list
                raise self.error(name, rule, f"{key!r}: {quote(v)}")
        return out

    def _law(self, name: str, key: str, stored: dict):
        """The bed law ``{"law": "Gamma", "shape": 0.5, "mean": 0.05}`` stands for (one of
        :data:`STORED_LAWS`, its own numbers, each finite), built by its class, which checks them."""
        from . import residence

        rule = f"a bed law {{\"law\": one of {', '.join(STORED_LAWS)}, its parameters: finite numbers}}"
        law = stored.get("law")
        if law not in STORED_LAWS:
            raise self.error(name, rule, f"{key!r}: {quote(stored)}")
        numbers_ = {k: v for k, v in stored.items() if k != "law"}
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in numbers_.values()):
            raise self.error(name, rule, f"{key!r}: {quote(stored)}")
        try:
            return getattr(residence, law)(**numbers_)
        except (TypeError, ValueError, ArithmeticError) as exc:
            raise self.error(name, rule, f"{key!r}: {quote(stored)} ({exc})") from None

    def array(self, name: str, arr: np.ndarray, *, shape: tuple, finite: bool = True, rule: str | None = None) -> np.ndarray:
        """A float64 array of exactly ``shape``, finite unless ``finite=False``; returned native and C-ordered."""
        self.kind(name, arr, np.float64)
        self.shape(name, arr.shape, shape, rule)
        arr = np.ascontiguousarray(arr, dtype=np.float64)
        if finite and not np.all(np.isfinite(arr)):
            bad = np.flatnonzero(~np.isfinite(arr))[0]
            raise self.error(name, "finite", f"{float(arr.ravel()[bad])!r} at flat index {bad}")
        return arr

    def cells(self, n_name: str, n_cells, L_name: str, L, *, width: int, width_name: str):
        """The :class:`~memdiff.Grid` of ``n_cells`` cells on [-L, L]. ``n_cells`` must equal ``width``,
        the length of the array ``width_name`` in the file, before a grid of that size is allocated;
        the cell width and its square must be normal floats (the loops divide by both)."""
        from .grid import Grid

        n = self.integer(n_name, n_cells, 2)
        if n != width:
            self.fail(n_name, f"the length of {width_name}, {width}", n_cells)
        half = self.real(L_name, L, lo=0.0, lo_open=True)
        dz = 2.0 * half / n
        if not (math.isfinite(dz) and dz * dz >= sys.float_info.min):
            self.fail(L_name, f"a number whose cells 2 L / n_cells (n_cells = {n}) have a width with a normal float square", L)
        try:
            return Grid(n, L=half)
        except (ValueError, TypeError) as exc:
            raise self.error(L_name, "a half-length the grid accepts", f"{quote(L)} ({exc})") from None

    def step_times(self, name: str, t, *, max_steps: int) -> np.ndarray:
        """Finite float64 step times, 2 to ``max_steps + 1`` of them, from 0, strictly increasing."""
        self.kind(name, t, np.float64)
        if t.ndim != 1 or not 2 <= t.size <= max_steps + 1:
            raise self.error(name, f"2 to {max_steps + 1} step times in one dimension", f"shape {t.shape}")
        t = self.array(name, t, shape=t.shape)
        if t[0] != 0.0:
            self.fail(name, "step times starting at 0", t[0])
        self.increasing(name, t)
        return t

    def kind(self, name: str, arr, dtype) -> None:
        """``arr`` is an ndarray whose dtype is ``dtype`` (any byte order)."""
        dtype = np.dtype(dtype)
        if not isinstance(arr, np.ndarray) or arr.dtype.newbyteorder("=") != dtype:
            got = f"dtype {arr.dtype}" if isinstance(arr, np.ndarray) else quote(arr)
            raise self.error(name, f"an array of {dtype}", got)

    def shape(self, name: str, got: tuple, expected: tuple, rule: str | None = None) -> None:
        if tuple(got) != tuple(expected):
            raise self.error(name, f"of shape {rule or tuple(expected)}", f"shape {tuple(got)}")

    def increasing(self, name: str, arr: np.ndarray, what: str = "strictly increasing") -> None:
        steps = np.diff(arr)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0])
            raise self.error(name, what, f"{quote(arr[i])} then {quote(arr[i + 1])} at index {i}")


class Archive:
    """The members of an ``np.savez`` file at ``path``, each header checked before its data is read
    (a context manager: it keeps the file open until closed).

    A member must be stored uncompressed, as ``np.savez`` writes it: then the bytes its header
    declares are bytes actually present in the file, and reading it never allocates more than
    the file's size (a compressed member could declare gigabytes in a few bytes).
    """

    def __init__(self, path: Path, fields: Fields, unreadable, *, max_members: int = 64):
        """``unreadable(reason)`` is the error for a file that is no archive at all (a damaged directory);
        more than ``max_members`` members are refused before any header is parsed."""
        self.fields = fields
        self.path = path
        self.headers: dict[str, tuple[np.dtype, tuple, bool]] = {}
        self._infos: dict[str, zipfile.ZipInfo] = {}
        size = path.stat().st_size
        try:
            self._zip = zipfile.ZipFile(path)
        except MemoryError:
            raise
        except Exception as exc:  # zipfile's parser of the central directory fails in many ways
            raise unreadable(_reason(exc)) from None
        try:
            if len(self._zip.infolist()) > max_members:
                raise unreadable(f"{len(self._zip.infolist())} members, more than the {max_members} a memdiff file has")
            for info in self._zip.infolist():
                name = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                if name in self._infos:
                    raise fields.error(name, "present once", "two members of that name")
                self._infos[name] = info
                if info.compress_type != zipfile.ZIP_STORED:
                    raise fields.error(name, "stored uncompressed, as np.savez writes it", "a compressed member")
                if info.file_size > size:
                    raise fields.error(name, f"at most the file's size ({size} bytes)", f"{info.file_size} bytes")
                self.headers[name] = self._header(self._zip, info, name)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        self._zip.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _header(self, zf, info, name):
        try:
            with zf.open(info) as fp:
                version = npy.read_magic(fp)
                if version == (1, 0):
                    shape, fortran, dtype = npy.read_array_header_1_0(fp)
                elif version == (2, 0):
                    shape, fortran, dtype = npy.read_array_header_2_0(fp)
                else:
                    raise ValueError(f"npy format version {version}")
                offset = fp.tell()
        except MemoryError:
            raise
        except Exception as exc:  # any damage to the member's bytes: zipfile, numpy's header parser
            raise self.fields.error(name, "an array in the .npy format", f"unreadable data ({_reason(exc)})") from None
        if dtype.hasobject:  # np.save pickles such arrays; memdiff never writes them, and never unpickles
            raise self.fields.error(name, "an array of numbers or text", f"an array of Python objects (dtype {dtype})")
        if any(d < 0 for d in shape):
            raise self.fields.error(name, "an array of non-negative dimensions", f"shape {shape}")
        nbytes = math.prod(shape) * dtype.itemsize
        if offset + nbytes != info.file_size:
            raise self.fields.error(name, f"as long as its header declares ({nbytes} bytes of data for shape {shape})",
                                    f"{info.file_size - offset} bytes")
        return dtype, tuple(shape), fortran

    def read(self, name: str, dtype, ndim: int) -> np.ndarray:
        """The member ``name``, of ``dtype`` (``"U"``: text of any length) and ``ndim`` dimensions,
        checked on its header before its data is read."""
        if name not in self.headers:
            raise self.fields.error(name, "present", "no such field")
        got, shape, _ = self.headers[name]
        if dtype == "U":
            if got.kind != "U":
                raise self.fields.error(name, "text (a numpy str array)", f"dtype {got}")
        elif got.hasobject or got.newbyteorder("=") != np.dtype(dtype):
            raise self.fields.error(name, f"an array of {np.dtype(dtype)}", f"dtype {got}")
        if len(shape) != ndim:
            raise self.fields.error(name, f"an array of {ndim} dimension(s)", f"shape {shape}")
        try:
            with self._zip.open(self._infos[name]) as fp:
                arr = npy.read_array(fp, allow_pickle=False)
        except MemoryError:
            raise
        except Exception as exc:  # a bad CRC, bytes changed since the header was read
            raise self.fields.error(name, "an array in the .npy format", f"unreadable data ({_reason(exc)})") from None
        if arr.dtype != got or arr.shape != shape:  # the file changed under us
            raise self.fields.error(name, f"an array of shape {shape}", f"shape {arr.shape}")
        return arr


def _reason(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())[:200]
