"""Work and memory checked before they are spent (issue 17, item 3): a run that cannot fit is
refused at once, with the estimate, the limit and the way out, instead of being killed by the
OOM killer or losing minutes of work to a late ``MemoryError``; a run that fits is unaffected."""

from __future__ import annotations

import os
import time
import tracemalloc

import numpy as np
import pytest

import memdiff
from memdiff import TimeGrid, kernels, timegrid
from memdiff.quadrature import SumOfExponentialsL1, soe_approximation
from memdiff.quadrature.soe import SOE_MAX_NODES, SOE_MIN_TOL

LIMIT = 12e9  # bytes: 11.2 GiB, fixed so that the tests do not depend on the machine
FAST = 1.0  # seconds: a refusal must come before the work


@pytest.fixture
def limit(monkeypatch):
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, str(LIMIT))


def _refused(call, match):
    start = time.perf_counter()
    with pytest.raises(ValueError, match=match) as info:
        call()
    elapsed = time.perf_counter() - start
    assert elapsed < FAST, (elapsed, str(info.value))
    return str(info.value)


# --- the limit itself ---------------------------------------------------------------------


def test_the_default_limit_is_half_the_physical_memory(monkeypatch):
    monkeypatch.delenv(timegrid.MEMORY_LIMIT_VARIABLE, raising=False)
    physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert timegrid.memory_limit() == 0.5 * physical


@pytest.mark.parametrize("value", ["12e9", "12000000000", " 4096 "])
def test_the_limit_can_be_set_in_bytes(monkeypatch, value):
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, value)
    assert timegrid.memory_limit() == float(value)


@pytest.mark.parametrize("value", ["lots", "-1", "0", "nan", "inf", "1e400"])
def test_a_bad_limit_is_refused_naming_the_variable(monkeypatch, value):
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, value)
    with pytest.raises(ValueError, match=r"^MEMDIFF_MEMORY_LIMIT must be a finite number of bytes > 0, got "):
        timegrid.memory_limit()


# --- time grids ---------------------------------------------------------------------------


@pytest.mark.parametrize("build", [lambda: TimeGrid.uniform(1.0, 10**9), lambda: TimeGrid.graded(1.0, 10**9, 2.0)],
                         ids=["uniform", "graded"])
def test_a_time_grid_of_1e9_steps_is_refused_with_its_estimate(limit, build):
    """10⁹ steps: their times take 7.45 GiB, twice that while the grid is built and checked (it
    took about 24 GB, four copies, and the OOM killer ended the process)."""
    _refused(build, r"^n_steps = 1000000000: building the time grid needs 14\.9 GiB \(8 bytes a step time, 2 copies "
                    r"while it is checked\), above the memory limit of 11\.2 GiB \(MEMDIFF_MEMORY_LIMIT = 1\.2e\+10 bytes\); "
                    r"use at most 749999999 steps")


def test_building_a_time_grid_takes_two_copies_of_its_times():
    """The estimate of the refusal above, measured: 2.0 copies at the peak (4.0 before), plus the
    chunks (about 1 MiB) in which the steps are checked."""
    n = 10**6
    for build in (lambda: TimeGrid.uniform(1.0, n), lambda: TimeGrid.graded(1.0, n, 2.0)):
        tracemalloc.start()
        build()
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak <= 2 * 8 * (n + 1) + 2**21, peak / (8 * (n + 1))


def test_the_times_of_a_uniform_grid_are_unchanged():
    for n in (1, 7, 1000, 12345):
        for T in (1.0, 0.3, 7e5):
            expected = T * np.arange(n + 1) / n
            expected[-1] = T
            assert np.array_equal(TimeGrid.uniform(T, n).t, expected)
            graded = T * (np.arange(n + 1) / n) ** 1.7
            graded[-1] = T
            assert np.array_equal(TimeGrid.graded(T, n, 1.7).t, graded)


# --- a run's memory: saves, step times, histories -----------------------------------------


def test_two_million_cells_with_1001_saves_are_refused_at_once(limit):
    """They ran 111 s and then raised MemoryError, losing the result: 1001 saved fields of
    2·10⁶ cells take 14.9 GiB."""
    grid = memdiff.Grid(2 * 10**6)
    msg = _refused(lambda: memdiff.solve(kernels.Fickian(1.0), grid, np.zeros(grid.n_cells), t_final=1.0, dt=1e-3),
                   r"^save_at \(default: 1001 saves\): this run needs 15\.1 GiB \(.*\), above the memory limit of 11\.2 GiB ")
    assert "14.9 GiB for 1001 saved fields of 2000000 cells" in msg
    assert "save fewer times (at most 737 fields of 2000000 cells fit) or use fewer cells" in msg


@pytest.mark.parametrize("t_final,dt,n", [(1.0, 1e-9, 10**9), (1.0, 1e-6, 10**6), (0.9, 0.3, 3), (1.0, 0.1, 10),
                                         (1.0, 1 / 3, 3), (1.0, 0.4, 3), (1.0, 2.0, 1)])
def test_the_step_count_never_takes_a_step_above_dt(t_final, dt, n):
    """t_final / dt within rounding of an integer N is N steps, but no step may exceed dt: dt = 1e-9
    gave 999999999 steps of 1.000000001e-9 (the rounding allowance was 1e-9 of the ratio, a whole
    step at 10⁹ steps)."""
    from memdiff import integrator

    got_t, got_n, used = integrator.step_count(t_final, dt)
    assert got_n == n and used <= dt * (1 + 4e-16)


def test_1e9_steps_are_refused_by_dt_before_their_grid_is_built(limit):
    msg = _refused(lambda: memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(4), np.ones(4), t_final=1.0, dt=1e-9),
                   r"^dt: this run needs 22\.4 GiB \(.*\), above the memory limit of 11\.2 GiB ")
    assert "22.4 GiB for the step times of 1000000000 steps (3 arrays of 8 bytes a step)" in msg
    assert "use fewer steps (a larger dt)" in msg


def test_a_direct_history_that_does_not_fit_is_refused_before_it_is_built(monkeypatch):
    """l1 keeps every face gradient: 20000 steps on 1000 cells hold 152 MiB (and would run ~2e11
    multiply-adds first, with only a warning)."""
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, "1e8")
    grid = memdiff.Grid(1000)
    msg = _refused(lambda: memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, np.ones(1000), t_final=1.0, dt=1 / 20000,
                                         scheme="l1"),
                   r"^dt, scheme: this run needs 1\d\d MiB \(.*\), above the memory limit of 95\.4 MiB ")
    assert "152 MiB for the direct history of scheme 'l1' (the face gradients of 20001 steps on 1000 cells)" in msg
    assert "scheme='soe'" in msg


RUNS = [
    ("exponential", kernels.Jeffreys(1.0, 1.0, 1.0), dict(t_final=1.0, dt=1e-4), 64),
    ("soe", kernels.PowerLaw(1.0, 0.5), dict(t_final=1.0, dt=1e-3), 64),
    ("l1", kernels.PowerLaw(1.0, 0.5), dict(t_final=1.0, dt=1e-3), 64),
    ("l1", kernels.PowerLaw(1.0, 0.5), dict(time_grid=TimeGrid.graded(1.0, 1000, 2.0)), 64),
    ("product", kernels.Jeffreys(1.0, 1.0, 1.0), dict(t_final=1.0, dt=1e-3), 64),
    ("exponential", kernels.Fickian(1.0), dict(t_final=1.0, dt=0.1), 100_000),
]


@pytest.mark.parametrize("scheme,kern,times,n_cells", RUNS, ids=[f"{r[0]}-{r[3]}" for r in RUNS])
def test_the_estimate_covers_the_measured_peak_and_a_run_that_fits_runs(monkeypatch, scheme, kern, times, n_cells):
    """The estimate is an upper bound of the peak measured by tracemalloc (a limit just below the
    peak refuses) and not far above it (a limit of twice the peak runs, bit for bit as without)."""
    grid = memdiff.Grid(n_cells)
    c0 = 1.0 + np.cos(np.pi * grid.z)
    run = lambda: memdiff.solve(kern, grid, c0, scheme=scheme, **times)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):  # the SOE's build: 0.1 s, not 3 s on a loaded machine
        run()  # compiled, and the SOE's cache filled, before measuring
    tracemalloc.start()
    ref = run()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, str(peak - 1))
    with pytest.raises(ValueError, match=r"this run needs .*, above the memory limit"):
        run()
    monkeypatch.setenv(timegrid.MEMORY_LIMIT_VARIABLE, str(2 * peak))
    assert np.array_equal(run().c, ref.c)


def test_the_saved_fields_are_not_held_twice():
    """The Solution takes the saved rows over one by one: 1001 saves of 20000 cells peak at one
    copy of them (plus the working fields), not two."""
    grid = memdiff.Grid(20000)
    run = lambda: memdiff.solve(kernels.Fickian(1.0), grid, np.ones(grid.n_cells), t_final=1.0, dt=1e-3)
    run()
    tracemalloc.start()
    run()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    saves = 1001 * 20000 * 8
    assert peak < 1.2 * saves, peak / saves


# --- the sum of exponentials: tolerance, alpha, size --------------------------------------


@pytest.mark.parametrize("tol", [1e-15, 1e-30, 9.9e-15])
@pytest.mark.parametrize("scheme", ["soe", None])
def test_a_soe_tolerance_below_what_doubles_can_meet_is_refused_at_once(tol, scheme):
    """tol = 1e-15 searched 107 s before its ValueError; 1e-30 did not finish in 580 s."""
    grid = memdiff.Grid(8)
    msg = _refused(lambda: memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, np.ones(8), t_final=1.0, dt=1e-3,
                                         scheme=scheme, tol=tol),
                   rf"^tol must be >= 1e-14 for a sum of exponentials, got {tol!r}: ")
    assert "use 1e-14 <= tol < 1" in msg
    _refused(lambda: soe_approximation(0.5, 1e-3, 1.0, tol), rf"^tol must be >= 1e-14 for a sum of exponentials, got {tol!r}")


def test_the_smallest_soe_tolerance_is_met():
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):  # threaded BLAS took 4 s here on a loaded machine, 0.1 s without
        soe = soe_approximation(0.5, 1e-2, 1.0, SOE_MIN_TOL)
    assert soe.max_rel_error <= SOE_MIN_TOL


@pytest.mark.parametrize("alpha", [1e-12, 1e-300, 9e-6])
def test_the_soe_plan_refuses_a_tiny_alpha_with_its_true_value(alpha):
    """At alpha = 1e-12 the plan asked for 1.13 PiB (MemoryError); at 1e-300 it said 'got 1.0'
    (1 - alpha rounds to 1)."""
    msg = _refused(lambda: SumOfExponentialsL1.plan(kernels.PowerLaw(1.0, alpha), 0.01, 100),
                   rf"^scheme 'soe' needs alpha >= 1e-05, got alpha={alpha!r}: ")
    assert "got 1.0" not in msg and "scheme='l1'" in msg


def test_a_soe_too_large_to_build_is_refused_with_its_size():
    msg = _refused(lambda: soe_approximation(1 - 1e-12, 0.01, 1.0),
                   r"^alpha = 0\.999999999999: the sum of exponentials of t\^\(alpha-1\) starts from 1\.59e\+14 "
                   r"trapezoid nodes \(1\.13 PiB\), above 2e\+07")
    assert "1 - alpha >= 1e-05" in msg


def test_the_largest_supported_soe_fits_its_node_limit():
    """1 - alpha = 1e-5 at the smallest tol and the widest range: 1.84e7 nodes, under the limit."""
    from memdiff.quadrature.soe import SOE_MAX_RANGE, trapezoid_nodes

    assert trapezoid_nodes(1 - 1e-5, 1.0 / SOE_MAX_RANGE, 1.0, SOE_MIN_TOL) <= SOE_MAX_NODES


def test_a_soe_range_beyond_1e100_is_refused():
    """Its build takes minutes (10-48 s at 1e100); graded grids of supported runs span 1e18 and more."""
    _refused(lambda: soe_approximation(0.5, 1e-120, 1.0),
             r"^dt must be >= t_final / 1e\+100 = 1e-100 for a sum of exponentials, got 1e-120")


def test_a_grid_that_does_not_fit_is_refused_before_it_allocates(monkeypatch):
    """Grid(10**8) allocated its 1.5 GiB of centres and faces before solve's memory check could refuse
    the run: now it checks them against the limit first (tracemalloc: nothing of that size allocated)."""
    monkeypatch.setenv("MEMDIFF_MEMORY_LIMIT", "1e8")
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match=r"^n_cells = 100000000: the grid's centres and faces needs 1\.49 GiB, above "
                                             r"the memory limit of 95\.4 MiB \(MEMDIFF_MEMORY_LIMIT = 1e\+08 bytes\); "
                                             r"use fewer cells$"):
            memdiff.Grid(10**8)
        assert tracemalloc.get_traced_memory()[1] < 2**20
    finally:
        tracemalloc.stop()
    assert memdiff.Grid(10**6).z.size == 10**6  # 16 MB: within that limit
