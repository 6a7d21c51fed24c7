"""Self-describing files: round trips, atomic writes, and bad files."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

xr = pytest.importorskip("xarray")

import memdiff  # noqa: E402
from memdiff import TimeGrid, kernels  # noqa: E402

CASES = [
    (kernels.Fickian(0.7), "exponential", None),
    (kernels.Jeffreys(1.0, 50.0, 1 / 9), "exponential", None),
    (kernels.Jeffreys(1.0, 50.0, 1 / 9), "product", None),
    (kernels.PowerLaw(1.0, 0.4), "gl", None),
    (kernels.PowerLaw(1.0, 0.4), "l1", None),
    (kernels.PowerLaw(1.0, 0.4), "soe", None),
    (kernels.PowerLaw(0.8, 2 / 3), "soe", TimeGrid.graded(0.1, 50, 2.5)),
]


def _solve(kern, scheme, tg):
    grid = memdiff.Grid(24, L=1.5)
    c0 = np.where(np.abs(grid.z) < 0.3, 1.0, 0.0)
    if tg is None:
        return memdiff.solve(kern, grid, c0, t_final=0.1, dt=0.002, scheme=scheme)
    return memdiff.solve(kern, grid, c0, time_grid=tg, scheme=scheme)


@pytest.mark.parametrize("kern,scheme,tg", CASES, ids=[f"{type(k).__name__}-{s}-{'graded' if g else 'uniform'}" for k, s, g in CASES])
def test_round_trip_is_bit_identical(kern, scheme, tg, tmp_path):
    sol = _solve(kern, scheme, tg)
    path = sol.save(tmp_path / "run.nc")
    back = memdiff.load(path)
    for name in ("t", "z", "c"):
        assert np.array_equal(getattr(back, name), getattr(sol, name))
    assert np.array_equal(back.time_grid.t, sol.time_grid.t)
    assert back.kernel == sol.kernel and type(back.kernel) is type(sol.kernel)
    assert (back.scheme, back.dt, back.n_steps, back.wall_time, back.tol) == (sol.scheme, sol.dt, sol.n_steps, sol.wall_time, sol.tol)
    assert (sol.tol is not None) == (scheme == "soe")
    assert back.grid == sol.grid
    np.testing.assert_array_equal(back.msd(), sol.msd())


def test_dataset_is_self_describing():
    sol = _solve(kernels.Jeffreys(1.0, 50.0, 1 / 9), "exponential", None)
    ds = sol.to_xarray()
    assert ds["c"].dims == ("t", "z") and ds["c"].shape == sol.c.shape
    assert ds["t"].attrs["long_name"] == "time" and "units" in ds["z"].attrs
    assert ds.attrs["kernel"] == "jeffreys" and json.loads(ds.attrs["kernel_params"]) == {"D": 1.0, "k": 50.0, "beta": 1 / 9}
    assert ds.attrs["scheme"] == "exponential" and ds.attrs["memdiff_version"] == memdiff.__version__
    assert ds.attrs["created"].endswith("+00:00")


def test_failed_write_leaves_the_old_file_intact(tmp_path, monkeypatch):
    sol = _solve(kernels.Fickian(0.7), "exponential", None)
    path = tmp_path / "run.nc"
    sol.save(path)
    before = path.read_bytes()

    def boom(target, *args, **kwargs):
        with open(target, "wb") as f:
            f.write(b"CDF\x02 half a file")  # a crash in the middle of writing
        raise OSError("disk full")

    monkeypatch.setattr("memdiff._netcdf.write_netcdf3", boom)
    with pytest.raises(OSError, match="disk full"):
        sol.save(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]  # no temporary left behind


def test_truncated_and_foreign_files_give_clear_errors(tmp_path):
    sol = _solve(kernels.Fickian(0.7), "exponential", None)
    good = sol.save(tmp_path / "run.nc")
    cut = tmp_path / "cut.nc"
    cut.write_bytes(good.read_bytes()[: len(good.read_bytes()) // 3])
    with pytest.raises(ValueError, match="is not a readable memdiff file"):
        memdiff.load(cut)
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"x": ("n", np.arange(3.0))}).to_netcdf(foreign, engine="scipy")
    with pytest.raises(ValueError, match="is not a memdiff solution file"):
        memdiff.load(foreign)
    text = tmp_path / "notes.txt"
    text.write_text("hello")
    with pytest.raises(ValueError, match="is not a readable memdiff file"):
        memdiff.load(text)
    with pytest.raises(ValueError, match="^path: no file at"):
        memdiff.load(tmp_path / "missing.nc")
    with pytest.raises(ValueError, match="^path: the folder"):
        sol.save(tmp_path / "nowhere" / "run.nc")


def test_non_netcdf_paths_give_one_clear_line(tmp_path):
    """Checked before xarray and scipy look (a text file used to surface scipy's two-line message,
    cut after its first line with a parenthesis left open)."""
    good = _solve(kernels.Fickian(0.7), "exponential", None).save(tmp_path / "run.nc")
    (tmp_path / "notes.txt").write_text("hello\nworld\n")
    (tmp_path / "empty.nc").write_bytes(b"")
    (tmp_path / "h5.nc").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(100))
    (tmp_path / "bad.nc").write_bytes(b"CDF\x02" + b"garbage")
    (tmp_path / "cut.nc").write_bytes(good.read_bytes()[:200])
    (tmp_path / "folder").mkdir()
    cases = {
        "notes.txt": r"^'.*notes.txt' is not a readable memdiff file \(not NetCDF: no NetCDF signature at its start\)$",
        "empty.nc": r"^'.*empty.nc' is not a readable memdiff file \(it is empty\)$",
        "h5.nc": r"^'.*h5.nc' is not a readable memdiff file \(NetCDF-4/HDF5; memdiff writes NetCDF 3\)$",
        "bad.nc": r"^'.*bad.nc' is not a readable memdiff file \(damaged NetCDF: [^()\n]+\)$",
        "cut.nc": r"^'.*cut.nc' is not a readable memdiff file \(damaged NetCDF: [^()\n]+\)$",
        "folder": r"^path: '.*folder' is a directory, not a memdiff file$",
        "missing.nc": r"^path: no file at '.*missing.nc'$",
    }
    for name, pattern in cases.items():
        with pytest.raises(ValueError, match=pattern):
            memdiff.load(tmp_path / name)


_UMASK_SCRIPT = """
import os, sys
import numpy as np
import memdiff
from memdiff import _files, kernels
if sys.argv[1] == "fallback":
    _files.PROC_STATUS = "/nonexistent/status"  # as on a system without /proc
grid = memdiff.Grid(8)
for umask in sys.argv[2:]:
    os.umask(int(umask, 8))
    sol = memdiff.solve(kernels.Fickian(1.0), grid, np.ones(8), t_final=1.0, dt=0.01, checkpoint=f"{umask}.ckpt",
                        checkpoint_every=30)
    sol.save(f"{umask}.nc")
    sol.save(f"{umask}.nc")  # over an existing file, too
    print(oct(os.stat(f"{umask}.nc").st_mode & 0o777), oct(os.stat(f"{umask}.ckpt").st_mode & 0o777), oct(os.umask(0)))
"""


@pytest.mark.parametrize("how, umasks", [("proc", ["0o22", "0o77", "0o2"]), ("fallback", ["0o77"])])
def test_written_files_honour_the_umask(tmp_path, how, umasks):
    """Solution files and checkpoints get 0o666 & ~umask, like any program's files (mkstemp made them
    0o600). The umask is read from /proc/self/status at each write (so a later change counts), or
    set-and-restored once where there is none; it is left unchanged either way."""
    import subprocess
    import sys

    if how == "proc" and not os.path.exists("/proc/self/status"):
        pytest.skip("no /proc on this system")
    r = subprocess.run([sys.executable, "-c", _UMASK_SCRIPT, how, *umasks], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    expected = [[oct(0o666 & ~int(u, 8)), oct(0o666 & ~int(u, 8)), oct(int(u, 8))] for u in umasks]
    assert [line.split() for line in r.stdout.splitlines()] == expected


def test_default_power_law_scheme_switches_to_soe_above_the_threshold():
    """scheme=None: l1 up to quadrature.SOE_ABOVE_STEPS steps, soe beyond (measured crossover), and
    the name that ran is the one the solution and its file record; soe agrees with l1 to its tol."""
    from memdiff import quadrature

    n = quadrature.SOE_ABOVE_STEPS
    kern = kernels.PowerLaw(1.0, 0.5)
    grid = memdiff.Grid(16)
    c0 = np.where(np.abs(grid.z) < 0.25, 2.0, 0.0)
    below = memdiff.solve(kern, grid, c0, t_final=1.0, dt=1.0 / n, save_at=[0.0, 0.5, 1.0])
    above = memdiff.solve(kern, grid, c0, t_final=1.0, dt=1.0 / (n + 1), save_at=[0.0, 0.5, 1.0])
    assert below.n_steps == n and below.scheme == "l1" and below.tol is None
    assert above.n_steps == n + 1 and above.scheme == "soe" and above.tol == 1e-10
    assert above.to_xarray().attrs["scheme"] == "soe" and below.to_xarray().attrs["scheme"] == "l1"
    direct = memdiff.solve(kern, grid, c0, t_final=1.0, dt=1.0 / (n + 1), scheme="l1", save_at=[0.0, 0.5, 1.0])
    np.testing.assert_allclose(above.c, direct.c, rtol=1e-8, atol=1e-8 * np.abs(direct.c).max())
    # an SOE tolerance asks for soe at any size; Jeffreys is unaffected
    assert memdiff.solve(kern, grid, c0, t_final=1.0, dt=0.1, tol=1e-8).scheme == "soe"
    assert memdiff.solve(kernels.Jeffreys(1.0, 20.0, 0.2), grid, c0, t_final=1.0, dt=1.0 / (n + 1)).scheme == "exponential"
    assert quadrature.select(kern, n_steps=n).name == "l1" and quadrature.select(kern, n_steps=n + 1).name == "soe"
    assert quadrature.select(kern).name == "l1"


# --- a solution file is input: every field checked against the others --------------------------------


@pytest.fixture(scope="module")
def saved_files(tmp_path_factory):
    """Real solution files on 24 cells: soe (uniform, with tol), gl (uniform-only) and l1 on a graded grid."""
    folder = tmp_path_factory.mktemp("solutions")
    return {name: _solve(*case).save(folder / f"{name}.nc") for name, case in
            {"soe": CASES[5], "gl": CASES[3], "graded": CASES[6]}.items()}


def _rewritten(src, out, attrs=None, drop=(), dims=None, **arrays):
    """``src`` with attributes ``attrs`` changed (None deletes), variables ``arrays`` replaced and ``drop``
    left out, written with scipy's NetCDF 3 writer (the engine memdiff uses)."""
    from scipy.io import netcdf_file

    with xr.open_dataset(src, engine="scipy", mask_and_scale=False, decode_times=False) as ds:
        ds.load()
        parts = {k: np.array(ds[k].values) for k in ("c", "t", "z", "step_times")}
        meta = dict(ds.attrs)
    meta.update(attrs or {})
    parts.update(arrays)
    dims = {"c": ("t", "z"), "t": ("t",), "z": ("z",), "step_times": ("step",), **(dims or {})}
    with netcdf_file(out, "w", version=2) as nc:
        for key, value in meta.items():
            if value is not None:  # a Python float would be written as float32
                setattr(nc, key, np.float64(value) if isinstance(value, float) else value)
        for name, arr in parts.items():
            if name in drop:
                continue
            for dim, n in zip(dims[name], arr.shape):
                if dim not in nc.dimensions:
                    nc.createDimension(dim, n)
            nc.createVariable(name, arr.dtype, dims[name])[:] = arr
    return out


FILE_CASES = [  # (file, changes, what the message says)
    ("gl", dict(attrs={"kernel": "nope"}), r"file attribute 'kernel': must be a registered kernel \(.*power_law.*\), got "
                                           r"'nope' \(is the package that provides it installed\?\)$"),
    ("gl", dict(attrs={"kernel": 5}), r"file attribute 'kernel': must be a non-empty string, got 5$"),
    ("gl", dict(attrs={"kernel_params": "{"}), r"'kernel_params': must be a JSON object of names and finite numbers, "
                                               r"e.g. \{\"D\": 1.0\}, got '\{'$"),
    ("gl", dict(attrs={"kernel_params": '{"D_alpha": NaN, "alpha": 0.4}'}), r"'kernel_params': must be .*, got 'D_alpha': nan$"),
    ("gl", dict(attrs={"kernel_params": '{"D_alpha": 1.0, "alpha": 1.5}'}), r"'kernel_params': must be parameters that kernel "
                                                                            r"'power_law' accepts, got .*alpha must be"),
    ("gl", dict(attrs={"scheme": "nope"}), r"file attribute 'scheme': must be one of 'exponential', 'gl', 'l1', 'product', "
                                           r"'soe', 'time_change', got 'nope'$"),
    ("gl", dict(attrs={"scheme": "exponential"}), r"'scheme': must be a scheme for kernel 'power_law' \(gl, l1, soe\), got "
                                                  r"'exponential'$"),
    ("gl", dict(attrs={"n_cells": np.int32(25)}), r"file attribute 'n_cells': must be the length of z, 24, got 25$"),
    ("gl", dict(attrs={"n_cells": np.int32(1)}), r"file attribute 'n_cells': must be an integer >= 2, got 1$"),
    ("gl", dict(attrs={"n_cells": 24.0}), r"file attribute 'n_cells': must be an integer >= 2, got 24.0$"),
    ("gl", dict(attrs={"L": -1.5}), r"file attribute 'L': must be a finite number > 0, got -1.5$"),
    ("gl", dict(attrs={"L": 3.0}), r"file variable 'z': must be the centres of 24 cells on \[-L, L\] = \[-3, 3\], got "
                                   r"-1.4375 where the centre is -2.875$"),
    ("gl", dict(attrs={"n_steps": np.int32(49)}), r"file attribute 'n_steps': must be len\(step_times\) - 1 = 50, got 49$"),
    ("gl", dict(attrs={"dt": 0.5}), r"file attribute 'dt': must be the largest step of step_times, 0.002.*, got 0.5$"),
    ("gl", dict(attrs={"dt": float("nan")}), r"file attribute 'dt': must be a finite number > 0, got nan$"),
    ("gl", dict(attrs={"wall_time": -1.0}), r"file attribute 'wall_time': must be a finite number >= 0, got -1.0$"),
    ("gl", dict(attrs={"grading": 0.5}), r"file attribute 'grading': must be a finite number >= 1, got 0.5$"),
    ("gl", dict(attrs={"time_grid_uniform": np.int32(0)}), r"file attribute 'time_grid_uniform': must be 1 for scheme 'gl' "
                                                           r"\(uniform-only\), got 0$"),
    ("graded", dict(attrs={"time_grid_uniform": np.int32(1)}), r"'time_grid_uniform': must be 0 for step times that are not "
                                                               r"equal to rounding, got 1 \(equal_steps: "),
    ("gl", dict(attrs={"time_grid_uniform": np.int32(2)}), r"'time_grid_uniform': must be an integer in \[0, 1\], got 2$"),
    ("gl", dict(attrs={"tol": 1e-10}), r"file attribute 'tol': must be absent for scheme 'gl' \(it takes no "
                                       r"tolerance\), got 1e-10$"),
    ("soe", dict(attrs={"tol": None}), r"file attribute 'tol': must be present, got no such attribute$"),
    ("soe", dict(attrs={"tol": 2.0}), r"file attribute 'tol': must be a finite number > 0 and < 1, got 2.0$"),
    ("gl", dict(attrs={"memdiff_format": np.array([1, 2], dtype=np.int32)}), r"is not a memdiff solution file \(no "
                                                                             r"'memdiff-solution-1' format attribute\)$"),
    ("gl", dict(drop=("c",)), r"file variable 'c': must be present, got no such variable$"),
    ("gl", dict(drop=("step_times",)), r"file variable 'step_times': must be present, got no such variable$"),
    ("gl", dict(c=np.zeros((24, 51)), dims={"c": ("z", "t")}), r"file variable 'c': must be of dimensions \('t', 'z'\), "
                                                               r"got \('z', 't'\)$"),
    ("gl", dict(c=np.full((51, 24), np.nan)), r"file variable 'c': must be finite, got nan at flat index 0$"),
    ("gl", dict(c=np.zeros((51, 24), dtype=np.float32)), r"file variable 'c': must be an array of float64, got dtype float32$"),
    ("gl", dict(c=np.zeros((51, 24), dtype=np.int32)), r"file variable 'c': must be an array of float64, got dtype int32$"),
    ("gl", dict(z=np.r_[np.inf, np.zeros(23)]), r"file variable 'z': must be finite, got inf at flat index 0$"),
    ("gl", dict(step_times=np.r_[0.0, 0.002, 0.002, np.linspace(0.006, 0.1, 48)]),
     r"file variable 'step_times': must be strictly increasing, got 0.002 then 0.002 at index 1$"),
    ("gl", dict(step_times=np.linspace(0.001, 0.1, 51)), r"'step_times': must be step times starting at 0, got 0.001$"),
    ("gl", dict(step_times=np.r_[0.0, np.nan, np.linspace(0.004, 0.1, 49)]), r"'step_times': must be finite, got nan at flat"),
    ("gl", dict(t=np.r_[0.0, 0.0011, np.linspace(0.004, 0.1, 49)]), r"file variable 't': must be saved times that are step "
                                                                    r"times \(of step_times\), got 0.0011$"),
    ("gl", dict(t=np.zeros(0), c=np.zeros((0, 24))), r"file variable 't': must be at least one saved time, got none$"),
    ("gl", dict(t=np.arange(51, dtype=np.int32)), r"file variable 't': must be an array of float64, got dtype int32$"),
    ("gl", dict(step_times=np.zeros(1), attrs={"n_steps": np.int32(0)}), r"file variable 'step_times': must be 2 to 1000000001 "
                                                                         r"step times in one dimension, got shape \(1,\)$"),
    ("gl", dict(t=np.r_[0.002, 0.0, np.linspace(0.004, 0.1, 49)]), r"file variable 't': must be strictly increasing, got "
                                                                   r"0.002 then 0.0 at index 0$"),
]


@pytest.mark.parametrize("name, changes, pattern", FILE_CASES, ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(FILE_CASES)])
def test_solution_file_fields_are_checked_against_each_other(saved_files, tmp_path, name, changes, pattern):
    """Kernel and scheme registered and compatible, the grid from n_cells and L matching z and the width
    of c, finite increasing step times agreeing with n_steps, dt and time_grid_uniform, saved times among
    them, c finite float64 on dimensions (t, z), tol present exactly for soe: one line naming the field."""
    path = _rewritten(saved_files[name], tmp_path / "bad.nc", **changes)
    with pytest.raises(ValueError) as info:
        memdiff.load(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{str(path)!r}"), message
    assert re.search(pattern, message), message


def test_a_file_rewritten_unchanged_or_with_fewer_saves_loads_equal(saved_files, tmp_path):
    """The checks accept what memdiff writes, and a consistent edit: fewer saved times (without the digest,
    which the edit would contradict)."""
    sol = memdiff.load(saved_files["graded"])
    same = memdiff.load(_rewritten(saved_files["graded"], tmp_path / "same.nc"))
    np.testing.assert_array_equal(same.c, sol.c)
    assert np.array_equal(same.time_grid.t, sol.time_grid.t) and not same.time_grid.is_uniform and same.tol == sol.tol
    with xr.open_dataset(saved_files["gl"], engine="scipy") as ds:
        t, c = ds["t"].values[::10], ds["c"].values[::10]
    fewer = memdiff.load(_rewritten(saved_files["gl"], tmp_path / "fewer.nc", t=t, c=c, attrs={"data_sha256": None}))
    np.testing.assert_array_equal(fewer.c, c)
    assert np.all(np.isfinite(fewer.msd()))


# --- issue 17: the corruptions the issue lists, and a digest of what was written ---------------------


def _cli(*args) -> tuple[int, str]:
    """``memdiff ARGS`` in this process (``cli.main``, as the entry point calls it): exit code and stderr.
    An exception that ``main`` lets through fails the test, as a traceback would in a shell."""
    import contextlib
    import io

    from memdiff import cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(list(args))
        except SystemExit as stop:  # argparse
            code = stop.code if isinstance(stop.code, int) else 1
    return code, err.getvalue()


def _bit_flipped(raw: bytes, values: np.ndarray, index: int = 0) -> bytes:
    """``raw`` with the lowest bit of ``values.ravel()[index]`` flipped where the file stores it (NetCDF 3:
    big-endian float64): that value changed by one ulp, nothing else."""
    at = raw.find(np.ascontiguousarray(values, dtype=">f8").tobytes())
    assert at > 0, "the array's bytes are not in the file"
    j = at + 8 * index + 7
    return raw[:j] + bytes([raw[j] ^ 1]) + raw[j + 1:]


def _arrays(path):
    with xr.open_dataset(path, engine="scipy", mask_and_scale=False, decode_times=False) as ds:
        return {k: np.array(ds[k].values) for k in ("c", "t", "z", "step_times")}


def _issue_file(src, out, case):
    """The corruption ``case`` of the issue applied to the file ``src``, written to ``out``."""
    raw = src.read_bytes()
    a = _arrays(src)
    nested = "[" * 100_000 + "]" * 100_000
    if case == "cut to 100 bytes":
        out.write_bytes(raw[:100])
        return out
    if case == "a flipped bit in c":
        out.write_bytes(_bit_flipped(raw, a["c"], int(np.flatnonzero(a["c"])[0])))
        return out
    changes = {
        "n_cells half the columns": dict(attrs={"n_cells": np.int32(12)}),
        "a wrong L": dict(attrs={"L": 3.0}),
        "z scaled": dict(z=a["z"] * (1 + 1e-7)),
        "t reversed": dict(t=a["t"][::-1].copy(), c=a["c"][::-1].copy()),
        "attribute L missing": dict(attrs={"L": None}),
        "kernel_params nested 1e5 deep": dict(attrs={"kernel_params": nested}),
        "kernel nested 1e5 deep": dict(attrs={"kernel": nested}),
    }[case]
    return _rewritten(src, out, **changes)


ISSUE_17 = {  # the issue's corruption: what the one line says
    "n_cells half the columns": r"file attribute 'n_cells': must be the length of z, 24, got 12$",
    "a wrong L": r"file variable 'z': must be the centres of 24 cells on \[-L, L\] = \[-3, 3\], got ",
    "z scaled": r"file variable 'z': must be the centres of 24 cells on \[-L, L\] = \[-1.5, 1.5\], got ",
    "t reversed": r"file variable 't': must be strictly increasing, got 0.1 then 0.098 at index 0$",
    "a flipped bit in c": r"file attribute 'data_sha256': must be the SHA-256 of the variables and run attributes as "
                          r"written \(the file changed after writing: they now hash to [0-9a-f]{16}\.\.\.\), got '[0-9a-f]{64}'$",
    "attribute L missing": r"file attribute 'L': must be present, got no such attribute$",
    "cut to 100 bytes": r" is not a readable memdiff file \(damaged NetCDF: [^\n]+\)$",
    "kernel_params nested 1e5 deep": r"file attribute 'kernel_params': must be a JSON object of names and finite numbers, "
                                     r"e.g. \{\"D\": 1.0\}, of at most 10000 characters, got '\[+\.\.\. \(200000 characters\)$",
    "kernel nested 1e5 deep": r"file attribute 'kernel': must be a registered kernel \(.*fickian.*\), got '\[+\.\.\. "
                              r"\(is the package that provides it installed\?\)$",
}


@pytest.mark.parametrize("case", list(ISSUE_17))
def test_the_corrupted_files_of_issue_17_are_refused_in_one_line(saved_files, tmp_path, case):
    """Each corruption the issue lists: ``load`` raises one short ValueError line naming the file and the
    field, and ``memdiff info`` and ``memdiff msd`` end with exit 2 and that line on stderr. (A flipped
    bit in c loaded silently; a missing attribute said "got None"; 200,000 characters of nested JSON in
    the kernel's name were quoted whole.)"""
    path = _issue_file(saved_files["gl"], tmp_path / "bad.nc", case)
    with pytest.raises(ValueError) as info:
        memdiff.load(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(repr(str(path))) and len(message) < 500, message
    assert re.search(ISSUE_17[case], message), message
    for command in ("info", "msd"):
        code, err = _cli(command, str(path))
        assert code == 2 and err == f"memdiff {command}: error: {message}\n", (code, err)


def _digest(path) -> str:
    """The digest as memdiff.io documents it, computed here from the file independently of memdiff."""
    import hashlib

    with xr.open_dataset(path, engine="scipy", mask_and_scale=False, decode_times=False) as ds:
        arrays = {k: np.array(ds[k].values) for k in ("c", "t", "z", "step_times")}
        attrs = dict(ds.attrs)
    h = hashlib.sha256(b"memdiff-solution-digest-1\n")
    for name, arr in arrays.items():
        h.update(f"{name} {arr.shape}\n".encode())
        h.update(np.ascontiguousarray(arr, dtype=">f8").tobytes())
    run = ["memdiff_format", "kernel", "kernel_params", "scheme", "n_cells", "L", "dt", "n_steps", "wall_time", "grading",
           "time_grid_uniform", "tol"]
    native = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in attrs.items()}
    h.update(json.dumps([[k, native.get(k)] for k in run]).encode())
    return h.hexdigest()


@pytest.mark.parametrize("name", ["gl", "soe", "graded"])
def test_a_file_records_the_sha256_of_its_variables_and_run_attributes(saved_files, name):
    """``data_sha256``: SHA-256 of c, t, z and step_times (name, shape, big-endian float64 bytes) and of the
    attributes ``load`` reads, as a JSON list of [name, value] (an absent tol as null)."""
    with xr.open_dataset(saved_files[name], engine="scipy") as ds:
        recorded = ds.attrs["data_sha256"]
    assert re.fullmatch(r"[0-9a-f]{64}", recorded) and recorded == _digest(saved_files[name])
    assert memdiff.load(saved_files[name]).to_xarray().attrs["data_sha256"] == recorded  # a round trip keeps it


def _after_writing(src, out, case):
    """``src`` changed after writing in a way every other check accepts, its digest kept."""
    a = _arrays(src)
    raw = src.read_bytes()
    if case in ("c: one ulp", "z: one ulp"):
        var = case[0]
        out.write_bytes(_bit_flipped(raw, a[var], int(np.flatnonzero(a[var])[-1])))
        return out
    changes = {
        "L: one ulp": dict(attrs={"L": float(np.nextafter(1.5, 2.0))}),
        "scheme: gl to l1": dict(attrs={"scheme": "l1"}),
        "kernel_params: alpha 0.4 to 0.45": dict(attrs={"kernel_params": '{"D_alpha": 1.0, "alpha": 0.45}'}),
        "wall_time: doubled": dict(attrs={"wall_time": 2.0 * float(memdiff.load(src).wall_time) + 1.0}),
        "t and c: every 10th save kept": dict(t=a["t"][::10].copy(), c=a["c"][::10].copy()),
    }[case]
    return _rewritten(src, out, **changes)


@pytest.mark.parametrize("case", ["c: one ulp", "z: one ulp", "L: one ulp", "scheme: gl to l1",
                                  "kernel_params: alpha 0.4 to 0.45", "wall_time: doubled", "t and c: every 10th save kept"])
def test_a_file_changed_after_writing_is_refused_by_its_digest(saved_files, tmp_path, case):
    """Changes that leave a consistent file (a datum one ulp off, another valid scheme or parameter) loaded
    silently as a different solution; the digest written with the file names them."""
    path = _after_writing(saved_files["gl"], tmp_path / "changed.nc", case)
    with pytest.raises(ValueError, match=r"^'.*changed.nc': file attribute 'data_sha256': must be the SHA-256 of the "
                                         r"variables and run attributes as written \(the file changed after writing: "
                                         r"they now hash to [0-9a-f]{16}\.\.\.\), got '[0-9a-f]{64}'$"):
        memdiff.load(path)
    code, err = _cli("info", str(path))
    assert code == 2 and err.count("\n") == 1 and "'data_sha256'" in err, (code, err)
    # without its digest (a file written before memdiff wrote one) the same file loads
    memdiff.load(_rewritten(path, tmp_path / "undigested.nc", attrs={"data_sha256": None}))


@pytest.mark.parametrize("value, pattern", [
    ("x", r"must be a SHA-256 digest \(64 hexadecimal digits\), got 'x'$"),
    ("", r"must be a SHA-256 digest \(64 hexadecimal digits\), got ''$"),
    ("g" * 64, r"must be a SHA-256 digest \(64 hexadecimal digits\), got 'g{64}'$"),
    (np.int32(7), r"must be a SHA-256 digest \(64 hexadecimal digits\), got 7$"),
    ("0" * 64, r"must be the SHA-256 of the variables and run attributes as written .*, got '0{64}'$"),
])
def test_a_damaged_digest_is_refused(saved_files, tmp_path, value, pattern):
    path = _rewritten(saved_files["gl"], tmp_path / "bad.nc", attrs={"data_sha256": value})
    with pytest.raises(ValueError, match=r"file attribute 'data_sha256': " + pattern):
        memdiff.load(path)


@pytest.mark.parametrize("name", ["gl", "soe", "graded"])
def test_a_file_without_a_digest_loads_as_before(saved_files, tmp_path, name):
    """Files written before memdiff recorded ``data_sha256`` load unchanged (their other fields checked
    as ever); saving the result writes a digest."""
    old = _rewritten(saved_files[name], tmp_path / "old.nc", attrs={"data_sha256": None})
    with xr.open_dataset(old, engine="scipy") as ds:
        assert "data_sha256" not in ds.attrs
    sol, back = memdiff.load(saved_files[name]), memdiff.load(old)
    for field in ("t", "z", "c"):
        assert np.array_equal(getattr(back, field), getattr(sol, field))
    assert (back.kernel, back.scheme, back.grid, back.tol) == (sol.kernel, sol.scheme, sol.grid, sol.tol)
    assert back.save(tmp_path / "new.nc") and _digest(tmp_path / "new.nc") == _digest(saved_files[name])


RUN_ATTRIBUTES = ["kernel", "kernel_params", "scheme", "n_cells", "L", "n_steps", "dt", "wall_time", "grading",
                  "time_grid_uniform"]


@pytest.mark.parametrize("name, attribute", [("gl", a) for a in RUN_ATTRIBUTES] + [("soe", "tol")])
def test_a_missing_attribute_is_named_as_missing(saved_files, tmp_path, name, attribute):
    """Each attribute ``load`` reads: one line saying it is absent (not "got None", a value no NetCDF
    attribute can hold)."""
    path = _rewritten(saved_files[name], tmp_path / "bad.nc", attrs={attribute: None})
    with pytest.raises(ValueError, match=rf"^'.*bad.nc': file attribute '{attribute}': must be present, got no such "
                                         rf"attribute$"):
        memdiff.load(path)


@pytest.mark.parametrize("variable", ["c", "t", "z", "step_times"])
def test_a_missing_variable_is_named_as_missing(saved_files, tmp_path, variable):
    path = _rewritten(saved_files["gl"], tmp_path / "bad.nc", drop=(variable,))
    with pytest.raises(ValueError, match=rf"^'.*bad.nc': file variable '{variable}': must be present, got no such "
                                         rf"variable$"):
        memdiff.load(path)


def test_saving_and_loading_need_no_xarray(tmp_path):
    """save and load go through scipy.io.netcdf_file alone: xarray (and the dask it probes for)
    stay unimported, which is seconds off every `memdiff info`/`msd`/`solve`; xarray still reads the
    file as the dataset to_xarray gives."""
    path = tmp_path / "run.nc"
    code = (f"import sys, numpy as np, memdiff\n"
            f"sol = memdiff.solve(memdiff.kernels.Jeffreys(1.0, 20.0, 0.1), memdiff.Grid(12), np.ones(12), t_final=0.1, "
            f"dt=0.01)\n"
            f"sol.save({str(path)!r}); back = memdiff.load({str(path)!r})\n"
            f"assert np.array_equal(back.c, sol.c)\n"
            f"print(sorted(m for m in ('xarray', 'dask', 'pandas') if m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
    with xr.open_dataset(path, engine="scipy") as ds:
        expected = memdiff.load(path).to_xarray()
        xr.testing.assert_identical(ds.drop_attrs(), expected.drop_attrs())
        assert {k: v for k, v in ds.attrs.items() if k != "created"} == {k: v for k, v in expected.attrs.items()
                                                                         if k != "created"}
