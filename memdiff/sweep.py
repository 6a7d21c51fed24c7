"""Parameter sweeps: one solve (or any function of a parameter dict) per point of a grid,
collected into an ``xarray.Dataset`` with one dimension per swept parameter.

Points run on any ``concurrent.futures.Executor``; a ``dask.distributed.Client`` works
as it is (its ``submit`` returns futures with ``result()``), so the same call scales from
the serial default to a process pool to a Dask cluster. A failing point is recorded
(``failed`` variable, ``failures`` attribute with its parameters and error) and filled
with NaN; the others are kept. A point whose outputs do not fit the others' (other names,
dims, shapes or coordinates) is such a failed point, with the difference as its error.
"""

from __future__ import annotations

import itertools
import json
import warnings
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from . import _validate

__all__ = ["SolveSpec", "sweep"]


@dataclass(frozen=True)
class SolveSpec:
    """What to solve at each point, and what to keep.

    Swept names that are kernel parameters override ``params``; ``alpha``-like names go
    to the kernel, ``n_cells``, ``t_final`` etc. are fixed here. ``outputs`` is any of
    ``"msd"`` (variance about the centroid, dims ``t``), ``"spreading"`` (its growth since
    t = 0, dims ``t``), ``"exponent"`` (a power-law fit of the spreading over the times
    ``fit``, with its ``"exponent_stderr"`` and ``"wall_time"``, the time at which the
    spreading passes 0.1·L²/3 and the walls take over, NaN if it never does), ``"c"``
    (dims ``t``, ``z``). ``save_at`` are fractions of ``t_final`` and must include 0.
    """

    kernel: str
    params: Mapping[str, float] = field(default_factory=dict)
    n_cells: int = 200
    L: float = 1.0
    t_final: float = 1.0
    n_steps: int = 1000
    grading: float = 1.0
    scheme: str | None = None
    tol: float | None = None
    ell: float = 0.2
    save_at: tuple = tuple(np.linspace(0.0, 1.0, 21))
    outputs: tuple = ("msd", "exponent")
    fit: tuple = (0.05, 1.0)

    def __call__(self, **swept):
        from . import analysis, kernels
        from .grid import Grid
        from .solver import solve
        from .timegrid import TimeGrid

        kern = kernels.get(self.kernel, **{**dict(self.params), **swept})
        grid = Grid(self.n_cells, L=self.L)
        half = self.ell * grid.L
        c0 = np.where(np.abs(grid.z) < half, 1.0 / (2.0 * half), 0.0)
        sol = solve(kern, grid, c0, time_grid=TimeGrid.graded(self.t_final, self.n_steps, self.grading),
                    scheme=self.scheme, tol=self.tol, save_at=np.asarray(self.save_at) * self.t_final)
        out = {}
        if "msd" in self.outputs:
            out["msd"] = (("t",), sol.msd(), {"t": sol.t})
        if "spreading" in self.outputs:
            out["spreading"] = (("t",), sol.spreading(), {"t": sol.t})
        if "c" in self.outputs:
            out["c"] = (("t", "z"), sol.c, {"t": sol.t, "z": sol.z})
        if "exponent" in self.outputs:
            # the wall warning is carried by wall_time and raised once by sweep(), not per point
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                fit = sol.fit_spreading(self.fit[0], self.fit[1])
            t_wall = analysis.wall_time(sol.t, sol.spreading(), L=self.L)
            out["exponent"] = ((), fit.exponent, {})
            out["exponent_stderr"] = ((), fit.stderr, {})
            out["wall_time"] = ((), np.nan if t_wall is None else t_wall, {})
        return out


def _evaluate(fn, point):
    """Run one point; results come back as ``{name: (dims, array, coords)}``."""
    raw = fn(**point)
    out = {}
    for name, value in raw.items():
        if isinstance(value, tuple) and len(value) == 3:
            dims, arr, coords = value
        else:
            arr = np.asarray(value, dtype=float)
            dims, coords = tuple(f"{name}_dim{i}" for i in range(arr.ndim)), {}
        out[name] = (tuple(dims), np.asarray(arr, dtype=float), {k: np.asarray(v) for k, v in coords.items()})
    return out


def sweep(spec: Callable, grid: Mapping, *, executor=None, progress: bool = False):
    """Evaluate ``spec(**point)`` at every point of the Cartesian product of ``grid``.

    Parameters
    ----------
    spec : SolveSpec or callable
        A :class:`SolveSpec`, or any function of the swept parameters returning a dict
        of scalars / arrays (or ``(dims, array, coords)`` triples). For process pools and
        Dask it must be picklable.
    grid : mapping
        Parameter name -> 1-D sequence of values.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Default: serial, in this process.
    progress : bool
        A tqdm bar over the points.

    Returns
    -------
    xarray.Dataset
        One dimension per swept parameter (in ``grid`` order) plus the outputs' own
        dimensions; ``failed`` marks failed points (an error, or outputs that do not fit the
        others': other names, dims, shapes or coordinates) and ``attrs["failures"]`` lists them.
    """
    from .io import xarray_module

    xr = xarray_module()
    if not callable(spec):
        raise TypeError(f"spec must be a SolveSpec or a callable, got {spec!r}")
    if not isinstance(grid, Mapping) or not grid:
        raise ValueError(f"grid must be a non-empty mapping of parameter name -> values, got {grid!r}")
    names = list(grid)
    values = {n: _validate.real_array(f"grid[{n!r}]", grid[n], ndim=(1,)) for n in names}
    points = [dict(zip(names, map(float, combo))) for combo in itertools.product(*(values[n] for n in names))]
    if executor is None:
        results = []
        for p in _bar(points, progress):
            try:
                results.append(("ok", _evaluate(spec, p)))
            except Exception as exc:  # a failing point must not lose the others
                results.append(("error", f"{type(exc).__name__}: {exc}"))
    else:
        futures = [executor.submit(_evaluate, spec, p) for p in points]
        results = []
        for f in _bar(futures, progress):
            try:
                results.append(("ok", f.result()))
            except Exception as exc:
                results.append(("error", f"{type(exc).__name__}: {exc}"))
    results = _odd_points_failed(results)
    template = next((r for kind, r in results if kind == "ok"), None)
    if template is None:
        raise RuntimeError(f"every point of the sweep failed; first error: {results[0][1]}")
    shape = tuple(values[n].size for n in names)
    data, coords = {}, {n: values[n] for n in names}
    for var, (dims, arr, vcoords) in template.items():
        data[var] = (tuple(names) + dims, np.full(shape + arr.shape, np.nan))
        coords.update({k: (k, v) for k, v in vcoords.items()})
    failed = np.zeros(shape, dtype=bool)
    failures = []
    for idx, (point, (kind, res)) in zip(np.ndindex(shape), zip(points, results)):
        if kind == "error":
            failed[idx] = True
            failures.append({"params": point, "error": res})
            continue
        for var, (_, arr, _) in res.items():
            data[var][1][idx] = arr
    ds = xr.Dataset({k: v for k, v in data.items()}, coords=coords)
    if isinstance(spec, SolveSpec) and "exponent" in ds:
        ds["exponent"].attrs.update(quantity="spreading", long_name="power-law exponent of the spreading "
                                    "sigma^2(t) - sigma^2(0)", fit_window=list(map(float, spec.fit)))
        ds["wall_time"].attrs.update(long_name="time at which the spreading passes 0.1*L^2/3 (the walls take over)")
        late = np.asarray(ds["wall_time"] < spec.fit[1])
        if late.any():
            warnings.warn(f"{int(late.sum())} of {late.size} sweep points fit windows [{spec.fit[0]:g}, {spec.fit[1]:g}] that "
                          f"reach the walls (the spreading passes 0.1*L^2/3 at wall_time, as early as "
                          f"{float(ds['wall_time'].min()):.4g}); their exponents describe the walls, not the memory",
                          RuntimeWarning, stacklevel=2)
    ds["failed"] = (tuple(names), failed)
    ds.attrs["failures"] = json.dumps(failures)
    ds.attrs["n_points"] = len(points)
    return ds


def _coordinate(values: np.ndarray) -> tuple:
    return values.dtype.str, values.shape, values.tobytes()


def _signature(out: dict) -> tuple:
    """What every point must share: output names, each output's dims and shape, its coordinates."""
    return tuple((name, dims, arr.shape, tuple((k, _coordinate(v)) for k, v in sorted(vc.items())))
                 for name, (dims, arr, vc) in sorted(out.items()))


def _difference(out: dict, ref: dict) -> str:
    """Why the outputs ``out`` of one point do not fit those of the others, ``ref``."""
    why = "outputs differ from the other points': "
    if sorted(out) != sorted(ref):
        return why + f"names {sorted(out)}, the others {sorted(ref)}"
    for name in sorted(out):
        (dims, arr, vc), (rdims, rarr, rvc) = out[name], ref[name]
        if dims != rdims or arr.shape != rarr.shape:
            return why + f"{name!r} has dims {dims} and shape {arr.shape}, the others {rdims} and {rarr.shape}"
        for k in sorted(set(vc) | set(rvc)):
            if k not in vc or k not in rvc or _coordinate(vc[k]) != _coordinate(rvc[k]):
                return why + f"coordinate {k!r} of {name!r} differs"
    return why + "unknown difference"


def _odd_points_failed(results: list) -> list:
    """``results`` with every successful point whose outputs do not fit the others' (names, dims,
    shapes, coordinates) turned into a failed one, with the reason. "The others" are the most common
    kind among the successful points (the first such on a tie), so one odd point, first or not,
    fails alone instead of making the whole sweep raise."""
    ok = [res for kind, res in results if kind == "ok"]
    if not ok:
        return results
    kinds = Counter(_signature(res) for res in ok)
    common = kinds.most_common(1)[0][0]
    ref = next(res for res in ok if _signature(res) == common)
    return [(kind, res) if kind != "ok" or _signature(res) == common else ("error", _difference(res, ref))
            for kind, res in results]


def _bar(items, progress):
    if not progress:
        return items
    from tqdm.auto import tqdm

    return tqdm(items, unit="point", desc="sweep")
