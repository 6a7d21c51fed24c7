"""`memdiff figures`, and the numbers behind every figure."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from memdiff import analysis as A
from memdiff import cli, exact

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def figs():
    sys.path.insert(0, str(ROOT / "paper_figs"))
    import fig2_consistent, fig2_published, fig3_kernels, fig4_msd, fig5_apparent_exponent  # noqa: E401

    yield {m.__name__: m for m in (fig2_published, fig2_consistent, fig3_kernels, fig4_msd, fig5_apparent_exponent)}
    sys.path.remove(str(ROOT / "paper_figs"))


def test_cli_renders_every_figure(tmp_path):
    env = dict(os.environ, MPLBACKEND="agg")
    r = subprocess.run([sys.executable, "-m", "memdiff", "figures", "--quick", "--out", str(tmp_path)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "Warning" not in r.stderr
    for name in cli.FIGURES:
        assert (tmp_path / f"{name}.png").stat().st_size > 20_000
    r = subprocess.run([sys.executable, "-m", "memdiff", "figures", "--quick", "--format", "pdf", "--out", str(tmp_path)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0 and (tmp_path / "fig3_kernels.pdf").stat().st_size > 5_000


def test_fig2_published_is_the_printed_solution(figs):
    d = figs["fig2_published"].data(quick=True)
    for Da in (5e-3, 5e-2):
        for i, T in enumerate((0.01, 0.1, 1.0)):
            ref = exact.paper_pulse(d["Z"], T, beta=1 / 9, Da=Da, ell=0.2, n_terms=d["n_terms"], sigma=True)
            np.testing.assert_allclose(d["paper"][Da][i], ref, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(d["fickian"][2], exact.fickian_pulse(d["Z"], 1.0, beta=1 / 9, ell=0.2, n_terms=d["n_terms"], sigma=True),
                               rtol=1e-13)


def test_fig2_consistent_solver_markers_sit_on_the_exact_curve(figs):
    d = figs["fig2_consistent"].data(quick=True)
    for Da in (5e-3, 5e-2):
        np.testing.assert_allclose(d["solver"][Da].t, (0.01, 0.1, 1.0), rtol=0.02)
        assert np.abs(d["solver"][Da].c - d["solver_exact"][Da]).max() <= 1e-3


def test_fig3_kernels_are_the_paper_kernels(figs):
    d = figs["fig3_kernels"].data(quick=True)
    k, t = d["k"], d["t_lin"]
    assert k * (1 + 1 / 9) == pytest.approx(10.0)
    np.testing.assert_allclose(d["jeffreys"], -k * np.exp(-10.0 * t), rtol=1e-13)
    np.testing.assert_allclose(d["power_law"], -(1 / 3) / math.gamma(2 / 3) * t ** (2 / 3 - 2), rtol=1e-13)


def test_fig4_msd_solver_agrees_and_tumbler_saturates(figs):
    d = figs["fig4_msd"].data(quick=True)
    np.testing.assert_allclose(d["jeffreys_num"], A.msd_jeffreys(d["t_num"], D=1.0, k=1.0, beta=1 / 9), rtol=2e-3)
    np.testing.assert_allclose(d["fractional_num"], A.msd_fractional(d["t_frac"], D_alpha=1.0, alpha=2 / 3), rtol=2e-2)
    assert d["finite_num"][-1] == pytest.approx(d["saturation"], rel=1e-3)
    assert 0.35 < d["exp_jeffreys"].min() < 0.38


def test_fig5_map_is_the_fitted_exponent(figs):
    d = figs["fig5_apparent_exponent"].data(quick=True)
    e = d["exponent"]
    assert np.all((e > 0) & (e <= 1 + 1e-9))
    assert e.min() < 2 / 3 < e.max()  # the 2/3 contour exists
    i, j = 3, 7
    t = np.logspace(np.log10(d["kt1"][j]), np.log10(d["kt1"][j]) + 2, 30)
    fit = A.fit_power_law(t, A.msd_jeffreys(t, D=1.0, k=1.0, beta=d["beta"][i]), t_min=t[0], t_max=t[-1])
    assert e[i, j] == pytest.approx(fit.exponent, rel=1e-12)
