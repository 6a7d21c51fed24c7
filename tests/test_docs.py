"""The Python examples in README.md and docs/ run as written, and say what is true.

Every ```python block is executed (in a temporary folder: examples may write files); the blocks
that make claims in their comments have those claims checked here against the namespace the
block leaves, with independent references where one exists. The README's Dask block (```py)
runs with its scheduler address replaced by a two-process LocalCluster.
"""

from __future__ import annotations

import contextlib
import io
import math
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCKS = [(p, i, code) for p in DOCS for i, code in enumerate(re.findall(r"```python\n(.*?)```", p.read_text(), re.S))]


def _first_block():
    ns = _NS
    p, jeff, ref, frac, out = ns["p"], ns["jeff"], ns["ref"], ns["frac"], ns["stdout"]
    assert p.beta == pytest.approx(1 / 9, rel=1e-14) and p.Da == pytest.approx(1.79e-6, rel=3e-3)
    assert "0.111" in out.splitlines()[0] and "1.79" in out.splitlines()[0]
    # the solver's c_d on the exact consistent solution (second order: 400 cells, dt = 1e-3)
    assert np.abs(jeff.c - ref).max() <= 1e-3 * np.abs(ref).max()
    # the band's l^2/3, less dz^2/12 for point masses at the cell centres (Solution.msd)
    assert frac.msd()[0] == pytest.approx(0.2**2 / 3 - (2 / 400) ** 2 / 12, rel=1e-12)
    fit = frac.fit_spreading(0.01, 1.0)
    assert fit.exponent == pytest.approx(2 / 3, abs=0.01) and "t^0.67" in out


def _apparent_block():
    from memdiff import analysis as A
    from memdiff import kernels

    ns = _NS
    lines = ns["stdout"].split()
    assert lines[0] == "0.70" and f"{float(lines[1]):.2f}" == "0.99"
    # the same window in the units of Eq. (8): Jeffreys(1, 1/Da, beta), T = t D / L^2
    p = ns["p"]
    nd = A.apparent_exponent(kernels.Jeffreys(1.0, 1 / p.Da, p.beta), *p.to_dimensionless_time(np.array([0.01, 1.0])), L=1.0)
    assert ns["exponent"] == pytest.approx(nd.exponent, rel=1e-10)


def _files_block():
    import memdiff

    ns = _NS
    sol = ns["sol"]
    again = memdiff.load("run.nc")
    np.testing.assert_array_equal(again.c, sol.c)  # "bit-identical"
    np.testing.assert_array_equal(again.t, sol.t)
    assert ns["ds"]["c"].dims == ("t", "z") and ns["ds"].attrs["scheme"] == "soe"


def _sweep_block():
    from memdiff import kernels

    ns = _NS
    ds = ns["ds"]
    assert ds["exponent"].dims == ("k", "beta") and not ds["failed"].values.any()
    assert round(float(ns["stdout"]), 2) == 0.40
    assert ds["exponent"].attrs["quantity"] == "spreading" and np.isnan(ds["wall_time"].values).all()
    # "the Jeffreys dip": below 1 for the slow exchange, and the exact exponent of the same window
    # on the infinite line (the walls are far: wall_time is NaN) is within 0.03 (band vs point)
    from memdiff.analysis import apparent_exponent

    exact = apparent_exponent(kernels.Jeffreys(D=0.01, k=10.0, beta=0.05), 0.05, 1.0).exponent
    assert ds["exponent"].sel(k=10, beta=0.05).item() == pytest.approx(exact, abs=0.03)


def _particles_block():
    from memdiff import analysis as A

    ns = _NS
    t, tracked = ns["t"], ns["tracked"]
    assert np.all(np.abs(tracked.msd - 2 * 0.1 * t) <= 5 * tracked.msd_stderr)  # "≈ D_F = 0.1 at every t"
    ref = A.alpha2_two_state(t, k=0.9, beta=1 / 9)
    assert np.all(np.abs(tracked.alpha2 - ref) <= 5 * tracked.alpha2_stderr)
    assert ns["best"].model == "jeffreys"


def _residence_block():
    ns = _NS
    lines = ns["stdout"].splitlines()
    assert lines[0] == "0.7331 s" and abs(ns["bed"].mean - ns["bed"].little_mean()) < 1e-12
    assert np.max(np.abs(ns["modes"] - ns["same"])) < 1e-13
    exponents = np.array(lines[1].strip("[]").split(), dtype=float)
    assert np.all((exponents > 0.6) & (exponents < 0.72))  # "near gamma"


def _verdict_block():
    lines = _NS["stdout"].splitlines()
    assert lines[0].startswith("No candidate model is adequate: the best by BIC, ")
    assert lines[1].startswith("gaussian_anomalous is adequate (p = ")


CLAIMS = {
    ("README.md", "print(p.beta, p.Da)"): _first_block,
    ("README.md", "apparent_exponent(p.jeffreys()"): _apparent_block,
    ("README.md", 'sol.save("run.nc")'): _files_block,
    ("README.md", "memdiff.sweep(spec"): _sweep_block,
    ("particles-and-fitting.md", "grains.moments(\"all\")"): _particles_block,
    ("residence-times.md", "TumblerBed.from_parameters"): _residence_block,
    ("particles-and-fitting.md", "models=MODELS, seed=1).verdict"): _verdict_block,
}
_NS: dict = {}


@pytest.mark.parametrize("path,index,code", BLOCKS, ids=[f"{p.name}-{i}" for p, i, _ in BLOCKS])
def test_example_runs_and_its_claims_hold(path, index, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples may write files
    ns: dict = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, f"{path.name}[{index}]", "exec"), ns)
    ns["stdout"] = out.getvalue()
    checks = [check for (name, marker), check in CLAIMS.items() if name == path.name and marker in code]
    _NS.clear()
    _NS.update(ns)
    for check in checks:
        check()


def test_every_claiming_block_is_found():
    """A claim whose block was edited away must not silently stop being checked."""
    for name, marker in CLAIMS:
        assert any(p.name == name and marker in code for p, _, code in BLOCKS), (name, marker)


def test_readme_dask_block_on_a_local_cluster(tmp_path, monkeypatch):
    """The cluster example, as printed but on a two-process LocalCluster and a 3 x 3 grid of the
    printed ranges (the 144 points cost seconds twice over and test nothing more): the same dataset
    as the serial sweep, bit for bit."""
    distributed = pytest.importorskip("distributed")
    import xarray as xr

    import memdiff

    blocks = re.findall(r"```py\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    (code,) = [b for b in blocks if "SCHEDULER" in b]
    assert "import numpy as np" in code and "import memdiff" in code  # complete as printed
    monkeypatch.chdir(tmp_path)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        ns = {"address": cluster.scheduler_address}
        grid = '{"k": np.logspace(0, 3, 12), "beta": np.logspace(-2, 0, 12)}'
        assert grid in code
        code = code.replace(grid, grid.replace("12)", "3)"))
        exec(compile(code.replace('"tcp://SCHEDULER:8786"', "address").replace("progress=True", "progress=False"),
                     "README.md[dask]", "exec"), ns)
    ds = ns["ds"]
    assert (tmp_path / "sweep.nc").exists()
    serial = memdiff.sweep(ns["spec"], {"k": np.logspace(0, 3, 3), "beta": np.logspace(-2, 0, 3)})
    xr.testing.assert_identical(serial, ds)
    assert math.isfinite(float(ds["exponent"].mean()))


def test_every_test_named_in_the_guarantees_exists():
    """docs/guarantees.md backs each promise with `file::test` names; a renamed or deleted test breaks it."""
    doc = (ROOT / "docs" / "guarantees.md").read_text()
    last, missing, seen = None, [], 0
    for m in re.finditer(r"`(?:tests/)?(test_\w+\.py)?::(\*?\w*\*?)`", doc):
        last = m.group(1) or last
        src = (ROOT / "tests" / last).read_text()
        pattern = m.group(2).replace("*", r"\w*")
        seen += 1
        if not re.search(rf"def {pattern}\(", src):
            missing.append(f"{last}::{m.group(2)}")
    assert seen > 40 and not missing, missing
