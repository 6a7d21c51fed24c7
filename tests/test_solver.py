"""solve(): conservation, symmetry, user kernels, results, and bad input."""

from __future__ import annotations

from dataclasses import FrozenInstanceError, dataclass

import numpy as np
import pytest

import memdiff
from memdiff import kernels
from memdiff.kernels import ExponentialSum, MemoryKernel
from references import memory_mode_factor, observed_order, semi_discrete

BETA = 1.0 / 9.0

CASES = [
    (kernels.Fickian(0.7), "exponential"),
    (kernels.Fickian(0.7), "product"),
    (kernels.Jeffreys(1.0, 50.0, BETA), "exponential"),
    (kernels.Jeffreys(1.0, 50.0, BETA), "product"),
    (kernels.PowerLaw(1.0, 0.4), "gl"),
    (kernels.PowerLaw(1.0, 0.4), "l1"),
]
IDS = [f"{type(k).__name__}-{s}" for k, s in CASES]


def _band(grid):
    return np.where(np.abs(grid.z) < 0.2, 1.0 / 0.4, 0.0)


@pytest.mark.parametrize("kernel,scheme", CASES, ids=IDS)
def test_mass_conserved_to_round_off(kernel, scheme):
    grid = memdiff.Grid(64)
    rng = np.random.default_rng(3)
    c0 = _band(grid) + rng.random(grid.n_cells)
    sol = memdiff.solve(kernel, grid, c0, t_final=0.5, dt=1e-3, scheme=scheme)
    m = sol.mass()
    assert sol.n_steps == 500 and m.shape == (501,)
    np.testing.assert_allclose(m, grid.integrate(c0), rtol=1e-13, atol=0)


@pytest.mark.parametrize("kernel,scheme", CASES, ids=IDS)
def test_symmetric_data_stays_symmetric(kernel, scheme):
    grid = memdiff.Grid(50)
    sol = memdiff.solve(kernel, grid, _band(grid), t_final=0.2, dt=2e-3, scheme=scheme, save_at=[0.05, 0.2])
    for c in sol.c:
        np.testing.assert_allclose(c, c[::-1], rtol=0, atol=1e-13 * np.abs(c).max())
    np.testing.assert_allclose(sol.centroid(), 0.0, atol=1e-13)


@pytest.mark.parametrize("kernel,scheme", CASES, ids=IDS)
def test_stable_for_huge_steps(kernel, scheme):
    """dt = 2.5, far beyond the explicit limit dz²/D = 1.6e-3 and the memory time
    1/(k(1+β)) = 0.018: the L2 norm never grows and the state relaxes to the uniform
    mean (every time integrator here is L-stable: BDF2 or backward-Euler type, so
    stiff modes are damped, not left ringing as Crank-Nicolson would)."""
    grid = memdiff.Grid(50)
    c0 = _band(grid)
    sol = memdiff.solve(kernel, grid, c0, t_final=500.0, dt=2.5, scheme=scheme)
    assert np.isfinite(sol.c).all()
    l2 = np.sqrt((sol.c**2).sum(axis=1))
    assert l2.max() <= l2[0] * (1 + 1e-12)
    slow = isinstance(kernel, kernels.PowerLaw)  # E_α(-x t^α) relaxes only algebraically
    np.testing.assert_allclose(sol.c[-1], 0.5, atol=2e-2 if slow else 1e-8)


# --- user kernels ------------------------------------------------------------------


@dataclass(frozen=True, repr=False)
class TwoExponential(MemoryKernel):
    """A two-exponential refinement of Jeffreys: K = D[2δ - k1 e^{-a1 t} - k2 e^{-a2 t}]."""

    name = "test_two_exponential"
    D: float
    k1: float
    a1: float
    k2: float
    a2: float

    @property
    def local_diffusivity(self):
        return self.D

    def regular(self, t):
        t = np.asarray(t, dtype=float)
        return -self.D * (self.k1 * np.exp(-self.a1 * t) + self.k2 * np.exp(-self.a2 * t))

    def exponential_sum(self):
        return ExponentialSum(np.array([-self.D * self.k1, -self.D * self.k2]), np.array([self.a1, self.a2]))


@dataclass(frozen=True, repr=False)
class SameKernelNoSum(TwoExponential):
    """The same kernel, but only its values: only 'product' can run it."""

    name = "test_two_exponential_values_only"

    def exponential_sum(self):
        return None


def test_user_kernel_product_and_exponential_agree():
    """Both rules converge at second order to the same space-discrete solution (per-mode
    matrix exponential of the 3x3 memory system), so they agree to their time error."""
    kern = TwoExponential(D=1.0, k1=8.0, a1=12.0, k2=0.5, a2=2.0)
    grid = memdiff.Grid(40)
    c0 = 1.0 + np.cos(np.pi * grid.z) + 0.5 * np.cos(2 * np.pi * grid.z)
    T = 0.3
    ref = semi_discrete(c0, 40, 1.0, T, memory_mode_factor(1.0, [-8.0, -0.5], [12.0, 2.0]))
    steps = np.array([40, 80, 160, 320])
    final = {}
    for scheme in ("exponential", "product"):
        sols = [memdiff.solve(kern, grid, c0, t_final=T, dt=T / N, scheme=scheme, save_at=[T]).c[-1] for N in steps]
        errs = [np.abs(c - ref).max() for c in sols]
        assert abs(observed_order(T / steps, errs) - 2.0) < 0.15, (scheme, errs)
        final[scheme] = (sols[-1], errs[-1])
    gap = np.abs(final["exponential"][0] - final["product"][0]).max()
    assert gap <= final["exponential"][1] + final["product"][1]
    assert memdiff.solve(kern, grid, c0, t_final=T, dt=T / 60).scheme == "exponential"


def test_values_only_kernel_runs_through_product_only():
    """Without an exponential sum only 'product' runs it. On the band (non-smooth data,
    stiff modes) its single backward-Euler start costs accuracy: measured errors
    5.1e-2, 2.2e-2, 9.3e-3, 3.6e-3, 1.2e-3 for N = 30 .. 480 (successive orders
    1.18 .. 1.53, tending to 2), against 5.4e-4 .. 2.9e-6 for 'exponential'."""
    kern = SameKernelNoSum(D=1.0, k1=8.0, a1=12.0, k2=0.5, a2=2.0)
    grid = memdiff.Grid(40)
    c0 = _band(grid)
    ref = semi_discrete(c0, 40, 1.0, 0.3, memory_mode_factor(1.0, [-8.0, -0.5], [12.0, 2.0]))
    steps = np.array([30, 60, 120, 240])
    sols = [memdiff.solve(kern, grid, c0, t_final=0.3, dt=0.3 / N, save_at=[0.3]) for N in steps]
    assert {s.scheme for s in sols} == {"product"}
    errs = np.array([np.abs(s.c[-1] - ref).max() for s in sols])
    assert np.all(np.diff(np.log2(errs)) < -1.1), errs
    with pytest.raises(ValueError, match="scheme 'exponential' does not support kernel SameKernelNoSum; schemes for it: product"):
        memdiff.solve(kern, grid, c0, t_final=0.3, dt=0.005, scheme="exponential")


def test_weakly_singular_user_kernel_through_product():
    """An integrable but singular K(t) = -c t^{-1/2} e^{-t}: quad on the first step copes;
    refining dt converges (Richardson-style self-convergence, order > 1)."""

    @dataclass(frozen=True, repr=False)
    class Singular(MemoryKernel):
        name = "test_singular"
        D: float = 1.0

        @property
        def local_diffusivity(self):
            return self.D

        def regular(self, t):
            t = np.asarray(t, dtype=float)
            return -0.5 * t**-0.5 * np.exp(-t)

    grid = memdiff.Grid(30)
    c0 = 1 + np.cos(np.pi * grid.z)
    sols = [memdiff.solve(Singular(), grid, c0, t_final=0.2, dt=0.2 / N, save_at=[0.2]).c[-1] for N in (20, 40, 80, 160)]
    diffs = [np.abs(sols[i] - sols[i + 1]).max() for i in range(3)]
    assert diffs[0] > diffs[1] > diffs[2]
    assert np.log2(diffs[1] / diffs[2]) > 1.0
    np.testing.assert_allclose(grid.integrate(sols[-1]), grid.integrate(c0), rtol=1e-13)


# --- results -----------------------------------------------------------------------


def test_solution_is_frozen_and_self_describing():
    grid = memdiff.Grid(20)
    kern = kernels.Jeffreys(1.0, 10.0, BETA)
    sol = memdiff.solve(kern, grid, lambda z: np.exp(-(z**2) / 0.01), t_final=1.0, dt=0.3, save_at=[0.0, 0.5, 1.0])
    assert sol.n_steps == 4 and sol.dt == pytest.approx(0.25)  # ceil(1/0.3) = 4 steps of 0.25
    np.testing.assert_allclose(sol.t, [0.0, 0.5, 1.0])
    assert sol.c.shape == (3, 20) and sol.z.shape == (20,)
    assert sol.kernel is kern and sol.scheme == "exponential" and sol.wall_time >= 0
    with pytest.raises(FrozenInstanceError):
        sol.dt = 1.0
    np.testing.assert_array_equal(sol.at(0.5), sol.c[1])
    np.testing.assert_allclose(sol.at(0.25), 0.5 * (sol.c[0] + sol.c[1]))
    with pytest.raises(ValueError, match=r"^t must lie in the saved range \[0, 1\]"):
        sol.at(1.5)


def test_save_at_snaps_to_steps_and_defaults():
    grid = memdiff.Grid(10)
    kern = kernels.Fickian(1.0)
    sol = memdiff.solve(kern, grid, np.ones(10), t_final=1.0, dt=0.1, save_at=[0.52, 0.0, 0.5, 1.0])
    np.testing.assert_allclose(sol.t, [0.0, 0.5, 1.0])  # 0.52 -> step 5, duplicates merged
    assert memdiff.solve(kern, grid, np.ones(10), t_final=1.0, dt=0.1).t.size == 11
    long = memdiff.solve(kern, grid, np.ones(10), t_final=1.0, dt=1e-4)
    assert long.t.size == 1001 and long.t[-1] == pytest.approx(1.0)


def test_msd_of_fickian_spreading():
    """Far from the walls a Gaussian spreads with MSD(t) = s0² + 2Dt."""
    grid = memdiff.Grid(400, L=10.0)
    s0 = 0.3
    D = 0.05
    sol = memdiff.solve(kernels.Fickian(D), grid, lambda z: np.exp(-(z**2) / (2 * s0**2)), t_final=2.0, dt=1e-3, save_at=[0.0, 1.0, 2.0])
    np.testing.assert_allclose(sol.msd(), s0**2 + 2 * D * sol.t, rtol=5e-4)


# --- bad input ---------------------------------------------------------------------


GRID = memdiff.Grid(10)
KERN = kernels.Fickian(1.0)


@pytest.mark.parametrize(
    "kwargs,error,pattern",
    [
        (dict(dt=0.0), ValueError, "^dt must be a finite number > 0, got 0.0"),
        (dict(dt=-0.1), ValueError, "^dt must"),
        (dict(t_final=-1.0), ValueError, "^t_final must"),
        (dict(t_final=np.nan), ValueError, "^t_final must"),
        (dict(c0=np.ones(9)), ValueError, r"^c0 must have shape \(10,\)"),
        (dict(c0=np.r_[np.ones(9), np.nan]), ValueError, "^c0 must contain only finite values"),
        (dict(c0=lambda z: np.ones(3)), ValueError, "^c0 must have shape"),
        (dict(save_at=[0.5, 2.0]), ValueError, r"^save_at must lie in \[0, t_final\] = \[0, 1\], got 2.0"),
        (dict(save_at=[-0.1]), ValueError, "^save_at must lie"),
        (dict(scheme="rk4"), ValueError, "^unknown scheme 'rk4'; available: exponential, gl, l1, product, soe"),
        (dict(scheme="gl"), ValueError, "^scheme 'gl' does not support kernel Fickian; schemes for it: exponential, product"),
        (dict(kernel="fickian"), TypeError, "^kernel must be a memdiff.kernels.MemoryKernel"),
        (dict(grid=10), TypeError, "^grid must be a memdiff.Grid"),
        (dict(source=1.0), TypeError, "^source must be a callable"),
    ],
)
def test_bad_input(kwargs, error, pattern):
    args = dict(kernel=KERN, grid=GRID, c0=np.ones(10), t_final=1.0, dt=0.1) | kwargs
    kernel, grid, c0 = args.pop("kernel"), args.pop("grid"), args.pop("c0")
    with pytest.raises(error, match=pattern):
        memdiff.solve(kernel, grid, c0, **args)


@pytest.mark.parametrize("bad", [dict(n_cells=1), dict(n_cells=0), dict(n_cells=2.5), dict(L=0.0)])
def test_bad_grid(bad):
    args = dict(n_cells=10) | bad
    with pytest.raises((ValueError, TypeError), match=f"^{next(iter(bad))} must"):
        memdiff.Grid(**args)


@pytest.mark.parametrize("alpha", [0.0, 1.0, 1.5, -0.2])
def test_power_law_alpha_range(alpha):
    with pytest.raises(ValueError, match=r"^alpha must be a finite number in \(0, 1\)"):
        kernels.PowerLaw(1.0, alpha)


def test_non_finite_state_names_step_and_time():
    grid = memdiff.Grid(10)
    # a finite source that drives the state to ~1e307 in step 4 and past the largest float in step 5
    # (an infinite source is refused as bad input)
    source = lambda t, z: np.where(t > 0.35, np.finfo(float).max, 0.0) * np.ones_like(z)
    with pytest.raises(memdiff.NonFiniteStateError, match=r"non-finite at step 5 \(t = 0.5\)") as info:
        memdiff.solve(KERN, grid, np.ones(10), t_final=1.0, dt=0.1, source=source)
    assert info.value.step == 5 and info.value.t == pytest.approx(0.5)
    with pytest.raises(ValueError, match=r"source\(t, z\) must be finite, got .*inf.* at t = 0.4"):
        memdiff.solve(KERN, grid, np.ones(10), t_final=1.0, dt=0.1,
                      source=lambda t, z: np.where(t > 0.35, np.inf, 0.0) * np.ones_like(z))


def test_kernel_with_non_finite_values_is_refused_up_front():
    @dataclass(frozen=True, repr=False)
    class Broken(MemoryKernel):
        name = "test_broken"

        @property
        def local_diffusivity(self):
            return 1.0

        def regular(self, t):
            return np.where(np.asarray(t) > 0.5, np.nan, 0.0)

    with pytest.raises(ValueError, match="under scheme 'product' gives non-finite weights"):
        memdiff.solve(Broken(), GRID, np.ones(10), t_final=1.0, dt=0.1)


def test_progress_bar_only_when_asked(capsys):
    grid = memdiff.Grid(10)
    memdiff.solve(KERN, grid, np.ones(10), t_final=1.0, dt=0.01)
    quiet = capsys.readouterr()
    assert quiet.out == "" and quiet.err == ""
    memdiff.solve(KERN, grid, np.ones(10), t_final=1.0, dt=0.01, progress=True)
    err = capsys.readouterr().err
    assert "100/100" in err and "step" in err
