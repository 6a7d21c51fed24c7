"""Gaussian anomalous spreading, q = -alpha K t^(alpha-1) dc/dz, under scheme 'time_change': against the
exact semi-discrete solution expm(K t^alpha A) c0 (A the Neumann Laplacian built here from Grid.dz),
Fickian at alpha = 1, mass, checkpoints, files, the CLI, and every other scheme refusing it."""

from __future__ import annotations

import contextlib
import io
import re

import numpy as np
import pytest
from scipy.linalg import expm

import memdiff
from memdiff import TimeGrid, cli, kernels, quadrature, schemes
from memdiff.kernels import GaussianAnomalous
from memdiff.schemes import TimeChangeScheme
from memdiff.solver import build_scheme


def neumann_laplacian(grid):
    """The finite-volume Laplacian with zero wall flux: (c_{i+1} - 2c_i + c_{i-1})/dz², one-sided at the walls."""
    n = grid.n_cells
    A = np.diag(np.full(n - 1, 1.0), 1) + np.diag(np.full(n - 1, 1.0), -1)
    A -= np.diag(A.sum(axis=1))
    return A / grid.dz**2


GRID = memdiff.Grid(32)
A = neumann_laplacian(GRID)
# smooth data: three cosine modes of the walls (eigenvectors of A, not a single one, so the test sees a mix)
C0 = 1.0 + np.cos(np.pi * (GRID.z + 1.0)) + 0.5 * np.cos(3 * np.pi * (GRID.z + 1.0) / 2)
BAND = np.where(np.abs(GRID.z) < 0.2, 2.5, 0.0)


def exact(kernel, t, c0=C0):
    """expm(theta(t) A) c0, theta(t) = K t^alpha written out here (not the kernel's own method)."""
    return expm(kernel.K * t**kernel.alpha * A) @ c0


def observed_order(ns, errors):
    """Least-squares slope of log(error) against log(1/N) over all step counts."""
    return -np.polyfit(np.log(ns), np.log(errors), 1)[0]


# ---- convergence -----------------------------------------------------------------------------------

NS = np.array([20, 40, 80, 160, 320])


@pytest.mark.parametrize("alpha, grading", [(0.5, 1.0), (0.5, 2.0), (0.5, 3.0), (1.5, 1.0), (1.5, 2.0)])
def test_second_order_against_the_exact_semi_discrete_solution(alpha, grading):
    """Uniform and graded grids; at alpha = 0.5 on uniform steps the first step of the clock is
    K dt^0.5, which the scheme splits (without the split the order measured 0.85-0.95, i.e. 2 alpha)."""
    k = GaussianAnomalous(K=0.05, alpha=alpha)
    T = 1.0
    errors = []
    for n in NS:
        sol = memdiff.solve(k, GRID, C0, time_grid=TimeGrid.graded(T, int(n), grading), save_at=[0.5, T])
        assert sol.scheme == "time_change"
        # at every saved time, not only the last
        errors.append(max(np.abs(sol.c[i] - exact(k, sol.t[i])).max() for i in range(sol.t.size)))
    errors = np.array(errors)
    assert np.all(np.diff(errors) < 0), errors
    assert 1.7 <= observed_order(NS, errors) <= 2.3, (observed_order(NS, errors), errors)
    assert errors[-1] < 1e-5 * np.abs(C0).max()


def test_without_the_split_uniform_steps_at_alpha_one_half_are_order_two_alpha(monkeypatch):
    """What the split is for: with every clock step kept whole the first one, K dt^alpha, dominates."""
    from memdiff.schemes import time_change

    monkeypatch.setattr(time_change, "MAX_STEP_RATIO", np.inf)
    k = GaussianAnomalous(K=0.05, alpha=0.5)
    errors = [np.abs(memdiff.solve(k, GRID, C0, t_final=1.0, dt=1.0 / n, save_at=[1.0]).c[-1] - exact(k, 1.0)).max()
              for n in NS]
    assert 0.8 <= observed_order(NS, errors) <= 1.2, (observed_order(NS, errors), errors)


def test_the_split_of_long_clock_steps():
    """heat_grid keeps theta(t_n) exactly, cuts only steps of at least MAX_STEP_RATIO mean steps s, into
    steps s with the last part in [s, 2s), and adds at most N steps."""
    from memdiff.schemes.time_change import MAX_STEP_RATIO

    for alpha, grading, n in [(0.5, 1.0, 200), (1.5, 1.0, 200), (1.5, 3.0, 50), (0.2, 1.0, 1000), (0.01, 1.0, 30)]:
        k = GaussianAnomalous(K=0.3, alpha=alpha)
        tg = TimeGrid.graded(2.0, n, grading)
        heat, index = TimeChangeScheme.heat_grid(k, tg)
        theta = 0.3 * tg.t**alpha
        np.testing.assert_array_equal(heat.t[index], TimeChangeScheme.clock(k, tg))
        np.testing.assert_allclose(heat.t[index], theta, rtol=1e-14)
        s = theta[-1] / n
        parts = np.diff(index)
        for j in range(n):
            pieces = np.diff(heat.t[index[j]:index[j + 1] + 1])
            if parts[j] == 1:
                assert theta[j + 1] - theta[j] < MAX_STEP_RATIO * s * (1 + 1e-12)
            else:
                np.testing.assert_allclose(pieces[:-1], s, rtol=1e-9)
                assert s * (1 - 1e-9) <= pieces[-1] < 2 * s
        steps, own = np.diff(heat.t), np.diff(theta)
        # the cuts never make a step grow faster than by 2 or by the clock's own ratios, whichever is larger
        assert steps.max() < 2 * s and (steps[1:] / steps[:-1]).max() <= max(2.0, (own[1:] / own[:-1]).max()) + 1e-9
        assert heat.n_steps <= 2 * n and (alpha >= 1 and grading == 1.0) == (heat.n_steps == n)
    # alpha = 1 on uniform steps: the clock's steps are all equal, nothing is cut
    _, index = TimeChangeScheme.heat_grid(GaussianAnomalous(0.3, 1.0), TimeGrid.uniform(1.0, 50))
    assert np.array_equal(index, np.arange(51))


def test_alpha_one_is_fickian_with_D_equal_K():
    K = 0.07
    tg = TimeGrid.uniform(1.0, 100)
    ga = memdiff.solve(GaussianAnomalous(K=K, alpha=1.0), GRID, BAND, time_grid=tg)
    fick = memdiff.solve(kernels.Fickian(D=K), GRID, BAND, time_grid=tg)
    assert ga.scheme == "time_change" and fick.scheme == "exponential"
    assert np.abs(ga.c - fick.c).max() <= 1e-12 * np.abs(BAND).max()
    # and both are within the scheme's error of the exact solution (not equal to each other by accident)
    ref = expm(K * A) @ BAND
    assert 1e-8 < np.abs(ga.c[-1] - ref).max() < 1e-4


# ---- conservation, checkpoints, files --------------------------------------------------------------


@pytest.mark.parametrize("alpha", [0.3, 1.0, 1.8])
def test_mass_is_conserved(alpha):
    sol = memdiff.solve(GaussianAnomalous(K=0.2, alpha=alpha), GRID, BAND, time_grid=TimeGrid.graded(1.0, 500, 1.5))
    mass = sol.mass()
    assert np.abs(mass - mass[0]).max() <= 1e-13 * mass[0]


def test_checkpoint_and_resume_are_bit_identical(tmp_path):
    k = GaussianAnomalous(K=0.05, alpha=0.5)
    tg = TimeGrid.uniform(1.0, 300)  # the first steps of the clock are split
    saves = np.linspace(0.0, 1.0, 7)
    ckpt = tmp_path / "run.ckpt"
    ref = memdiff.solve(k, GRID, BAND, time_grid=tg, save_at=saves)
    again = memdiff.solve(k, GRID, BAND, time_grid=tg, save_at=saves, checkpoint=ckpt, checkpoint_every=70)
    np.testing.assert_array_equal(again.c, ref.c)
    saved = np.load(ckpt)
    assert int(saved["n"]) == 280 and str(saved["config"]).count('"scheme": "time_change"') == 1
    resumed = memdiff.resume(ckpt)
    assert resumed.scheme == "time_change" and resumed.kernel == k
    np.testing.assert_array_equal(resumed.c, ref.c)
    np.testing.assert_array_equal(resumed.t, ref.t)


def test_save_and_load_round_trip(tmp_path):
    k = GaussianAnomalous(K=0.01, alpha=1.5)
    sol = memdiff.solve(k, GRID, BAND, time_grid=TimeGrid.graded(0.5, 40, 2.0), save_at=[0.0, 0.25, 0.5])
    path = sol.save(tmp_path / "ga.nc")
    back = memdiff.load(path)
    assert back.kernel == k and type(back.kernel) is GaussianAnomalous and back.scheme == "time_change"
    np.testing.assert_array_equal(back.c, sol.c)
    np.testing.assert_array_equal(back.t, sol.t)
    assert back.time_grid == sol.time_grid and not back.time_grid.is_uniform


def _cli(*args):
    """``memdiff ARGS`` in this process, as the entry point calls it: (exit code, stdout)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = cli.main(list(args))
    return code, out.getvalue()


def test_cli_solves_and_lists_it(tmp_path):
    out = tmp_path / "ga.nc"
    code, text = _cli("solve", "--kernel", "gaussian_anomalous", "--param", "K=0.01", "--param", "alpha=0.5",
                      "--t-final", "1", "--n-steps", "50", "--n-cells", "20", "--n-saves", "6", "--out", str(out),
                      "--no-progress")
    assert code == 0 and "scheme time_change (automatic choice)" in text, text
    sol = memdiff.load(out)
    assert sol.kernel == GaussianAnomalous(0.01, 0.5) and sol.scheme == "time_change" and sol.t.size == 6
    code, text = _cli("kernels")
    lines = text.splitlines()
    i = next(i for i, line in enumerate(lines) if line.startswith("gaussian_anomalous "))
    assert code == 0 and lines[i + 1].strip() == "parameters: K > 0, 0 < alpha < 2"


# ---- the contract and the refusals -----------------------------------------------------------------


def test_kernel_contract():
    k = GaussianAnomalous(K=0.4, alpha=0.5)
    t = np.array([0.0, 0.25, 1.0, 4.0])
    np.testing.assert_allclose(k.time_change(t), [0.0, 0.2, 0.4, 0.8], rtol=1e-15)
    np.testing.assert_allclose(k.diffusivity(t[1:]), [0.4, 0.2, 0.1], rtol=1e-15)
    # theta' = D, by central differences
    tt = np.array([0.3, 1.7])
    np.testing.assert_allclose((k.theta(tt + 1e-6) - k.theta(tt - 1e-6)) / 2e-6, k.diffusivity(tt), rtol=1e-8)
    assert np.array_equal(k.regular(t), np.zeros(4)) and k.exponential_sum() is None
    assert not k.has_laplace and k.riemann_liouville is None
    assert kernels.get("gaussian_anomalous", K=0.4, alpha=0.5) == k and kernels.name_of(k) == "gaussian_anomalous"
    assert GaussianAnomalous.parameter_bounds == {"K": (0.0, np.inf), "alpha": (0.0, 2.0)}
    with pytest.raises(TypeError, match=r"time-dependent diffusivity D\(t\) = alpha K t\^\(alpha-1\)"):
        _ = k.local_diffusivity
    for other in (kernels.Fickian(1.0), kernels.Jeffreys(1.0, 2.0, 0.5), kernels.PowerLaw(1.0, 0.5)):
        assert other.time_change is None


@pytest.mark.parametrize("params, name", [
    (dict(K=1.0, alpha=0.0), "alpha"), (dict(K=1.0, alpha=2.0), "alpha"), (dict(K=1.0, alpha=np.nan), "alpha"),
    (dict(K=1.0, alpha=-0.5), "alpha"), (dict(K=0.0, alpha=0.5), "K"), (dict(K=-1.0, alpha=0.5), "K"),
    (dict(K=np.inf, alpha=0.5), "K"), (dict(K=np.nan, alpha=0.5), "K"),
])
def test_bad_parameters_name_the_parameter(params, name):
    with pytest.raises(ValueError, match=f"^{name} must be a finite number"):
        GaussianAnomalous(**params)


def test_select_picks_time_change_and_the_others_keep_theirs():
    k = GaussianAnomalous(K=1.0, alpha=0.7)
    assert schemes.select(k) is TimeChangeScheme and schemes.available(k) == ["time_change"]
    assert schemes.select(k, "time_change") is TimeChangeScheme
    assert schemes.select(kernels.Fickian(1.0)) is schemes.ExponentialScheme
    assert schemes.select(kernels.Jeffreys(1.0, 2.0, 0.5)) is schemes.ExponentialScheme
    assert schemes.select(kernels.PowerLaw(1.0, 0.5), n_steps=100) is schemes.L1Scheme
    assert schemes.select(kernels.PowerLaw(1.0, 0.5), n_steps=10_000) is schemes.SOEScheme
    # and time_change runs nothing but time-changed kernels
    with pytest.raises(ValueError, match=r"^scheme 'time_change' does not support kernel Fickian; schemes for it: "):
        schemes.select(kernels.Fickian(1.0), "time_change")
    assert "time_change" not in schemes.available(kernels.Jeffreys(1.0, 2.0, 0.5))


def _refusal(name):
    return rf"scheme '{name}' does not support kernel GaussianAnomalous \(GaussianAnomalous\(K=1\.0, alpha=0\.7\)\)"


OTHERS = [n for n in schemes.available() if n != "time_change"]


@pytest.mark.parametrize("name", OTHERS)
def test_every_other_scheme_refuses_it_naming_scheme_and_kernel(name):
    k = GaussianAnomalous(K=1.0, alpha=0.7)
    tg = TimeGrid.uniform(0.1, 10)
    with pytest.raises(ValueError, match="^" + _refusal(name) + r".*; schemes for it: time_change$"):
        schemes.select(k, name)
    with pytest.raises(ValueError, match="^" + _refusal(name)):
        memdiff.solve(k, GRID, C0, time_grid=tg, scheme=name)
    with pytest.raises(ValueError, match="^" + _refusal(name)):
        build_scheme(schemes.get(name), k, GRID, tg, C0.copy())
    with pytest.raises(ValueError, match="^" + _refusal(name)):  # built by hand, past the registry
        schemes.get(name)(k, GRID, tg, C0.copy())
    assert not schemes.get(name).accepts(k)


def test_a_user_scheme_that_supports_everything_is_refused_it_too():
    class Anything(schemes.Scheme):
        name = "anything_test"

        @classmethod
        def supports(cls, kernel):
            return True

        @classmethod
        def state_shapes(cls, kernel, n_cells, time_grid, **options):
            return {"c": (n_cells,)}

        def advance(self, n0, n1):
            return -1

    schemes.register(Anything)
    k = GaussianAnomalous(K=1.0, alpha=0.7)
    assert schemes.available(k) == ["time_change"] and schemes.select(k) is TimeChangeScheme
    with pytest.raises(ValueError, match="^" + _refusal("anything_test")):
        memdiff.solve(k, GRID, C0, t_final=0.1, dt=0.01, scheme="anything_test")
    assert "anything_test" in schemes.available(kernels.Fickian(1.0))


def test_the_convolution_rules_refuse_it():
    k = GaussianAnomalous(K=1.0, alpha=0.7)
    assert quadrature.available(k) == []
    with pytest.raises(ValueError, match=r"^no rule applies to kernel GaussianAnomalous .*scheme 'time_change'"):
        quadrature.select(k)
    with pytest.raises(ValueError, match=r"^scheme 'product' \(a convolution rule\) does not apply to kernel GaussianAnomalous"):
        quadrature.select(k, "product")
    with pytest.raises(ValueError, match="has no Laplace transform"):
        memdiff.exact.laplace_modes(k, GRID.laplacian_eigenvalues(), [0.1])


def test_source_and_tol_are_refused():
    k = GaussianAnomalous(K=1.0, alpha=0.7)
    with pytest.raises(ValueError, match=r"^source: scheme 'time_change' takes no source .*s/D\(t\)"):
        memdiff.solve(k, GRID, C0, t_final=0.1, dt=0.01, source=lambda t, z: 0 * t * z)
    with pytest.raises(ValueError, match=r"^tol applies to scheme 'soe' only, not to 'time_change'"):
        memdiff.solve(k, GRID, C0, t_final=0.1, dt=0.01, tol=1e-8)


def test_a_clock_that_does_not_resolve_a_step_is_refused_before_any_step():
    # alpha near 2 and a tiny first step: theta(t_1) = 1e-30 * (1e-160)^1.99 underflows to 0
    k = GaussianAnomalous(K=1e-30, alpha=1.99)
    tg = TimeGrid(np.array([0.0, 1e-160, 1.0]))
    with pytest.raises(ValueError, match=re.escape("its time_change theta(t) must increase strictly over the step "
                                                   "times, but theta(t_1) = 0.0 <= theta(t_0) = 0.0")):
        memdiff.solve(k, GRID, C0, time_grid=tg)
