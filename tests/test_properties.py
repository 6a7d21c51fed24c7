"""Property-based tests of the solvers: invariants that hold for every valid kernel,
grid, time grid and initial field, searched by hypothesis.

Every property is exact for the semi-discrete (exact-in-time) problem; the tests
check what survives the time integrator and the rounding. Tolerances are derived
from a rounding model (see :func:`_rounding_scale`), not fitted. Reproducible:
``derandomize=True``; the numba loops see float64 C-contiguous arrays only, the
types the conftest warm-up compiled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import memdiff
from memdiff import TimeGrid, kernels

EPS = np.finfo(np.float64).eps
# Below the normal range a rounding error is absolute (half the subnormal spacing), not
# relative; amplified by r <= 1e8 over <= 121 solves it stays below the smallest normal number.
TINY = np.finfo(np.float64).tiny
MAX_START_SUBSTEPS = 61  # integrator.start_substeps caps the geometric start at 60 halvings (+1)


def _settings(n):
    return settings(max_examples=n, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


# -- the cases -------------------------------------------------------------------------

# An SOE history costs ~0.1-3 s to build (cached per (alpha, dt, t_final, tol)): multi-step
# "soe" cases draw from these few combinations so that each is built once per session.
# One-step "soe" runs need no history and take any alpha and t_final.
SOE_MULTISTEP = ((0.7, 1.0, 8), (0.5, 0.3, 20))  # (alpha, t_final, n_steps)
SOE_TOL = 1e-6

KINDS = {  # kind -> scheme passed to solve
    "fickian-exponential": "exponential",
    "fickian-product": "product",
    "jeffreys-exponential": "exponential",
    "jeffreys-exponential-graded": "exponential",
    "jeffreys-product": "product",
    "gl": "gl",
    "l1": "l1",
    "l1-graded": "l1",
    "soe": "soe",
}
FICKIAN = tuple(k for k in KINDS if k.startswith("fickian"))
EXPONENTIAL_SUM = tuple(k for k in KINDS if k.startswith(("fickian", "jeffreys")))


@dataclass(frozen=True)
class Case:
    """One solver configuration; :meth:`solve` runs it on any initial field."""

    kernel: kernels.MemoryKernel
    scheme: str
    grid: memdiff.Grid
    t_final: float
    n_steps: int
    grading: float = 1.0
    tol: float | None = None

    @property
    def time_grid(self) -> TimeGrid:
        if self.grading > 1.0:
            return TimeGrid.graded(self.t_final, self.n_steps, self.grading)
        return TimeGrid.uniform(self.t_final, self.n_steps)

    def solve(self, c0, backend=None) -> memdiff.Solution:
        kw = dict(scheme=self.scheme, tol=self.tol, backend=backend)
        if self.grading > 1.0:
            kw["time_grid"] = self.time_grid
        else:
            kw.update(t_final=self.t_final, dt=self.t_final / self.n_steps)
        return memdiff.solve(self.kernel, self.grid, c0, **kw)

    @property
    def diffusion_number(self) -> float:
        """r = (flux weight of the largest step) / dz^2: D dt for an exponential-sum kernel
        (its memory part is bounded by D too), D_alpha dt^alpha for the power law."""
        dt = float(self.time_grid.steps.max())
        if isinstance(self.kernel, kernels.PowerLaw):
            w = self.kernel.D_alpha * dt**self.kernel.alpha
        else:
            w = self.kernel.D * dt
        return w / self.grid.dz**2


@dataclass(frozen=True)
class TwoSpeciesCase:
    grid: memdiff.Grid
    D: float
    k: float
    beta: float
    t_final: float
    n_steps: int

    def solve(self, cd0, cnd0, backend=None):
        return memdiff.solve_two_species(self.grid, cd0, cnd0, D=self.D, k=self.k, beta=self.beta,
                                         t_final=self.t_final, dt=self.t_final / self.n_steps, backend=backend)

    @property
    def diffusion_number(self) -> float:
        return self.D * self.t_final / self.n_steps / self.grid.dz**2


def log_floats(lo, hi):
    """Log-uniform in [lo, hi], both ends reachable."""
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: min(max(10.0**e, lo), hi))


def grids(max_cells=64):
    return st.builds(memdiff.Grid, st.integers(2, max_cells), log_floats(0.1, 10.0))


@st.composite
def cases(draw, kinds=tuple(KINDS), max_cells=64, max_steps=60):
    kind = draw(st.sampled_from(kinds))
    grid = draw(grids(max_cells))
    t_final = draw(log_floats(1e-3, 10.0))
    n_steps = draw(st.integers(1, max_steps))  # 1: a single step, dt = t_final
    grading, tol = 1.0, None
    if kind.startswith("fickian"):
        kernel = kernels.Fickian(draw(log_floats(0.1, 10.0)))
    elif kind.startswith("jeffreys"):
        kernel = kernels.Jeffreys(draw(log_floats(0.1, 10.0)), draw(log_floats(0.1, 1e3)), draw(log_floats(1e-3, 10.0)))
    else:
        alpha = draw(st.floats(0.2 if kind == "gl" else 0.05, 0.95))
        if kind == "soe" and n_steps > 1:
            alpha, t_final, n_steps = draw(st.sampled_from([s for s in SOE_MULTISTEP if s[2] <= max_steps]))
            tol = SOE_TOL
        kernel = kernels.PowerLaw(draw(log_floats(0.1, 10.0)), alpha)
    if kind.endswith("graded") and n_steps > 1:
        grading = draw(st.floats(1.5, 3.0))
    return Case(kernel, KINDS[kind], grid, t_final, n_steps, grading, tol)


@st.composite
def two_species_cases(draw, max_cells=64, max_steps=60):
    return TwoSpeciesCase(draw(grids(max_cells)), draw(log_floats(0.1, 10.0)), draw(log_floats(0.1, 1e3)),
                          draw(log_floats(1e-3, 10.0)), draw(log_floats(1e-3, 10.0)), draw(st.integers(1, max_steps)))


@st.composite
def fields(draw, n, lo=-10.0, hi=10.0):
    """n values in [lo, hi]: dense, sparse, one constant band, or one spike."""
    values = np.array(draw(st.lists(st.floats(lo, hi), min_size=n, max_size=n)), dtype=np.float64)
    shape = draw(st.sampled_from(["dense", "sparse", "band", "spike"]))
    if shape == "sparse":
        keep = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
        values = np.where(keep, values, 0.0)
    elif shape == "band":
        i = draw(st.integers(0, n - 1))
        j = draw(st.integers(i + 1, n))
        band = np.zeros(n)
        band[i:j] = values[0]
        values = band
    elif shape == "spike":
        spike = np.zeros(n)
        spike[draw(st.integers(0, n - 1))] = values[0]
        values = spike
    return np.ascontiguousarray(values, dtype=np.float64)


@st.composite
def problems(draw, kinds=tuple(KINDS), lo=-10.0, hi=10.0, max_cells=64, max_steps=60):
    """(case, c0)."""
    case = draw(cases(kinds, max_cells, max_steps))
    return case, draw(fields(case.grid.n_cells, lo, hi))


def _n_updates(case) -> int:
    """Upper bound on the number of linear solves (steps plus start sub-steps)."""
    return case.n_steps + MAX_START_SUBSTEPS


def _rounding_scale(case, c_max) -> float:
    r"""Rounding of one step's increment, summed over the cells.

    Each step solves :math:`(I - W_0 L)\delta = \nabla\cdot h`, h a flux of size up to
    :math:`2 r\,\Delta z\,c_{max}` (r the diffusion number, history included): every cell's
    right-hand side carries a rounding error of about :math:`\epsilon\,4 r\,c_{max}`, the
    backward-stable tridiagonal solve adds :math:`\epsilon(1 + 4r)|\delta|`, the update
    :math:`c \mathrel{+}= \delta` adds :math:`\epsilon c_{max}`. With :math:`|\delta| \le 2 c_{max}`, per cell and step
    :math:`\lesssim \epsilon(3 + 12 r)\,c_{max} \le 12\,\epsilon\,(1 + r)\,c_{max}`.
    """
    return 12.0 * EPS * (1.0 + case.diffusion_number) * c_max


def _relative_tolerance(requested, case):
    """``requested``, or the rounding of the increment form if that is larger: a step's
    increment comes from a right-hand side of size ~ r c_max, so the field carries a
    rounding error ~ eps r c_max (measured: up to 0.25 eps r on one backward-Euler step
    from rough data). Above r ~ 1e5 this exceeds 1e-10 (see the xfail tests below)."""
    return max(requested, _rounding_scale(case, 1.0))


def _variance(c, dz):
    """Spatial variance of the field about its mean, sum((c - mean)^2) dz, per row."""
    v = c - c.mean(axis=-1, keepdims=True)
    return (v * v).sum(axis=-1) * dz


# -- 1. mass ---------------------------------------------------------------------------

@_settings(300)
@given(st.data())
def test_mass_is_conserved_to_rounding(data):
    case = data.draw(cases())
    c0 = data.draw(fields(case.grid.n_cells))
    sol = case.solve(c0)
    c_max = max(np.abs(sol.c).max(), 1e-300)
    n, dz = case.grid.n_cells, case.grid.dz
    bound = n * dz * _rounding_scale(case, c_max) * (_n_updates(case) + 1)
    drift = np.abs(sol.mass() - sol.mass()[0]).max()
    assert drift <= bound + TINY, (drift, bound, case)


@_settings(150)
@given(st.data())
def test_two_species_total_mass_is_conserved_to_rounding(data):
    case = data.draw(two_species_cases())
    n = case.grid.n_cells
    cd0, cnd0 = data.draw(fields(n)), data.draw(fields(n))
    sol = case.solve(cd0, cnd0)
    c_max = max(np.abs(sol.cd).max(), np.abs(sol.cnd).max(), 1e-300)
    bound = n * case.grid.dz * _rounding_scale(case, c_max) * (case.n_steps + MAX_START_SUBSTEPS + 1)
    drift = np.abs(sol.mass() - sol.mass()[0]).max()
    assert drift <= bound + TINY, (drift, bound, case)


# -- 2. linearity ----------------------------------------------------------------------

LINEAR_RTOL = 1e-10

coefficients = st.floats(-3.0, 3.0)


@_settings(150)
@given(st.data())
def test_solution_is_linear_in_the_initial_field(data):
    case = data.draw(cases())
    n = case.grid.n_cells
    c1, c2 = data.draw(fields(n)), data.draw(fields(n))
    a, b = data.draw(coefficients), data.draw(coefficients)
    combined = case.solve(np.ascontiguousarray(a * c1 + b * c2)).c
    s1, s2 = case.solve(c1).c, case.solve(c2).c
    scale = abs(a) * np.abs(s1).max() + abs(b) * np.abs(s2).max()
    err = np.abs(combined - (a * s1 + b * s2)).max()
    assert err <= _relative_tolerance(LINEAR_RTOL, case) * scale + TINY, (err / max(scale, 1e-300), case)


@_settings(75)
@given(st.data())
def test_two_species_solution_is_linear(data):
    case = data.draw(two_species_cases())
    n = case.grid.n_cells
    (d1, n1), (d2, n2) = [(data.draw(fields(n)), data.draw(fields(n))) for _ in range(2)]
    a, b = data.draw(coefficients), data.draw(coefficients)
    s = case.solve(np.ascontiguousarray(a * d1 + b * d2), np.ascontiguousarray(a * n1 + b * n2))
    s1, s2 = case.solve(d1, n1), case.solve(d2, n2)
    for got, x, y in ((s.cd, s1.cd, s2.cd), (s.cnd, s1.cnd, s2.cnd)):
        scale = abs(a) * max(np.abs(s1.cd).max(), np.abs(s1.cnd).max()) + abs(b) * max(np.abs(s2.cd).max(), np.abs(s2.cnd).max())
        err = np.abs(got - (a * x + b * y)).max()
        assert err <= _relative_tolerance(LINEAR_RTOL, case) * scale + TINY, (err / max(scale, 1e-300), case)


# -- 3. reflection symmetry ------------------------------------------------------------

SYMMETRY_RTOL = 1e-12


@_settings(150)
@given(st.data())
def test_mirrored_field_gives_the_mirrored_solution(data):
    case = data.draw(cases())
    c0 = data.draw(fields(case.grid.n_cells))
    sol = case.solve(c0).c
    mirrored = case.solve(np.ascontiguousarray(c0[::-1])).c
    err = np.abs(mirrored - sol[:, ::-1]).max()
    assert err <= _relative_tolerance(SYMMETRY_RTOL, case) * np.abs(sol).max() + TINY, (err / max(np.abs(sol).max(), 1e-300), case)


@_settings(75)
@given(st.data())
def test_two_species_mirror_symmetry(data):
    case = data.draw(two_species_cases())
    n = case.grid.n_cells
    cd0, cnd0 = data.draw(fields(n)), data.draw(fields(n))
    s = case.solve(cd0, cnd0)
    m = case.solve(np.ascontiguousarray(cd0[::-1]), np.ascontiguousarray(cnd0[::-1]))
    scale = max(np.abs(s.cd).max(), np.abs(s.cnd).max())
    for x, y in ((m.cd, s.cd), (m.cnd, s.cnd)):
        assert np.abs(x - y[:, ::-1]).max() <= _relative_tolerance(SYMMETRY_RTOL, case) * scale + TINY, case


# The fixed tolerances themselves fail on one ill-conditioned step: r = D dt / dz^2 = 1e7
# (64 cells on [-0.1, 0.1], D = 10, dt = 10) from rough data. The direct-sum rules (product,
# l1, gl; soe alike) take that step at once; the exponential rule's geometric start keeps
# each step's r small while the data are rough and passes.

STIFF_GRID = memdiff.Grid(64, L=0.1)
STIFF_CASES = [
    pytest.param(Case(kernels.Fickian(10.0), "product", STIFF_GRID, 10.0, 1), id="fickian-product"),
    pytest.param(Case(kernels.PowerLaw(10.0, 0.95), "l1", STIFF_GRID, 10.0, 1), id="l1"),
    pytest.param(Case(kernels.PowerLaw(10.0, 0.95), "gl", STIFF_GRID, 10.0, 1), id="gl"),
]
_STIFF_REASON = ("increment form: the step solves (I - W0 L) delta = div(W0 g + H), whose right-hand "
                 "side is ~ r c_max with r = W0 / dz^2 = 1e7 here, so delta (and the field) carries a "
                 "rounding error ~ 0.2 eps r c_max ~ 3e-10 c_max, above the fixed tolerance")


CHECKERBOARD = 10.0 * (-1.0) ** np.arange(64)


def _stiff_errors(case):
    """Worst relative linearity and mirror errors over eight rough fields (the error of one
    field is a rounding pattern, between 0.01 and 5 times 1e-10 here)."""
    lin = sym = 0.0
    s1 = case.solve(CHECKERBOARD).c
    for seed in range(1, 9):
        c2 = np.random.default_rng(seed).uniform(-10.0, 10.0, 64)
        s2, s12 = case.solve(c2).c, case.solve(np.ascontiguousarray(CHECKERBOARD + c2)).c
        lin = max(lin, np.abs(s12 - (s1 + s2)).max() / (np.abs(s1).max() + np.abs(s2).max()))
        mirrored = case.solve(np.ascontiguousarray(c2[::-1])).c
        sym = max(sym, np.abs(mirrored - s2[:, ::-1]).max() / np.abs(s2).max())
    return lin, sym


@pytest.mark.xfail(strict=True, reason=_STIFF_REASON)
@pytest.mark.parametrize("case", STIFF_CASES)
def test_linearity_to_1e_10_on_an_ill_conditioned_step(case):
    assert _stiff_errors(case)[0] <= LINEAR_RTOL


@pytest.mark.xfail(strict=True, reason=_STIFF_REASON)
@pytest.mark.parametrize("case", STIFF_CASES)
def test_symmetry_to_1e_12_on_an_ill_conditioned_step(case):
    assert _stiff_errors(case)[1] <= SYMMETRY_RTOL


@pytest.mark.parametrize("case", STIFF_CASES)
def test_ill_conditioned_step_is_linear_and_symmetric_to_eps_r(case):
    """What does hold there: the rounding model of :func:`_relative_tolerance`."""
    lin, sym = _stiff_errors(case)
    assert lin <= _relative_tolerance(LINEAR_RTOL, case)
    assert sym <= _relative_tolerance(SYMMETRY_RTOL, case)


# -- 4. non-negativity -----------------------------------------------------------------

@_settings(300)
@given(st.data())
def test_non_negative_data_stays_non_negative(data):
    """Fickian and Jeffreys (the semi-discrete solution is a positive operator: Jeffreys is the
    two-species model from an equilibrium partition), under the exponential rule (uniform and
    graded steps) and the product rule."""
    case = data.draw(cases(EXPONENTIAL_SUM))
    c0 = data.draw(fields(case.grid.n_cells, 0.0, 10.0))
    sol = case.solve(c0)
    c_max = c0.max()
    floor = -_rounding_scale(case, c_max) * _n_updates(case) - TINY
    assert sol.c.min() >= floor, (sol.c.min() / max(c_max, 1e-300), case)


# -- 5. Fickian variance ---------------------------------------------------------------
#
# Semi-discretely each DCT mode of c - mean decays like exp(-D x_k t), so the variance
# sum((c - mean)^2) dz decreases. Backward Euler (the start of both rules) contracts every
# mode. BDF2 does not: a stiff mode's amplitude follows
# a_n = (4 a_{n-1} - a_{n-2}) / (3 + 2 D x_k dt), which changes sign and can then grow for a
# step. What BDF2 does guarantee (G-stability, Dahlquist 1978): for constant steps and
# symmetric negative semi-definite D L,
#     E_n = (|v_n|^2 + |2 v_n - v_{n-1}|^2) / 4,   v = c - mean,
# is non-increasing, since (3 v_n - 4 v_{n-1} + v_{n-2})/2 . v_n
#     = E_n - E_{n-1} + |v_n - 2 v_{n-1} + v_{n-2}|^2 / 4 = dt D v_n . L v_n <= 0.


def _fickian_variances(problem):
    case, c0 = problem
    sol = case.solve(c0)
    tol = _rounding_scale(case, np.abs(c0).max()) * _n_updates(case)
    return case, sol, _variance(sol.c, case.grid.dz), tol


def _variance_slack(var0, tol, n, dz):
    """Rounding of sum((c - mean)^2) dz: relative 4 n eps, plus the cross and square terms of
    a field error of up to ``tol`` per cell."""
    return 4 * n * EPS * var0 + 2.0 * tol * math.sqrt(n * dz * var0) * math.sqrt(n * dz) + n * dz * tol**2 + TINY


TWO_CELL_OVERSHOOT = (Case(kernels.Fickian(1.0), "exponential", memdiff.Grid(2, L=1.0), 3.0, 3), np.array([1.0, 0.0]))


@_settings(150)
@given(problems(FICKIAN))
@example(TWO_CELL_OVERSHOOT)
def test_fickian_variance_never_exceeds_its_initial_value(problem):
    case, sol, var, tol = _fickian_variances(problem)
    slack = _variance_slack(var[0], tol, case.grid.n_cells, case.grid.dz)
    assert var[1] <= var[0] + slack, case  # the backward-Euler start contracts every mode
    assert var.max() <= var[0] + slack, ((var.max() - var[0]) / max(var[0], 1e-300), case)


@_settings(150)
@given(problems(FICKIAN))
@example(TWO_CELL_OVERSHOOT)
def test_fickian_bdf2_energy_is_non_increasing(problem):
    case, sol, var, tol = _fickian_variances(problem)
    dz = case.grid.dz
    v = sol.c - sol.c.mean(axis=1, keepdims=True)
    w = 2.0 * v[1:] - v[:-1]
    energy = (var[1:] + (w * w).sum(axis=1) * dz) / 4.0  # E_n for n = 1 .. n_steps
    slack = 5.0 * _variance_slack(var[0], tol, case.grid.n_cells, dz)
    assert np.all(np.diff(energy) <= slack), (np.diff(energy).max() / max(var[0], 1e-300), case)


@pytest.mark.xfail(strict=True, reason=(
    "BDF2 is not monotone in the l2 norm: a stiff mode (D x dt > 1/2) overshoots the mean "
    "after the backward-Euler start, a_n = (4 a_{n-1} - a_{n-2}) / (3 + 2 D x dt), and its "
    "amplitude then grows for a step (2 cells, c0 = [1, 0], D dt / dz^2 = 1: the variance "
    "rises by 1.3e-3 of its initial value at step 3). Only the G-norm energy decreases "
    "(test_fickian_bdf2_energy_is_non_increasing)."))
@_settings(150)
@given(problems(FICKIAN))
@example(TWO_CELL_OVERSHOOT)
def test_fickian_variance_decreases_every_step(problem):
    case, sol, var, tol = _fickian_variances(problem)
    slack = _variance_slack(var[0], tol, case.grid.n_cells, case.grid.dz)
    assert np.all(np.diff(var) <= slack), (np.diff(var).max() / max(var[0], 1e-300), case)


# -- 6. compiled loops against their NumPy twins ---------------------------------------

TWIN_RTOL = 1e-10


@_settings(60)
@given(problems(max_cells=16, max_steps=20))
@example((Case(kernels.Fickian(10.0), "product", memdiff.Grid(16, L=0.1), 10.0, 1), CHECKERBOARD[:16].copy()))  # r = 6.4e5
@example((Case(kernels.PowerLaw(2.0, 0.3), "l1", memdiff.Grid(16, L=1.0), 1.0, 20, grading=2.5), np.linspace(0.0, 1.0, 16)))
def test_compiled_loops_match_numpy_twins(problem):
    case, c0 = problem
    fast = case.solve(c0, backend="numba").c
    slow = case.solve(c0, backend="numpy").c
    err = np.abs(fast - slow).max()
    assert err <= TWIN_RTOL * np.abs(slow).max() + TINY, (err / max(np.abs(slow).max(), 1e-300), case)


@_settings(30)
@given(st.data())
def test_two_species_loop_matches_numpy_twin(data):
    case = data.draw(two_species_cases(max_cells=16, max_steps=20))
    n = case.grid.n_cells
    cd0, cnd0 = data.draw(fields(n)), data.draw(fields(n))
    fast = case.solve(cd0, cnd0, backend="numba")
    slow = case.solve(cd0, cnd0, backend="numpy")
    scale = max(np.abs(slow.cd).max(), np.abs(slow.cnd).max())
    for x, y in ((fast.cd, slow.cd), (fast.cnd, slow.cnd)):
        assert np.abs(x - y).max() <= TWIN_RTOL * scale + TINY, case


# -- 7. the steady state ---------------------------------------------------------------
#
# A uniform field has zero face gradients, so every flux, history and increment is zero.

levels = st.floats(-10.0, 10.0)


@_settings(100)
@given(cases(), levels)
def test_uniform_field_stays_uniform(case, u):
    c = case.solve(np.full(case.grid.n_cells, u)).c
    assert np.abs(c - u).max() <= EPS * abs(u) * _n_updates(case) + TINY, case


@_settings(50)
@given(two_species_cases(), levels)
def test_two_species_uniform_equilibrium_stays(case, u):
    """c_d = beta c_nd everywhere, uniform: no exchange and no diffusion."""
    n = case.grid.n_cells
    s = case.solve(np.full(n, case.beta * u), np.full(n, u))
    tol = EPS * abs(u) * (1.0 + case.beta) * (case.n_steps + MAX_START_SUBSTEPS) + TINY
    assert np.abs(s.cd - case.beta * u).max() <= tol and np.abs(s.cnd - u).max() <= tol, case
