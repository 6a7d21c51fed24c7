"""The compiled loops against their pure-NumPy twins, and no recompilation for new parameters."""

from __future__ import annotations

import os

import numpy as np
import pytest

import memdiff
from memdiff import _loops, _numba, kernels, quadrature

JIT = os.environ.get("NUMBA_DISABLE_JIT", "0") != "1"
RNG = np.random.default_rng(42)
N = 33


def _close(x, y):
    """The twin forms increments as differences of O(|y|) states: compare on that scale."""
    np.testing.assert_allclose(x, y, rtol=1e-11, atol=1e-14 * max(1.0, np.abs(y).max()))


def _pair(make):
    """Run ``make(loops)`` with both implementations on copies of the same state."""
    return make(_numba), make(_loops)


@pytest.mark.parametrize("graded", [False, True])
def test_exponential_loop_matches_twin(graded):
    kern = kernels.Jeffreys(1.3, 40.0, 0.2)
    es = kern.exponential_sum()
    t = (memdiff.TimeGrid.graded(0.2, 50, 2.0) if graded else memdiff.TimeGrid.uniform(0.2, 50)).t.copy()
    c0 = RNG.random(N)
    src = RNG.random((50, N)) * 1e-3
    dz = 2.0 / N

    def make(loops):
        c, g = c0.copy(), np.diff(c0) / dz
        H, d = np.zeros((1, N - 1)), np.zeros(N)
        st = loops.run_exponential(c, g, H, d, 0, 50, dz, t, 0.0, 3, kern.local_diffusivity, es.weights, es.rates, src)
        return st, c, g, H, d

    a, b = _pair(make)
    assert a[0] == b[0] == _numba.OK
    for x, y in zip(a[1:], b[1:]):
        _close(x, y)


def test_exponential_phi_compiled_matches_numpy():
    from memdiff.quadrature import exponential_phi

    rates = np.array([0.0, 1e-8, 0.03, 0.0999, 0.1, 0.7, 5.0, 300.0, 701.0, 1e300, np.inf])
    for dt in (1.0, 1e-3, 2.5):  # one signature and the same units: (rates, dt) -> (phi0, phi1)
        np.testing.assert_allclose(_numba.exponential_phi(rates, dt), exponential_phi(rates, dt), rtol=1e-14, atol=0)


@pytest.mark.parametrize("graded", [False, True])
def test_soe_and_graded_l1_loops_match_twins(graded):
    t = (memdiff.TimeGrid.graded(0.2, 40, 3.0) if graded else memdiff.TimeGrid.uniform(0.2, 40)).t.copy()
    soe = quadrature.soe_approximation(0.6, float(np.diff(t).min()), 0.2, 1e-9)
    c0 = RNG.random(N)
    dz = 2.0 / N

    def make(loops):
        c, g = c0.copy(), np.diff(c0) / dz
        U = np.zeros((soe.n_terms, N - 1))
        st1 = loops.run_soe(c, g, U, 0, 40, dz, t, 0.0, 0.4, 0.9, soe.weights.copy(), soe.rates.copy(), np.zeros((0, N)))
        c2, g2 = c0.copy(), np.diff(c0) / dz
        Fh = np.zeros((41, N - 1))
        st2 = loops.run_l1_graded(c2, g2, Fh, 0, 40, dz, t, 0.4, 0.9, np.zeros((0, N)))
        return st1, st2, c, U, c2, Fh

    a, b = _pair(make)
    assert a[:2] == b[:2] == (_numba.OK, _numba.OK)
    for x, y in zip(a[2:], b[2:]):
        _close(x, y)


@pytest.mark.parametrize("rule,kernel", [(quadrature.L1, kernels.PowerLaw(0.9, 0.4)),
                                         (quadrature.GrunwaldLetnikov, kernels.PowerLaw(0.9, 0.4)),
                                         (quadrature.ProductTrapezoid, kernels.Jeffreys(1.0, 5.0, 0.3))])
def test_direct_loop_matches_twin(rule, kernel):
    n_steps = 60
    plan = rule.plan(kernel, 2e-3, n_steps)
    c0 = RNG.random(N)
    dz = 2.0 / N
    off = plan.W[0]

    def make(loops):
        c = c0.copy()
        G = np.zeros((n_steps + 1, N - 1))
        G[0] = np.diff(c0) / dz
        d = np.zeros(N)
        cp, inv = _numba.tridiag_factor(off, N, dz)
        st = loops.run_direct(c, G, d, 0, n_steps, dz, off, plan.lag, cp, inv, plan.W, plan.s, np.zeros((0, N)))
        return st, c, G, d

    a, b = _pair(make)
    assert a[0] == b[0] == _numba.OK
    for x, y in zip(a[1:], b[1:]):
        _close(x, y)


@pytest.mark.parametrize("dt, D, k, beta", [(1e-3, 1.0, 3.0, 0.3), (0.05, 2.0, 1e4, 1e-4), (0.5, 0.7, 1e6, 10.0)])
def test_two_species_loop_matches_twin(dt, D, k, beta):
    """TR-BDF2 by per-cell elimination (compiled) against the whole (2, 2)-banded block solve
    (twin), from k dt = 3e-3 to 5e5; both conserve the total mass and flag the same step."""
    cd0, cnd0 = RNG.random(N), RNG.random(N)
    dz = 2.0 / N

    def make(loops):
        cd, cnd = cd0.copy(), cnd0.copy()
        st = loops.run_two_species(cd, cnd, 0, 40, dz, dt, D, k, beta)
        return st, cd, cnd

    a, b = _pair(make)
    assert a[0] == b[0] == _numba.OK
    _close(a[1], b[1])
    _close(a[2], b[2])
    np.testing.assert_allclose((a[1] + a[2]).sum(), (cd0 + cnd0).sum(), rtol=1e-14)

    def blow_up(loops):
        cd, cnd = cd0.copy(), cnd0.copy()
        cnd[5] = np.inf
        return loops.run_two_species(cd, cnd, 7, 9, dz, dt, D, k, beta)

    assert blow_up(_numba) == blow_up(_loops) == 8


def test_tridiagonal_factor_solves_the_neumann_system():
    off, dz = 0.37, 0.05
    cp, inv = _numba.tridiag_factor(off, N, dz)
    A = np.eye(N)
    r = off / dz**2
    for i in range(N):
        for j in (i - 1, i + 1):
            if 0 <= j < N:
                A[i, i] += r
                A[i, j] -= r
    rhs = RNG.random(N)
    x = np.empty(N)
    # _solve is inlined into the loops; call it through a one-step direct run with no history
    c, G, d = np.zeros(N), np.zeros((2, N - 1)), np.zeros(N)
    W = np.array([off, 0.0])
    # with c = 0 and g = 0 the increment solves (I - off L) delta = source[0]
    _numba.run_direct(c, G, d, 0, 1, dz, off, 0.0, cp, inv, W, np.zeros(2), rhs[None, :])
    x[:] = d
    np.testing.assert_allclose(A @ x, rhs, rtol=1e-12, atol=1e-14)


@pytest.mark.skipif(not JIT, reason="NUMBA_DISABLE_JIT=1")
def test_no_recompilation_when_parameters_change():
    grid = memdiff.Grid(16)
    c0 = np.cos(np.pi * grid.z) + 1
    runs = [
        (kernels.Jeffreys(1.0, 10.0, 0.1), dict(dt=0.01)),
        (kernels.Jeffreys(2.0, 3.0, 4.0), dict(dt=0.003)),
        (kernels.Fickian(0.5), dict(dt=0.02, source=lambda t, z: 0 * t * z)),
        (kernels.PowerLaw(1.0, 0.3), dict(dt=0.01, scheme="gl")),
        (kernels.PowerLaw(2.0, 0.8), dict(dt=0.002, scheme="l1", source=lambda t, z: t + 0 * z)),
        (kernels.Jeffreys(1.0, 10.0, 0.7), dict(dt=0.004, scheme="product")),
    ]
    loops = (_numba.run_exponential, _numba.run_direct, _numba.run_two_species, _numba.tridiag_factor,
             _numba.run_soe, _numba.run_l1_graded)

    def everything(scale):
        for kern, kw in runs:
            memdiff.solve(kern, grid, c0, t_final=0.05, **kw)
        memdiff.solve_two_species(grid, c0, c0, D=1.0 * scale, k=3.0, beta=0.2, t_final=0.05, dt=0.01 / scale)
        memdiff.solve(kernels.PowerLaw(1.0, 0.4 * scale), grid, c0, t_final=0.05, dt=0.005 / scale, scheme="soe")
        tg = memdiff.TimeGrid.graded(0.05, 10, 2.0 * scale)
        memdiff.solve(kernels.PowerLaw(2.0, 0.7 / scale), grid, c0, time_grid=tg, scheme="soe", tol=1e-8)
        memdiff.solve(kernels.PowerLaw(2.0, 0.7 / scale), grid, c0, time_grid=tg, scheme="l1")
        memdiff.solve(kernels.Jeffreys(1.0, 10.0 * scale, 0.7), grid, c0, time_grid=tg)

    everything(1.0)
    before = [len(fn.signatures) for fn in loops]
    everything(1.3)  # new dt, alpha, beta, k, grading
    assert [len(fn.signatures) for fn in loops] == before
    assert all(n == 1 for n in before), dict(zip([f.__name__ for f in loops], before))


def test_solver_end_to_end_with_numpy_twins():
    """The whole solve with the NumPy loops gives the compiled answer."""
    grid = memdiff.Grid(24)
    c0 = np.where(np.abs(grid.z) < 0.3, 1.0, 0.0)
    cases = [(kernels.Jeffreys(1.0, 30.0, 0.2), None), (kernels.PowerLaw(1.0, 0.5), "l1"), (kernels.Jeffreys(1.0, 30.0, 0.2), "product")]
    for kern, scheme in cases:
        fast = memdiff.solve(kern, grid, c0, t_final=0.1, dt=0.005, scheme=scheme, backend="numba")
        slow = memdiff.solve(kern, grid, c0, t_final=0.1, dt=0.005, scheme=scheme, backend="numpy")
        np.testing.assert_allclose(fast.c, slow.c, rtol=1e-11, atol=1e-13)


def test_grid_eigenvalues_are_those_of_the_discrete_laplacian():
    g = memdiff.Grid(12, L=2.5)
    n, dz = g.n_cells, g.dz
    L = (np.diag(np.r_[-1.0, -2.0 * np.ones(n - 2), -1.0]) + np.diag(np.ones(n - 1), 1) + np.diag(np.ones(n - 1), -1)) / dz**2
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(-L)), g.laplacian_eigenvalues(), rtol=1e-12, atol=1e-12)
    v = np.cos(np.pi * g.z / g.L)  # k = 2 mode
    np.testing.assert_allclose(-L @ v, g.laplacian_eigenvalues()[2] * v, rtol=1e-12, atol=1e-12)
    assert g.edges[0] == -2.5 and g.edges[-1] == 2.5 and np.allclose(np.diff(g.edges), dz)


def test_twins_have_the_signatures_of_the_compiled_loops():
    """Every public function of memdiff._numba has a NumPy twin in memdiff._loops with the same
    parameters (and nothing public is only in one of them); tridiag_factor's twin returns the
    same factors, from the textbook recurrence (the compiled one avoids its cancellation)."""
    import inspect

    def public(module):
        return {n: f for n, f in vars(module).items()
                if callable(f) and not n.startswith("_") and getattr(f, "__module__", "").startswith("memdiff.")}

    fast, slow = public(_numba), public(_loops)
    assert sorted(fast) == sorted(slow)
    for name, f in fast.items():
        params = list(inspect.signature(getattr(f, "py_func", f)).parameters)
        assert params == list(inspect.signature(slow[name]).parameters), name
    for off, n in ((0.3, 7), (1e-3, 2), (50.0, 40)):
        for a, b in zip(_numba.tridiag_factor(off, n, 0.1), _loops.tridiag_factor(off, n, 0.1)):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=0)
