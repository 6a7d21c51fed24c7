"""Files are input: every field of real checkpoints and solution files, mutated, read in child processes.

Real files from every scheme (exponential, gl, l1 uniform and graded, soe, product; Fickian too, whose
history is empty) are mutated field by field: values (negative, huge, NaN, inf, zero), dtypes (int,
float32, bool, complex, str, bytes, object, big-endian), shapes (truncated, extended, flattened,
transposed, empty, 0-d, headers that declare absurd sizes), missing, extra, renamed and swapped
fields, config entries of every kind, and bytes (truncated files, flipped bytes, compressed members).
Solution files also get the corruptions of issue 17 (n_cells against the columns, L, z and t off,
nested and oversized JSON, one bit of a datum flipped where it is stored) and edits only their
``data_sha256`` digest can tell (a value one ulp off, another valid scheme or parameter).
Each is resumed or loaded in a child process, many per child: a case whose child dies by a signal or
hangs is re-run alone so that it is named. A reader may accept a mutation that leaves a valid file
(the result must then be finite); it must otherwise refuse it with one line naming the field.
``memdiff info`` and ``memdiff msd`` run on every mutated solution file.
"""

from __future__ import annotations

import io
import json
import os
import random
import subprocess
import sys
import textwrap
import time
import warnings
import zipfile

import numpy as np
import pytest

import memdiff
from memdiff import TimeGrid, kernels
from memdiff._checkpoint import Destination

xr = pytest.importorskip("xarray")

SEED = 13
GRID = memdiff.Grid(6)
C0 = np.where(np.abs(GRID.z) < 0.4, 1.0, 0.0)
SAVE_AT = [0.0, 0.03, 0.07, 0.1]
JEFF, FICK, POWER = kernels.Jeffreys(1.0, 20.0, 0.2), kernels.Fickian(0.5), kernels.PowerLaw(1.0, 0.5)
GRADED = TimeGrid.graded(0.1, 10, 2.0)
CHECKPOINTS = {  # name: (kernel, scheme, time grid or None for t_final = 0.1, dt = 0.01)
    "exponential": (JEFF, "exponential", None), "fickian": (FICK, "exponential", None), "gl": (POWER, "gl", None),
    "l1": (POWER, "l1", None), "l1-graded": (POWER, "l1", GRADED), "soe": (POWER, "soe", None),
    "product": (JEFF, "product", None),
}
SOLUTIONS = {"exponential": (JEFF, "exponential", None), "gl": (POWER, "gl", None), "l1-graded": (POWER, "l1", GRADED),
             "soe": (POWER, "soe", None)}
#: what a refusal must say: the field it names, or why the whole file is unreadable
NAMES_THE_FIELD = ("checkpoint field '", "file attribute '", "file variable '", "is not a readable memdiff",
                   "is not a memdiff", "cannot be rebuilt", "is the package that provides")
CLEAR = {"ValueError", "TypeError", "OSError"}
PER_ARRAY, PER_ENTRY = 5, 3  # mutations drawn per array field and per config entry (the first is "missing")
BATCH_SECONDS = 240  # the watchdog of one child; a case that hangs is then re-run alone to name it
CASE_SECONDS = 60


def _solve(kern, scheme, tg, **kw):
    steps = dict(time_grid=tg) if tg is not None else dict(t_final=0.1, dt=0.01)
    return memdiff.solve(kern, GRID, C0, scheme=scheme, save_at=SAVE_AT, **steps, **kw)


# --- writing mutated files --------------------------------------------------------------------


def _npy(arr) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=True)  # an object array is pickled: the reader must refuse it unread
    return buf.getvalue()


def _npy_declaring(arr, shape) -> bytes:
    """``arr``'s data under a header that declares ``shape`` (an absurd size in a small file)."""
    header = repr({"descr": np.lib.format.dtype_to_descr(arr.dtype), "fortran_order": False, "shape": tuple(shape)})
    header += " " * (-(len(header) + 11) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + arr.tobytes()


def _write_npz(path, members: dict, compression=zipfile.ZIP_STORED):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # duplicate names are a mutation too
        with zipfile.ZipFile(path, "w", compression) as zf:
            for name, value in members:
                zf.writestr(name + ".npy", value if isinstance(value, bytes) else _npy(value))


def _as(arr, dtype):
    if dtype == "object":
        return arr.astype(object)
    if dtype in ("U", "S"):
        return arr.astype(str).astype(dtype)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return arr.astype(dtype)


def _array_mutations(name, arr, rng):
    """(label, new value or None to delete) for one array field."""
    yield "missing", None
    for dtype in ("int64", "int32", "float32", "float64", "bool", "complex128", "object", "U", "S", ">f8", ">i8"):
        if dtype in ("U", "S", "object") or np.dtype(dtype) != arr.dtype:
            yield f"dtype {dtype}", _as(arr, dtype)
    if arr.ndim:
        yield "0-d", np.array(arr.ravel()[0] if arr.size else 0, dtype=arr.dtype)
    yield "1-element", arr.reshape(-1)[:1].copy()
    yield "extra axis", arr[None]
    if arr.ndim:
        yield "flattened", arr.reshape(-1).copy()
        yield "empty", arr[:0].copy()
        yield "truncated", arr[:-1].copy()
        yield "extended", np.concatenate([arr, arr[-1:]])
        yield "doubled", np.concatenate([arr, arr])
    if arr.ndim == 2:
        yield "transposed", arr.T.copy()
        yield "one column less", arr[:, :-1].copy()
    yield "absurd header", _npy_declaring(arr.reshape(-1)[:4], (10**12,) + arr.shape[1:])
    yield "header over the data", _npy_declaring(arr.reshape(-1), (arr.size + 1,) + arr.shape[1:])
    numeric = arr.dtype.kind in "if" and arr.size > 0
    if not numeric:
        return
    ints = arr.dtype.kind == "i"
    specials = ([-1, 0, 1, -22, -10**9, 10**9, 2**62, -2**63, 2**63 - 1] if ints else
                [np.nan, np.inf, -np.inf, 1e308, -1e308, 0.0, -1.0, 5e-324, 1e-300])
    for value in rng.sample(specials, 5):
        out = arr.copy()
        out.reshape(-1)[rng.randrange(arr.size)] = value
        yield f"one value {value!r}", out
    yield "reversed", arr.reshape(-1)[::-1].reshape(arr.shape).copy()
    yield "negated", -arr
    yield "zeros", np.zeros_like(arr)
    if arr.ndim == 1 and arr.size > 2:
        out = arr.copy()
        out[2] = out[1]
        yield "a repeated value", out
    yield "scaled", arr * 2**40 if ints else arr * 1e300


_CONFIG_VALUES = [None, True, False, "x", "", -1, 0, 1, 2, 0.5, 1e308, -1e308, float("nan"), float("inf"), 10**30, 10**400, [], {}, [1, 2]]
_CONFIG_SPECIAL = {
    "format": ["memdiff-checkpoint-2", "memdiff-solution-1"],
    "kernel": ["nope", "fickian", "jeffreys", "power_law", "JEFFREYS"],
    "scheme": ["exponential", "gl", "l1", "soe", "product", "nope"],
    "tol": [1e-300, 1e-15, 1e-14, 1e-10, 0.0, 1.0, 0.5, -1e-10],
    "n_cells": [0, 1, 2, 5, 7, 10**9, 10**18, -6, 6.0],
    "L": [0.0, -1.0, 1e-320, 1e-160, 1e308, 2.0],
    "grading": [0.5, 1.0, 2.0, 1e308],
    "every_steps": [0, -1, 1.5, 1, 10**30],
    "every_seconds": [0.0, -1.0, 1e-300, 60.0],
    "out": ["", "\x00", "/nonexistent/folder/x.nc", 5],
}


def _config_mutations(cfg, rng):
    """Groups of (label, config text), one group per config entry and kernel parameter, and one of
    whole-config mutations (extra entries, not JSON)."""
    for key in cfg:
        group = [(f"config.{key} missing", json.dumps({k: v for k, v in cfg.items() if k != key}))]
        for value in _CONFIG_SPECIAL.get(key, []) + _CONFIG_VALUES:
            group.append((f"config.{key} = {value!r}", json.dumps({**cfg, key: value})))
        yield group
    for p in cfg["kernel_params"]:
        rest = {k: v for k, v in cfg["kernel_params"].items() if k != p}
        group = [(f"kernel_params.{p} missing", json.dumps({**cfg, "kernel_params": rest}))]
        for value in [-1.0, 0.0, float("nan"), float("inf"), 1e308, 1e-300, 1.5, 1e-12, "1", None, True]:
            group.append((f"kernel_params.{p} = {value!r}", json.dumps({**cfg, "kernel_params": {**cfg["kernel_params"], p: value}})))
        yield group
    yield [("kernel_params extra", json.dumps({**cfg, "kernel_params": {**cfg["kernel_params"], "zeta": 1.0}})),
           ("kernel_params a list", json.dumps({**cfg, "kernel_params": [1.0]})),
           ("config extra entry", json.dumps({**cfg, "colour": "red"})),
           ("both intervals", json.dumps({**cfg, "every_steps": 5, "every_seconds": 1.0})),
           ("no interval", json.dumps({**cfg, "every_steps": None, "every_seconds": None})),
           ("config not JSON", "{"), ("config a JSON list", "[]"), ("config empty", ""),
           ("config nested", "[" * 100_000 + "]" * 100_000),
           ("config duplicate keys", json.dumps(cfg)[:-1] + ', "n_cells": 1}')]


def _sample(group, k, rng):
    """``k`` of the group's mutations, always its first (a missing field or entry)."""
    return group[:1] + rng.sample(group[1:], min(k - 1, len(group) - 1))


def _checkpoint_cases(folder, name, rng):
    kern, scheme, tg = CHECKPOINTS[name]
    base = folder / f"{name}.ckpt"
    _solve(kern, scheme, tg, checkpoint=Destination(base, out=folder / f"{name}-cli.nc"), checkpoint_every=5)
    with np.load(base) as data:
        arrays = {k: data[k] for k in data.files}
    cfg = json.loads(str(arrays["config"]))
    cases = []

    def add(label, members, compression=zipfile.ZIP_STORED):
        path = folder / f"{name}-{len(cases)}.ckpt"
        _write_npz(path, members, compression)
        cases.append({"file": name, "label": label, "path": str(path), "op": "resume"})

    for field, arr in arrays.items():
        if field == "config":
            continue
        for label, value in _sample(list(_array_mutations(field, arr, rng)), PER_ARRAY, rng):
            members = [(k, value if k == field else v) for k, v in arrays.items() if k != field or value is not None]
            add(f"{field}: {label}", members)
    for group in _config_mutations(cfg, rng):
        for label, text in _sample(group, PER_ENTRY, rng):
            add(label, [(k, np.array(text) if k == "config" else v) for k, v in arrays.items()])
    names = list(arrays)
    for a, b in rng.sample([(a, b) for a in names for b in names if a < b], 6):
        add(f"swapped {a} and {b}", [(k, arrays[b] if k == a else arrays[a] if k == b else v) for k, v in arrays.items()])
    for k in rng.sample(names, 3):
        add(f"renamed {k}", [(k + "_x" if key == k else key, v) for key, v in arrays.items()])
    add("extra field", [*arrays.items(), ("junk", np.arange(3.0))])
    add("extra state", [*arrays.items(), ("state_extra", arrays["state_c"])])
    add("duplicate field", [*arrays.items(), ("n", np.array(0))])
    add("compressed", list(arrays.items()), zipfile.ZIP_DEFLATED)
    add("valid copy", list(arrays.items()))
    raw = base.read_bytes()
    for label, data in _byte_mutations(raw, rng):
        path = folder / f"{name}-{len(cases)}.ckpt"
        path.write_bytes(data)
        cases.append({"file": name, "label": label, "path": str(path), "op": "resume"})
    return cases


def _byte_mutations(raw: bytes, rng, n=5):
    out = [(f"truncated at byte {cut}", raw[:cut]) for cut in sorted({0, 1, len(raw) - 1, *rng.sample(range(len(raw)), n)})]
    for _ in range(n):
        i = rng.randrange(len(raw))
        out.append((f"byte {i} flipped", raw[:i] + bytes([raw[i] ^ 0xFF]) + raw[i + 1:]))
    return out


def _dimension_patched(raw: bytes, dim: bytes, size: int):
    """The NetCDF header with dimension ``dim`` declared ``size`` long (the data stay as they are)."""
    name = len(dim).to_bytes(4, "big") + dim + b"\x00" * (-len(dim) % 4)
    at = raw.find(name, 0, 64)  # the dimension list opens the header
    if at < 0:
        return None, None
    at += len(name)
    return f"header: dimension {dim.decode()} of size {size}", raw[:at] + size.to_bytes(4, "big") + raw[at + 4:]


# --- solution files ----------------------------------------------------------------------------------


def _netcdf(path, parts):
    """A NetCDF 3 file of the parts, written with scipy (the engine memdiff uses; xarray is 10x slower here)."""
    from scipy.io import netcdf_file

    with warnings.catch_warnings(), netcdf_file(path, "w", version=2) as nc:
        warnings.simplefilter("ignore")  # a value cast to a narrower type is a mutation too
        for key, value in parts["attrs"].items():  # scipy would write a Python float as float32
            setattr(nc, key, np.float64(value) if isinstance(value, float) else value)
        sizes = {}
        for var in ("c", "t", "z", "step_times"):
            arr = parts[var]
            if arr is None:
                continue
            arr = np.asarray(arr)
            for dim, n in zip(parts["dims"][var], arr.shape):
                if sizes.setdefault(dim, n) != n:
                    raise ValueError("conflicting sizes")  # not a NetCDF file: no such mutation
            for dim in parts["dims"][var]:
                if dim not in nc.dimensions:
                    nc.createDimension(dim, sizes.get(dim, 0))
            if arr.dtype.kind == "U":
                arr = arr.astype("S").view("S1").reshape(arr.shape + (-1,))
                nc.createDimension(f"{var}_chars", arr.shape[-1])
                nc.createVariable(var, "c", parts["dims"][var] + (f"{var}_chars",))[:] = arr
            else:
                nc.createVariable(var, arr.dtype, parts["dims"][var])[:] = arr


def _solution_cases(folder, name, rng):
    kern, scheme, tg = SOLUTIONS[name]
    base = _solve(kern, scheme, tg).save(folder / f"{name}.nc")
    ds = memdiff.load(base).to_xarray()
    parts = {"c": ds["c"].values, "t": ds["t"].values, "z": ds["z"].values, "step_times": ds["step_times"].values,
             "attrs": dict(ds.attrs), "dims": {"c": ("t", "z"), "t": ("t",), "z": ("z",), "step_times": ("step",)}}
    cases = []

    def add(label, **change):
        path = folder / f"{name}-{len(cases)}.nc"
        try:
            _netcdf(path, {**parts, **change})
        except (ValueError, TypeError, OverflowError, KeyError):  # NetCDF 3 cannot hold it: no such file exists
            return
        cases.append({"file": f"{name}.nc", "label": label, "path": str(path), "op": "load"})

    for key in parts["attrs"]:
        add(f"attribute {key} missing", attrs={k: v for k, v in parts["attrs"].items() if k != key})
        for value in rng.sample(["x", "", -1, 0, 1, 2, 0.5, 1e308, -1e308, float("nan"), float("inf"), 10**9, 2**31 - 1,
                                 np.array([1, 2], dtype=np.int32), np.float32(0.5), "nope", "{", '{"D": -1}',
                                 '{"D_alpha": 1.0, "alpha": 1.5}', "gl", "product", "soe", "power_law", "fickian"], 4):
            add(f"attribute {key} = {value!r}", attrs={**parts["attrs"], key: value})
    add("attribute tol added", attrs={**parts["attrs"], "tol": 1e-10})
    for var in ("c", "t", "z", "step_times"):
        arr = parts[var]
        if var in ("c", "step_times"):
            add(f"{var} missing", **{var: None})
        for dtype in ("int32", "int16", "int8", "float32", "U"):
            add(f"{var} dtype {dtype}", **{var: _as(arr, dtype)})
        for value in rng.sample([np.nan, np.inf, -np.inf, 1e308, -1e308, 0.0, -1.0, 5e-324], 5):
            out = arr.copy()
            out.reshape(-1)[rng.randrange(arr.size)] = value
            add(f"{var}: one value {value!r}", **{var: out})
        add(f"{var} reversed", **{var: arr.reshape(-1)[::-1].reshape(arr.shape).copy()})
        add(f"{var} zeros", **{var: np.zeros_like(arr)})
        add(f"{var} scaled by 1e300", **{var: arr * 1e300})
        if arr.size > 2:
            out = arr.copy()
            out.reshape(-1)[2] = out.reshape(-1)[1]
            add(f"{var} a repeated value", **{var: out})
    add("step_times truncated", step_times=parts["step_times"][:-1])
    add("step_times extended", step_times=np.append(parts["step_times"], parts["step_times"][-1] * 2))
    add("z truncated with c", z=parts["z"][:-1], c=parts["c"][:, :-1])
    add("t and c truncated (valid)", t=parts["t"][:-1], c=parts["c"][:-1])
    add("t and c empty", t=parts["t"][:0], c=parts["c"][:0])
    add("c transposed", c=parts["c"].T.copy(), dims={**parts["dims"], "c": ("z", "t")})
    add("c on other dimensions", c=parts["c"], dims={**parts["dims"], "c": ("u", "v")})
    add("c one-dimensional", c=parts["c"][0], dims={**parts["dims"], "c": ("z",)})
    add("t and z swapped", t=parts["z"][: parts["t"].size], z=parts["t"][: parts["z"].size])
    _issue_17_cases(add, parts, kern, scheme)
    add("valid copy")
    raw = base.read_bytes()
    header_dims = [(label, data) for dim in (b"t", b"z", b"step") for size in (0, 2**31 - 1, 2**30)
                   for label, data in [_dimension_patched(raw, dim, size)] if data is not None]
    for label, data in _byte_mutations(raw, rng, n=6) + header_dims + _stored_bit_flips(raw, parts):
        path = folder / f"{name}-{len(cases)}.nc"
        path.write_bytes(data)
        cases.append({"file": f"{name}.nc", "label": label, "path": str(path), "op": "load"})
    return cases


def _issue_17_cases(add, parts, kern, scheme):
    """The corruptions issue 17 lists, and consistent edits that only the file's digest can tell."""
    from memdiff import schemes

    a, n = parts["attrs"], parts["z"].size
    nested = "[" * 100_000 + "]" * 100_000
    add("issue 17: n_cells half the columns", attrs={**a, "n_cells": np.int32(n // 2)})
    add("issue 17: L doubled", attrs={**a, "L": 2.0 * a["L"]})
    add("issue 17: z scaled by 1 + 1e-7", z=parts["z"] * (1 + 1e-7))
    add("issue 17: t and c reversed", t=parts["t"][::-1].copy(), c=parts["c"][::-1].copy())
    for key in ("kernel_params", "kernel", "scheme", "data_sha256"):
        add(f"issue 17: {key} nested 1e5 deep", attrs={**a, key: nested})
    add("issue 17: kernel_params of 1e6 characters", attrs={**a, "kernel_params": '{"D": 1.0, "x": "' + "a" * 10**6 + '"}'})
    add("digest only: L one ulp", attrs={**a, "L": float(np.nextafter(a["L"], np.inf))})
    add("digest only: z one ulp", z=np.nextafter(parts["z"], np.inf))
    c = parts["c"].copy()
    c.reshape(-1)[c.size // 2] = np.nextafter(c.reshape(-1)[c.size // 2], np.inf)
    add("digest only: c one ulp", c=c)
    add("digest only: wall_time changed", attrs={**a, "wall_time": a["wall_time"] + 1.0})
    for other in schemes.available(kern):
        if other != scheme:
            add(f"digest only: scheme {other}", attrs={**a, "scheme": other})
    add("digest only: kernel_params changed", attrs={**a, "kernel_params": json.dumps(
        {k: v * (1 + 1e-3) if k not in ("alpha", "beta") else v for k, v in json.loads(a["kernel_params"]).items()})})
    add("digest only: t and c thinned", t=parts["t"][::2].copy(), c=parts["c"][::2].copy())
    add("digest zeros", attrs={**a, "data_sha256": "0" * 64})
    add("digest upper case", attrs={**a, "data_sha256": a["data_sha256"].upper()})


def _stored_bit_flips(raw: bytes, parts):
    """The file cut to 100 bytes, and the lowest bit flipped of one value of each variable where the
    file stores it (big-endian float64) and of the last digit of kernel_params (a changed parameter)."""
    out = [("issue 17: truncated at byte 100", raw[:100])]
    for var in ("c", "t", "z", "step_times"):
        arr = np.asarray(parts[var])
        at = raw.find(np.ascontiguousarray(arr, dtype=">f8").tobytes())
        if at > 0:
            j = at + 8 * int(np.flatnonzero(arr.reshape(-1))[-1]) + 7
            out.append((f"issue 17: lowest bit of a stored {var} flipped", raw[:j] + bytes([raw[j] ^ 1]) + raw[j + 1:]))
    text = parts["attrs"]["kernel_params"].encode()
    at = raw.find(text)
    if at > 0:
        j = at + max(i for i, ch in enumerate(text) if chr(ch).isdigit())
        out.append(("issue 17: a digit of kernel_params flipped", raw[:j] + bytes([raw[j] ^ 1]) + raw[j + 1:]))
    return out


# --- the child -------------------------------------------------------------------------------------

CHILD = textwrap.dedent("""
    import json, os, sys, time, traceback, warnings
    import numpy as np
    import memdiff, memdiff.cli

    warnings.simplefilter("ignore")
    cases = json.load(open(sys.argv[1]))

    def api(case):
        if case["op"] == "load":
            sol = memdiff.load(case["path"])
            with np.errstate(all="ignore"):
                sol.mass(), sol.msd(), sol.at(float(sol.t[0])), sol.to_xarray()
        else:
            sol = memdiff.resume(case["path"], checkpoint=case["path"] + ".next")
        good = sol.c.shape == (sol.t.size, sol.grid.n_cells) and bool(np.all(np.isfinite(sol.c)))
        return {"outcome": "ok", "finite": good}

    def in_process(case):
        # memdiff.main(argv) in this child, as the entry point calls it: its exit code and stderr; an
        # exception it lets through is a traceback in a shell
        import contextlib, io
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = memdiff.cli.main(case["argv"])
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
            except BaseException:
                traceback.print_exc()
                code = 1
        return {"outcome": "exit", "code": code, "stderr": err.getvalue()}

    def cli(case):
        # a real process per case, forked from this one (already imported): its own exit status and stderr
        argv = ["solve", "--resume", case["path"], "--no-progress"]
        err = case["path"] + ".stderr"
        pid = os.fork()
        if pid == 0:
            fd = os.open(err, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
            os.dup2(fd, 2)
            os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
            try:
                code = memdiff.cli.main(argv)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
            except BaseException:
                traceback.print_exc()
                code = 1
            sys.stderr.flush()
            os._exit(code)
        _, status = os.waitpid(pid, 0)
        code = os.waitstatus_to_exitcode(status)
        return {"outcome": "exit", "code": code, "stderr": open(err).read()}

    # a forked process inherits what this one has loaded: load every compiled loop and the NetCDF
    # writer once here (a valid copy of each file), not once per case
    for case in cases:
        if case["op"] == "cli" and case["label"] == "valid copy":
            memdiff.resume(case["path"], checkpoint=case["path"] + ".warm").save(case["path"] + ".warm.nc")
    for case in cases:
        print(json.dumps({"id": case["id"], "begin": True}), flush=True)
        start = time.perf_counter()
        try:
            result = cli(case) if case["op"] == "cli" else in_process(case) if case["op"] == "main" else api(case)
        except Exception as exc:
            result = {"outcome": "raised", "type": type(exc).__name__, "message": str(exc)}
        print(json.dumps({"id": case["id"], "seconds": time.perf_counter() - start, **result}), flush=True)
""")


def _run_batch(folder, cases, timeout):
    """Results by case id; a case whose child died or hung has no result."""
    listing = folder / f"batch-{cases[0]['id']}.json"
    listing.write_text(json.dumps(cases))
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(listing)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    try:
        out, err = proc.communicate(timeout=timeout)
        died = proc.returncode
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        died = "timeout"
    results = {}
    for line in out.splitlines():
        entry = json.loads(line)
        if "begin" not in entry:
            results[entry.pop("id")] = entry
    return results, died, err


def _run_all(folder, cases, n_children=2):
    """Every case's result: ``n_children`` batches at once (both cores); a batch whose child died or
    hung is narrowed down by :func:`_isolate` until each culprit is named by its own fate."""
    batches = [cases[i::n_children] for i in range(n_children)]
    results = {}
    for batch, (got, died, _) in zip(batches, _parallel([(folder, b, BATCH_SECONDS) for b in batches])):
        results.update(got if died == 0 else _isolate(folder, batch, BATCH_SECONDS))
    return results


def _isolate(folder, batch, timeout):
    """Results of ``batch`` re-run; a case whose child dies or hangs alone gets ``"outcome": "died"``."""
    got, died, err = _run_batch(folder, batch, timeout)
    if died == 0:
        return got
    if len(batch) == 1:
        return {batch[0]["id"]: {"outcome": "died", "code": died, "stderr": err[-500:]}}
    if died == "timeout":  # the case that was running hangs: it goes alone, the rest go on
        left = [c for c in batch if c["id"] not in got]
        rest = _isolate(folder, left[1:], timeout) if left[1:] else {}
        return {**got, **_isolate(folder, left[:1], CASE_SECONDS), **rest}
    # a signal, perhaps at exit (heap corruption shows there, after every result): halve until one case is left
    half = len(batch) // 2
    return {**_isolate(folder, batch[:half], timeout), **_isolate(folder, batch[half:], timeout)}


def _parallel(jobs):
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(len(jobs)) as pool:
        return list(pool.map(lambda job: _run_batch(*job), jobs))


def _problem(case, result):
    """What is wrong with one outcome, or None."""
    kind = result["outcome"]
    if kind == "died":
        return f"the child died ({result['code']}): {result['stderr'][-200:]}"
    if kind == "ok":
        return None if result["finite"] else "accepted, but the result is not finite or not of shape (n_t, n_cells)"
    if kind == "exit":
        lines = result["stderr"].strip().splitlines()
        if result["code"] == 0:
            return None
        if result["code"] == 2 and len(lines) == 1 and "Traceback" not in result["stderr"]:
            return None
        if result["code"] == 1 and len(lines) == 1 and "became non-finite" in lines[0]:
            return None
        return f"exit code {result['code']} with stderr {result['stderr'][-300:]!r}"
    message = result["message"]
    if result["type"] == "NonFiniteStateError" and case["op"] == "resume":
        return None  # a valid file whose finite state overflows later: memdiff's own error, step and time named
    if result["type"] not in CLEAR:
        return f"{result['type']}: {message}"
    if "\n" in message or not any(s in message for s in NAMES_THE_FIELD):
        return f"{result['type']} without naming the field: {message!r}"
    return None


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    rng = random.Random(SEED)
    out = [case for name in CHECKPOINTS for case in _checkpoint_cases(folder, name, rng)]
    out += [case for name in SOLUTIONS for case in _solution_cases(folder, name, rng)]
    for i, case in enumerate(out):
        case["id"] = i
    return folder, out


def test_mutated_files_never_crash_and_are_refused_by_name(cases):
    """Every mutation: no signal, no hang, and either a valid file read back finite or one line
    naming the field (ValueError, TypeError or OSError; a resumed run whose state overflows later
    is memdiff's NonFiniteStateError)."""
    folder, all_cases = cases
    start = time.perf_counter()
    results = _run_all(folder, all_cases)
    wall = time.perf_counter() - start
    problems = [f"{c['file']} [{c['label']}]: {_problem(c, results[c['id']])}" for c in all_cases
                if _problem(c, results[c["id"]]) is not None]
    assert not problems, f"{len(problems)} of {len(all_cases)} cases:\n" + "\n".join(problems[:40])
    n_resume = sum(c["op"] == "resume" for c in all_cases)
    assert n_resume >= 500 and len(all_cases) - n_resume >= 200, (n_resume, len(all_cases))
    accepted = [c for c in all_cases if results[c["id"]]["outcome"] == "ok"]
    # the valid copies read back, and most mutations are refused: the test can tell the two apart
    assert all(results[c["id"]]["outcome"] == "ok" for c in all_cases if c["label"] == "valid copy")
    assert len(accepted) < 0.25 * len(all_cases), len(accepted)
    # issue 17's corruptions, and edits only the digest tells, are all refused (a flipped bit loaded silently)
    issue = [c for c in all_cases if c["label"].startswith(("issue 17", "digest only"))]
    silent = [f"{c['file']} [{c['label']}]" for c in issue if results[c["id"]]["outcome"] == "ok"]
    assert len(issue) >= 80 and not silent, f"{len(silent)} of {len(issue)} loaded: " + ", ".join(silent[:20])
    print(f"{len(all_cases)} cases ({n_resume} checkpoints, {len(issue)} of issue 17 and the digest) in {wall:.1f} s; "
          f"{len(accepted)} read back as valid")


def test_memdiff_solve_resume_on_mutated_checkpoints_exits_2_with_one_line_or_0(cases):
    """The command line on a sample of the mutated checkpoints, each in its own process: exit 0, or
    2 with one line on stderr (1 with one line for a state that overflows later), never a traceback."""
    folder, all_cases = cases
    rng = random.Random(SEED + 1)
    sample = rng.sample([c for c in all_cases if c["op"] == "resume"], 40)
    sample += [c for c in all_cases if c["op"] == "resume" and c["label"] == "valid copy"]
    cli = [{**c, "op": "cli", "id": 10**6 + i} for i, c in enumerate(sample)]
    results, died, err = _run_batch(folder, cli, BATCH_SECONDS)
    assert died == 0, err[-2000:]
    problems = [f"{c['file']} [{c['label']}]: {_problem(c, results[c['id']])}" for c in cli if _problem(c, results[c["id"]])]
    assert not problems, "\n".join(problems)
    codes = [results[c["id"]]["code"] for c in cli]
    assert 0 in codes and 2 in codes, codes


def test_memdiff_info_and_msd_on_mutated_solution_files_exit_2_with_one_line_or_0(cases):
    """``memdiff info FILE`` on every mutated solution file and ``memdiff msd FILE`` on issue 17's, the
    digest's, the valid copies and 100 others, as the entry point calls ``main`` (in a child process;
    the test above loads each file in a child too): exit 0, or 2 with one line on stderr, never a
    traceback."""
    folder, all_cases = cases
    loads = [c for c in all_cases if c["op"] == "load"]
    named = [c for c in loads if c["label"].startswith(("issue 17", "digest")) or c["label"] == "valid copy"]
    others = random.Random(SEED + 2).sample([c for c in loads if c not in named], 100)
    runs = [("info", c) for c in loads] + [("msd", c) for c in named + others]
    cli = [{**c, "op": "main", "argv": [command, c["path"]], "id": 2 * 10**6 + i} for i, (command, c) in enumerate(runs)]
    start = time.perf_counter()
    results, died, err = _run_batch(folder, cli, BATCH_SECONDS)
    assert died == 0, err[-2000:]
    problems = [f"{c['file']} [{c['argv'][0]} {c['label']}]: {_problem(c, results[c['id']])}" for c in cli
                if _problem(c, results[c["id"]])]
    assert not problems, f"{len(problems)} of {len(cli)} runs:\n" + "\n".join(problems[:40])
    codes = [results[c["id"]]["code"] for c in cli]
    issue = [c for c in cli if c["label"].startswith(("issue 17", "digest only"))]
    assert len(issue) >= 100 and all(results[c["id"]]["code"] == 2 for c in issue)
    assert all(results[c["id"]]["code"] == 0 for c in cli if c["label"] == "valid copy")
    print(f"{len(cli)} runs of memdiff info/msd ({len(loads)} files) in {time.perf_counter() - start:.1f} s: "
          f"{codes.count(0)} exit 0, {codes.count(2)} exit 2 with one line")
