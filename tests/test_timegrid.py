"""Non-uniform time grids: graded meshes restore L1's order; every rule that takes them agrees."""

from __future__ import annotations

import numpy as np
import pytest

import memdiff
from memdiff import TimeGrid, kernels
from references import memory_mode_factor, ml_mode_factor, observed_order, semi_discrete


def test_time_grid_construction():
    u = TimeGrid.uniform(2.0, 4)
    np.testing.assert_allclose(u.t, [0, 0.5, 1, 1.5, 2])
    assert u.is_uniform and u.n_steps == 4 and u.t_final == 2.0
    g = TimeGrid.graded(1.0, 4, 2.0)
    np.testing.assert_allclose(g.t, [0, 1 / 16, 1 / 4, 9 / 16, 1])
    assert not g.is_uniform and g.grading == 2.0
    assert TimeGrid.graded(1.0, 10, 1.0).is_uniform
    np.testing.assert_allclose(g.steps.sum(), 1.0)


@pytest.mark.parametrize(
    "call,pattern",
    [
        (lambda: TimeGrid.graded(1.0, 10, 0.5), "^grading must be a finite number >= 1, got 0.5"),
        (lambda: TimeGrid.graded(1.0, 0, 2.0), "^n_steps must be an integer >= 1"),
        (lambda: TimeGrid.uniform(-1.0, 10), "^t_final must"),
        (lambda: TimeGrid(np.array([0.0, 0.5, 0.4])), "^t must be strictly increasing"),
        (lambda: TimeGrid(np.array([0.1, 0.5])), "^t must start at 0"),
    ],
)
def test_time_grid_bad_input(call, pattern):
    with pytest.raises(ValueError, match=pattern):
        call()


def _max_error_over_time(kern, grid, c0, tg, scheme, factor):
    sol = memdiff.solve(kern, grid, c0, time_grid=tg, scheme=scheme)
    refs = np.array([semi_discrete(c0, grid.n_cells, 1.0, t, factor) for t in sol.t[1:]])
    return np.abs(sol.c[1:] - refs).max()


@pytest.mark.parametrize("alpha", [0.5, 0.7])
def test_graded_grid_restores_l1_order(alpha):
    """E_α(-λt^α) ~ 1 - λt^α/Γ(1+α) at 0: on a uniform grid the max-over-time error of L1
    hardly converges; with t_j = T (j/N)^r, r = (2-α)/α, the order is 2-α again.
    Measured (20 cells, N = 400 .. 3200): 1.46 at α = 0.5, 1.25 at α = 0.7; uniform:
    0.2 and 0.6 over N = 50 .. 800."""
    grid = memdiff.Grid(20)
    c0 = 1 + np.cos(np.pi * grid.z)
    kern = kernels.PowerLaw(1.0, alpha)
    factor = ml_mode_factor(alpha, 1.0)
    steps = np.array([400, 800, 1600, 3200])
    graded = [_max_error_over_time(kern, grid, c0, TimeGrid.graded(1.0, N, (2 - alpha) / alpha), "l1", factor) for N in steps]
    assert abs(observed_order(1.0 / steps, graded) - (2 - alpha)) < 0.15, graded
    uniform = [_max_error_over_time(kern, grid, c0, TimeGrid.uniform(1.0, N), "l1", factor) for N in steps[:3] // 8]
    assert observed_order(8.0 / steps[:3], uniform) < 0.7, uniform


def test_graded_l1_loop_on_a_uniform_grid_is_the_direct_l1():
    """Two implementations of the same scheme (non-convolution weights vs the inverted
    convolution of the uniform rule) agree to round-off."""
    grid = memdiff.Grid(30)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    kern = kernels.PowerLaw(0.7, 0.4)
    a = memdiff.solve(kern, grid, c0, t_final=0.3, dt=0.3 / 300, scheme="l1")
    t = TimeGrid.uniform(0.3, 300).t.copy()
    t[1:-1] *= 1 + 1e-15  # not exactly uniform: takes the general path
    b = memdiff.solve(kern, grid, c0, time_grid=TimeGrid(t), scheme="l1")
    np.testing.assert_allclose(b.c, a.c, rtol=0, atol=1e-11 * np.abs(a.c).max())


@pytest.mark.parametrize("tol", [1e-7, 1e-10])
def test_soe_on_graded_grid_agrees_with_graded_l1(tol):
    grid = memdiff.Grid(40)
    c0 = np.where(np.abs(grid.z) < 0.2, 2.5, 0.0)
    kern = kernels.PowerLaw(1.0, 2 / 3)
    tg = TimeGrid.graded(1.0, 500, 2.0)
    direct = memdiff.solve(kern, grid, c0, time_grid=tg, scheme="l1")
    fast = memdiff.solve(kern, grid, c0, time_grid=tg, scheme="soe", tol=tol)
    assert np.abs(fast.c - direct.c).max() <= 10 * tol * np.abs(direct.c).max()
    np.testing.assert_allclose(fast.mass(), grid.integrate(c0), rtol=1e-13)
    np.testing.assert_allclose(direct.mass(), grid.integrate(c0), rtol=1e-13)


@pytest.mark.parametrize("grading", [1.5, 2.0])
def test_exponential_rule_on_graded_grid_is_second_order(grading):
    """Variable-step BDF2 with the exact exponential history."""
    grid = memdiff.Grid(40)
    c0 = 1 + np.cos(np.pi * grid.z) + 0.3 * np.cos(3 * np.pi * grid.z)
    kern = kernels.Jeffreys(1.0, 20.0, 1 / 9)
    T = 0.5
    ref = semi_discrete(c0, 40, 1.0, T, memory_mode_factor(1.0, [-20.0], [20.0 * (1 + 1 / 9)]))
    steps = np.array([80, 160, 320, 640])
    errs = []
    for N in steps:
        sol = memdiff.solve(kern, grid, c0, time_grid=TimeGrid.graded(T, N, grading), save_at=[T])
        errs.append(np.abs(sol.c[-1] - ref).max())
        np.testing.assert_allclose(sol.mass(), grid.integrate(c0), rtol=1e-13)
    assert abs(observed_order(T / steps, errs) - 2.0) < 0.15, errs


@pytest.mark.parametrize("kern,scheme", [(kernels.PowerLaw(1.0, 0.5), "gl"), (kernels.Jeffreys(1.0, 5.0, 0.2), "product")])
def test_uniform_only_schemes_say_so(kern, scheme):
    with pytest.raises(ValueError, match=f"^time_grid: scheme '{scheme}' supports uniform time grids only"):
        memdiff.solve(kern, memdiff.Grid(8), np.ones(8), time_grid=TimeGrid.graded(1.0, 10, 2.0), scheme=scheme)


def test_time_grid_xor_t_final_and_dt():
    g, k = memdiff.Grid(8), kernels.Fickian(1.0)
    with pytest.raises(ValueError, match="^give either t_final and dt, or time_grid, not both"):
        memdiff.solve(k, g, np.ones(8), t_final=1.0, dt=0.1, time_grid=TimeGrid.uniform(1.0, 10))
    with pytest.raises(ValueError, match="^t_final and dt are required"):
        memdiff.solve(k, g, np.ones(8), t_final=1.0)
    sol = memdiff.solve(k, g, np.ones(8), time_grid=TimeGrid.graded(1.0, 10, 2.0), save_at=[0.3])
    assert sol.t[0] == pytest.approx(0.25)  # the nearest step time: (5/10)^2 = 0.25, not (6/10)^2 = 0.36


@pytest.mark.parametrize("n", [10, 9_000, 10_000, 1_000_000])
def test_a_grid_built_uniform_is_uniform_at_any_length(n):
    """Uniformity by construction: a fixed 1e-12 tolerance on the steps classed grids of more than
    about 9000 steps as non-uniform (rounding in t_j grows with N)."""
    assert TimeGrid.uniform(1.0, n).is_uniform
    assert TimeGrid.graded(3.0, n, 1.0).is_uniform
    assert TimeGrid(np.linspace(0.0, 7.3, n + 1)).is_uniform  # the usual hand-made grid
    assert TimeGrid(TimeGrid.uniform(0.37, n).t).is_uniform  # read back from a file
    assert not TimeGrid.graded(1.0, n, 1.5).is_uniform


def test_uniformity_is_not_guessed_from_nearly_equal_steps():
    t = TimeGrid.uniform(1.0, 100).t.copy()
    t[50] = np.nextafter(t[50], 1.0) * (1 + 1e-9)
    assert not TimeGrid(t).is_uniform
    with pytest.raises(ValueError, match="equal_steps: the steps of t differ from t_final/n_steps"):
        TimeGrid(TimeGrid.graded(1.0, 10, 2.0).t, equal_steps=True)
    with pytest.raises(TypeError, match="equal_steps must be a bool or None"):
        TimeGrid(TimeGrid.uniform(1.0, 10).t, equal_steps="yes")


@pytest.mark.parametrize("scheme", ["gl", "product", "l1"])
def test_uniform_only_schemes_run_on_long_uniform_grids(scheme):
    """gl and product refused a uniform grid of 10 000 steps, and l1 took the slower non-uniform loop;
    on a built-uniform grid all three run the uniform code: the same numbers as the t_final/dt path."""
    grid = memdiff.Grid(4)
    c0 = np.cos(np.pi * grid.z) + 1.0
    kern = kernels.PowerLaw(1.0, 0.5) if scheme != "product" else kernels.Jeffreys(1.0, 5.0, 0.2)
    tg = TimeGrid.uniform(1.0, 10_000)
    a = memdiff.solve(kern, grid, c0, time_grid=tg, scheme=scheme, save_at=[1.0])
    b = memdiff.solve(kern, grid, c0, t_final=1.0, dt=1e-4, scheme=scheme, save_at=[1.0])
    np.testing.assert_array_equal(a.c, b.c)
    if scheme == "l1":  # the non-uniform loop gives other rounding
        forced = memdiff.solve(kern, grid, c0, time_grid=TimeGrid(tg.t, equal_steps=False), scheme=scheme, save_at=[1.0])
        assert not np.array_equal(forced.c, a.c)
        np.testing.assert_allclose(forced.c, a.c, rtol=1e-10)


def test_time_grids_compare_by_their_step_times():
    """``==`` compares the step times bit for bit (it raised "truth value ambiguous" when the
    dataclass compared the arrays); equal grids hash alike."""
    a, b = TimeGrid.uniform(1.0, 10), TimeGrid(np.linspace(0.0, 1.0, 11))
    assert (a == b) is (np.array_equal(a.t, b.t))
    assert a == TimeGrid.uniform(1.0, 10) and hash(a) == hash(TimeGrid.uniform(1.0, 10))
    assert a != TimeGrid.uniform(1.0, 11) and a != TimeGrid.graded(1.0, 10, 2.0)
    assert a != "a grid" and len({a, TimeGrid.uniform(1.0, 10)}) == 1
