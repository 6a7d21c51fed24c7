"""Self-describing files: round trips, atomic writes, and bad files."""

from __future__ import annotations

import json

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

    def boom(self, target, *args, **kwargs):
        with open(target, "wb") as f:
            f.write(b"CDF\x02 half a file")  # a crash in the middle of writing
        raise OSError("disk full")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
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
