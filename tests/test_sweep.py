"""Parameter sweeps: serial, thread pool and a real dask.distributed LocalCluster agree exactly."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

xr = pytest.importorskip("xarray")

import memdiff  # noqa: E402

SPEC = memdiff.SolveSpec(kernel="jeffreys", params=dict(D=1.0), n_cells=40, t_final=0.5, n_steps=200)
GRID = {"k": [10.0, 50.0], "beta": [0.1, -1.0, 0.3]}  # beta = -1 is invalid: that point must fail alone


def _sweep(*args, **kwargs):
    """memdiff.sweep over GRID: on this short tumbler all four valid points spread to the walls
    (wall_time 0.019-0.033) inside the default fit window [0.05, 1], and the sweep says so."""
    with pytest.warns(RuntimeWarning, match=r"^4 of 6 sweep points fit windows \[0.05, 1\] that reach the walls"):
        return memdiff.sweep(*args, **kwargs)


def _check(ds):
    assert ds["msd"].dims == ("k", "beta", "t") and ds["exponent"].dims == ("k", "beta")
    failed = ds["failed"].values
    assert failed.sum() == 2 and failed[:, 1].all()
    failures = json.loads(ds.attrs["failures"])
    assert {f["params"]["beta"] for f in failures} == {-1.0}
    assert all("beta must be a finite number > 0" in f["error"] for f in failures)
    assert np.isnan(ds["exponent"].values[:, 1]).all() and np.isfinite(ds["exponent"].values[:, [0, 2]]).all()


def test_serial_sweep_matches_single_solves():
    ds = _sweep(SPEC, GRID)
    _check(ds)
    one = SPEC(k=50.0, beta=0.3)
    np.testing.assert_array_equal(ds["msd"].sel(k=50.0, beta=0.3).values, one["msd"][1])
    assert ds["exponent"].sel(k=50.0, beta=0.3).item() == one["exponent"][1]


def test_thread_pool_equals_serial():
    serial = _sweep(SPEC, GRID)
    with ThreadPoolExecutor(2) as pool:
        threaded = _sweep(SPEC, GRID, executor=pool)
    xr.testing.assert_identical(serial, threaded)


def test_dask_local_cluster_equals_serial():
    distributed = pytest.importorskip("distributed")
    serial = _sweep(SPEC, GRID)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            on_client = _sweep(SPEC, GRID, executor=client)
            on_executor = _sweep(SPEC, GRID, executor=client.get_executor())
    _check(on_client)
    xr.testing.assert_identical(serial, on_client)
    xr.testing.assert_identical(serial, on_executor)


def test_user_function_and_bad_arguments():
    ds = memdiff.sweep(lambda a, b: {"sum": a + b, "vec": np.array([a, b])}, {"a": [1.0, 2.0], "b": [10.0]})
    np.testing.assert_array_equal(ds["sum"].values, [[11.0], [12.0]])
    assert ds["vec"].dims == ("a", "b", "vec_dim0")
    with pytest.raises(ValueError, match="^grid must be a non-empty mapping"):
        memdiff.sweep(SPEC, {})
    with pytest.raises(TypeError, match="^spec must be a SolveSpec or a callable"):
        memdiff.sweep(42, {"k": [1.0]})
    with pytest.raises(RuntimeError, match="every point of the sweep failed"):
        memdiff.sweep(SPEC, {"beta": [-1.0]})


def test_exponent_is_the_spreading_exponent_and_walls_warn_once():
    """Fickian: spreading = 2Dt exactly while the walls are far, so the exponent is 1 (the raw variance,
    which contains the band's l^2/3, gave 0.75 and 0.31 here); a window reaching the walls warns once."""
    spec = memdiff.SolveSpec(kernel="fickian", n_cells=200, t_final=1.0, n_steps=2000, fit=(0.05, 1.0))
    with pytest.warns(RuntimeWarning) as record:
        ds = memdiff.sweep(spec, {"D": [1.0, 0.1, 0.01, 0.001]})
    assert len([w for w in record if "reach the walls" in str(w.message)]) == 1
    assert "2 of 4 sweep points" in str(record[0].message)
    assert ds["exponent"].attrs["quantity"] == "spreading"
    e, se, tw = (ds[v].values for v in ("exponent", "exponent_stderr", "wall_time"))
    np.testing.assert_allclose(e[2:], 1.0, atol=1e-6)
    assert np.all(se[2:] < 1e-6)
    # walls: the spreading 2Dt passes 0.1 L^2/3 at t = 1/(60 D) for D = 1, 0.1
    np.testing.assert_allclose(tw[:2], [1 / 60, 1 / 6], rtol=0.05)
    assert np.isnan(tw[2:]).all()
    assert e[0] < 0.5  # the walls, not the memory


def _odd(a, b):
    """A user function whose point a = 2 returns another shape, and a = 3 other names."""
    if a == 2.0:
        return {"sum": a + b, "vec": np.array([a, b, 0.0])}
    if a == 3.0:
        return {"sum": a + b, "other": a}
    return {"sum": a + b, "vec": np.array([a, b])}


@pytest.mark.parametrize("first", [1.0, 2.0], ids=["odd-later", "odd-first"])
def test_an_odd_point_is_recorded_as_failed_and_the_others_kept(first):
    """A point whose outputs differ in shape or names from the others' made sweep() raise and lose
    every point; it is now a failed point with the reason, whichever point comes first."""
    grid = {"a": [first, 4.0, 5.0, 2.0 if first != 2.0 else 1.0, 3.0], "b": [10.0]}
    ds = memdiff.sweep(_odd, grid)
    a = ds["a"].values
    odd = (a == 2.0) | (a == 3.0)
    np.testing.assert_array_equal(ds["failed"].values[:, 0], odd)
    np.testing.assert_array_equal(ds["sum"].values[~odd, 0], a[~odd] + 10.0)
    np.testing.assert_array_equal(ds["vec"].values[~odd, 0], np.stack([a[~odd], np.full((~odd).sum(), 10.0)], axis=1))
    assert np.isnan(ds["vec"].values[odd]).all() and np.isnan(ds["sum"].values[odd]).all()
    assert "other" not in ds
    errors = {f["params"]["a"]: f["error"] for f in json.loads(ds.attrs["failures"])}
    assert set(errors) == {2.0, 3.0}
    assert errors[2.0] == ("outputs differ from the other points': 'vec' has dims ('vec_dim0',) and shape (3,), "
                           "the others ('vec_dim0',) and (2,)")
    assert errors[3.0] == ("outputs differ from the other points': names ['other', 'sum'], the others ['sum', 'vec']")


def test_a_point_with_other_coordinates_is_recorded_as_failed():
    """Saved at other times, a point's curve would be labelled with the others' times."""
    def fn(a):
        t = np.array([0.0, 1.0]) if a != 2.0 else np.array([0.0, 0.5])
        return {"msd": (("t",), a * t, {"t": t})}

    ds = memdiff.sweep(fn, {"a": [1.0, 2.0, 3.0]})
    np.testing.assert_array_equal(ds["failed"].values, [False, True, False])
    np.testing.assert_array_equal(ds["msd"].values[[0, 2]], [[0.0, 1.0], [0.0, 3.0]])
    (failure,) = json.loads(ds.attrs["failures"])
    assert failure["error"] == "outputs differ from the other points': coordinate 't' of 'msd' differs"
