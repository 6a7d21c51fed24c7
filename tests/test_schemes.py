"""memdiff.schemes: the registry's refusals, a scheme written outside memdiff run on uniform and
graded grids against the exact semi-discrete solution, and rules registered through
memdiff.quadrature stepped by their own plan (and refused where their plan cannot go)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm, solve_banded

import memdiff
from memdiff import TimeGrid, kernels, quadrature, schemes
from memdiff.quadrature import ConvolutionRule
from memdiff.schemes import Scheme

GRID = memdiff.Grid(24)
C0 = np.where(np.abs(GRID.z) < 0.3, 1.0, 0.0) + 0.5 * np.cos(np.pi * (GRID.z + 1.0))


def neumann_laplacian(grid):
    n = grid.n_cells
    A = (np.diag(np.r_[-1.0, -2.0 * np.ones(n - 2), -1.0]) + np.diag(np.ones(n - 1), 1) + np.diag(np.ones(n - 1), -1))
    return A / grid.dz**2


def semi_discrete(D, grid, c0, t):
    """The exact solution of c' = D L c in time (a matrix exponential, independent of memdiff)."""
    return expm(D * t * neumann_laplacian(grid)) @ c0


class BackwardEuler(Scheme):
    """Backward Euler for a memoryless kernel, (I - D tau_n L) c^n = c^{n-1}, on any step times:
    a scheme written against the public contract only (NumPy and SciPy, no memdiff loops)."""

    name = "backward_euler_test"
    order = "1"
    graded = True

    @classmethod
    def supports(cls, kernel):
        es = kernel.exponential_sum()
        return es is not None and es.weights.size == 0

    @classmethod
    def state_shapes(cls, kernel, n_cells, time_grid, **options):
        return {"c": (n_cells,)}

    def __init__(self, kernel, grid, time_grid, c, **kwargs):
        super().__init__(kernel, grid, time_grid, c, **kwargs)
        self.D = float(kernel.local_diffusivity)

    def advance(self, n0, n1):
        c, t, n = self.state["c"], self.time_grid.t, self.grid.n_cells
        for step in range(n0, n1):
            r = self.D * (t[step + 1] - t[step]) / self.grid.dz**2
            ab = np.zeros((3, n))
            ab[0, 1:] = ab[2, :-1] = -r
            ab[1] = 1.0 + r * np.r_[1.0, 2.0 * np.ones(n - 2), 1.0]
            c[:] = solve_banded((1, 1), ab, c)
            if not np.all(np.isfinite(c)):
                return step + 1
        return -1


@pytest.fixture
def backward_euler():
    schemes.register(BackwardEuler)
    try:
        yield BackwardEuler
    finally:
        schemes.unregister(BackwardEuler.name)


@pytest.mark.parametrize("grading", [1.0, 2.0])
def test_a_scheme_from_outside_runs_on_uniform_and_graded_grids(backward_euler, grading):
    """First order against the matrix exponential on both grids (measured ratios 1.9-2.0 per halving)."""
    kern = kernels.Fickian(0.3)
    exact = semi_discrete(0.3, GRID, C0, 0.5)
    errors = []
    for n in (20, 40, 80):
        sol = memdiff.solve(kern, GRID, C0, time_grid=TimeGrid.graded(0.5, n, grading), scheme=backward_euler.name)
        assert sol.scheme == backward_euler.name
        errors.append(np.abs(sol.c[-1] - exact).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 0.85) & (orders < 1.15)), orders
    assert errors[-1] < 5e-3


def test_a_scheme_from_outside_checkpoints_and_resumes_bit_identically(backward_euler, tmp_path):
    """The checkpoint holds the scheme's own state (dump_state) and resume rebuilds it by name."""
    kern = kernels.Fickian(0.3)
    full = memdiff.solve(kern, GRID, C0, t_final=0.5, dt=0.01, scheme=backward_euler.name)
    path = tmp_path / "run.ckpt"

    class Stop(Exception):
        pass

    advance = BackwardEuler.advance

    def crash_after_step_25(self, n0, n1):  # checkpoints were written at steps 10 and 20
        if n1 > 25:
            raise Stop
        return advance(self, n0, n1)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(BackwardEuler, "advance", crash_after_step_25)
        with pytest.raises(Stop):
            memdiff.solve(kern, GRID, C0, t_final=0.5, dt=0.01, scheme=backward_euler.name, checkpoint=path,
                          checkpoint_every=10)
    resumed = memdiff.resume(path, checkpoint=tmp_path / "again.ckpt")
    assert resumed.scheme == backward_euler.name
    np.testing.assert_array_equal(resumed.c, full.c)
    np.testing.assert_array_equal(resumed.t, full.t)


def test_register_refuses_what_is_not_a_scheme_and_duplicates(backward_euler):
    with pytest.raises(TypeError, match=r"^scheme must be a subclass of memdiff.schemes.Scheme, got <class 'int'>"):
        schemes.register(int)
    with pytest.raises(TypeError, match=r"^scheme must be a subclass"):
        schemes.register(quadrature.L1)  # a rule, not a scheme: quadrature.register takes those

    class Abstract(Scheme):
        name = "abstract_test"

    with pytest.raises(TypeError, match=r"^scheme Abstract is abstract: it must define advance, state_shapes, supports"):
        schemes.register(Abstract)
    assert schemes.register(BackwardEuler) is BackwardEuler  # the same class again: nothing changes
    with pytest.raises(ValueError, match=r"^a scheme named 'backward_euler_test' is already registered \(BackwardEuler\); "
                                         r"pass replace=True"):
        schemes.register(type("Another", (BackwardEuler,), {}))
    with pytest.raises(ValueError, match=r"^a scheme named 'l1' is already registered \(L1Scheme\)"):
        schemes.register(type("L1Copy", (BackwardEuler,), {"name": "l1"}))
    assert schemes.register(BackwardEuler, replace=True) is BackwardEuler
    with pytest.raises(KeyError, match="no scheme 'nope' was registered"):
        schemes.unregister("nope")


def test_quadrature_register_refuses_what_is_not_a_rule_and_duplicates():
    with pytest.raises(TypeError, match=r"^rule must be a subclass of memdiff.quadrature.ConvolutionRule, got 3"):
        quadrature.register(3)
    with pytest.raises(ValueError, match=r"^a rule named 'gl' is already registered \(GrunwaldLetnikov\); pass replace=True"):
        quadrature.register(type("GLCopy", (quadrature.GrunwaldLetnikov,), {}))
    with pytest.raises(TypeError, match=r"^rule Half is abstract: it must define plan"):
        quadrature.register(type("Half", (ConvolutionRule,), {"name": "half", "supports": classmethod(lambda cls, k: True)}))


class GLAgain(ConvolutionRule):
    """Grünwald-Letnikov's weights under another name: a rule whose plan is a DirectPlan."""

    name = "gl_again_test"
    order = "1"

    @classmethod
    def supports(cls, kernel):
        return quadrature.GrunwaldLetnikov.supports(kernel)

    @classmethod
    def plan(cls, kernel, dt, n_steps):
        return quadrature.GrunwaldLetnikov.plan(kernel, dt, n_steps)


@pytest.fixture
def gl_again():
    quadrature.register(GLAgain)
    try:
        yield GLAgain
    finally:
        quadrature.unregister(GLAgain.name)


def test_a_registered_rule_steps_its_own_plan_on_uniform_grids(gl_again):
    kern = kernels.PowerLaw(1.0, 0.5)
    ref = memdiff.solve(kern, GRID, C0, t_final=0.1, dt=0.005, scheme="gl")
    got = memdiff.solve(kern, GRID, C0, t_final=0.1, dt=0.005, scheme=gl_again.name)
    assert got.scheme == gl_again.name and gl_again.name in schemes.available(kern)
    np.testing.assert_array_equal(got.c, ref.c)


def test_a_direct_plan_on_a_graded_grid_is_refused_before_any_step(gl_again):
    """Before the schemes rebuild, such a rule was stepped with its first step size for every step
    (a mode that decays to 0.377 stayed at 0.998 at t = 0.1, with no error)."""
    tg = TimeGrid.graded(0.1, 50, 3.0)
    with pytest.raises(ValueError, match=r"^time_grid: scheme 'gl_again_test' supports uniform time grids only, got a "
                                         r"non-uniform one for kernel PowerLaw; schemes for it on graded grids: l1, soe$"):
        memdiff.solve(kernels.PowerLaw(1.0, 0.5), GRID, C0, time_grid=tg, scheme=gl_again.name)

    class GradedClaim(GLAgain):  # claims graded, but its plan is still one step size: refused at its plan
        name = "graded_claim_test"
        graded = True

    quadrature.register(GradedClaim)
    try:
        with pytest.raises(ValueError, match=r"^time_grid: scheme 'graded_claim_test' gives a DirectPlan, whose weights "
                                             r"are those of one step size"):
            memdiff.solve(kernels.PowerLaw(1.0, 0.5), GRID, C0, time_grid=tg, scheme=GradedClaim.name)
    finally:
        quadrature.unregister(GradedClaim.name)


def test_builtin_uniform_only_schemes_and_unsupported_kernels_are_refused_naming_both():
    tg = TimeGrid.graded(0.1, 20, 2.0)
    with pytest.raises(ValueError, match=r"^time_grid: scheme 'product' supports uniform time grids only, got a non-uniform "
                                         r"one for kernel Jeffreys; schemes for it on graded grids: exponential$"):
        memdiff.solve(kernels.Jeffreys(1.0, 1.0, 0.5), GRID, C0, time_grid=tg, scheme="product")
    with pytest.raises(ValueError, match=r"^scheme 'exponential' does not support kernel PowerLaw; schemes for it: gl, l1, soe$"):
        memdiff.solve(kernels.PowerLaw(1.0, 0.5), GRID, C0, t_final=0.1, dt=0.01, scheme="exponential")


def test_scheme_options_are_declared():
    """tol is soe's option; any other scheme refuses it by name, and a scheme refuses options it lacks."""
    with pytest.raises(ValueError, match=r"^tol applies to scheme 'soe' only, not to 'l1'"):
        memdiff.solve(kernels.PowerLaw(1.0, 0.5), GRID, C0, t_final=0.1, dt=0.01, scheme="l1", tol=1e-8)
    with pytest.raises(TypeError, match=r"^scheme 'gl' takes no option\(s\) tol \(its options: none\)"):
        schemes.GLScheme(kernels.PowerLaw(1.0, 0.5), GRID, TimeGrid.uniform(0.1, 10), C0.copy(), tol=1e-8)
    assert schemes.SOEScheme.options == ("tol",)
    sol = memdiff.solve(kernels.PowerLaw(1.0, 0.5), GRID, C0, t_final=0.1, dt=0.01, scheme="soe", tol=1e-8)
    assert sol.tol == 1e-8


def test_state_shapes_are_what_the_schemes_allocate():
    """A checkpoint reader derives the shapes from the run's description: they must be the arrays' shapes."""
    cases = [(kernels.Jeffreys(1.0, 3.0, 0.5), "exponential", 1.0), (kernels.Jeffreys(1.0, 3.0, 0.5), "product", 1.0),
             (kernels.PowerLaw(1.0, 0.5), "gl", 1.0), (kernels.PowerLaw(1.0, 0.5), "l1", 1.0),
             (kernels.PowerLaw(1.0, 0.5), "l1", 2.0), (kernels.PowerLaw(1.0, 0.5), "soe", 2.0),
             (kernels.PowerLaw(1.0, 0.5), "soe", 1.0)]
    for kern, name, grading in cases:
        tg = TimeGrid.graded(0.1, 30, grading)
        cls = schemes.get(name)
        run = cls(kern, GRID, tg, C0.copy())
        shapes = {k: v.shape for k, v in run.dump_state().items()}
        assert shapes == cls.state_shapes(kern, GRID.n_cells, tg), (name, grading)
        assert list(shapes)[0] == "c"
        with pytest.raises(ValueError, match=rf"^scheme '{name}': state array 'c' must have shape \(24,\), got \(3,\)"):
            run.load_state({**run.dump_state(), "c": np.zeros(3)})


def test_backends_are_chosen_by_argument():
    kern = kernels.Jeffreys(1.0, 30.0, 0.2)
    fast = memdiff.solve(kern, GRID, C0, t_final=0.05, dt=0.005, backend="numba")
    slow = memdiff.solve(kern, GRID, C0, t_final=0.05, dt=0.005, backend="numpy")
    np.testing.assert_allclose(fast.c, slow.c, rtol=1e-12, atol=1e-14)
    with pytest.raises(ValueError, match=r"^backend must be one of 'numba', 'numpy', got 'cuda'"):
        memdiff.solve(kern, GRID, C0, t_final=0.05, dt=0.005, backend="cuda")


def test_the_recipes_of_docs_architecture_run():
    """The "add a scheme" and "add a kernel" recipes, as printed, give a working scheme and kernel:
    backward Euler first order against the matrix exponential, Maxwell's MSD against quadrature."""
    import re
    from pathlib import Path

    from scipy.integrate import quad

    text = (Path(__file__).parents[1] / "docs" / "architecture.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 2
    scope: dict = {}
    try:
        exec(compile(blocks[0], "backward_euler.py", "exec"), scope)
        tg = TimeGrid.graded(0.5, 40, 2.0)
        sol = memdiff.solve(kernels.Fickian(0.3), GRID, C0, time_grid=tg, scheme="backward_euler")
        assert np.abs(sol.c[-1] - semi_discrete(0.3, GRID, C0, 0.5)).max() < 2e-2
        exec(compile(blocks[1], "maxwell.py", "exec"), scope)
        k = kernels.get("maxwell", D=1.0, tau=0.1)
        assert set(schemes.available(k)) == {"exponential", "product"}
        t = 0.7
        ref = 2 * t + 2 * quad(lambda s: (t - s) * float(k.regular(np.array(s))), 0, t, epsrel=1e-12)[0]
        assert memdiff.analysis.msd_kernel(k, np.array([t]))[0] == pytest.approx(ref, rel=1e-10)
    finally:
        if "backward_euler" in schemes.available():
            schemes.unregister("backward_euler")
        if "maxwell" in kernels.available():
            kernels.unregister("maxwell")


def test_a_scheme_with_its_own_tol_option_checkpoints_and_resumes(tmp_path):
    """The checkpoint reader treats tol as the scheme's declared option, not as a sign of soe (whose
    sum-of-exponentials size checks it ran on any scheme with a tol, on a kernel without a power law)."""

    class Tolerant(BackwardEuler):
        name = "tolerant_test"
        options = ("tol",)

        def __init__(self, kernel, grid, time_grid, c, *, tol=None, **kwargs):
            super().__init__(kernel, grid, time_grid, c, **kwargs)
            self.tol = 1e-6 if tol is None else tol

        @property
        def settings(self):
            return {"tol": self.tol}

    schemes.register(Tolerant)
    try:
        kern = kernels.Fickian(0.3)
        full = memdiff.solve(kern, GRID, C0, t_final=0.3, dt=0.01, scheme=Tolerant.name, tol=1e-4)
        assert full.tol == 1e-4
        path = tmp_path / "run.ckpt"
        memdiff.solve(kern, GRID, C0, t_final=0.3, dt=0.01, scheme=Tolerant.name, tol=1e-4, checkpoint=path,
                      checkpoint_every=10)
        resumed = memdiff.resume(path, checkpoint=tmp_path / "again.ckpt")
        assert resumed.tol == 1e-4
        np.testing.assert_array_equal(resumed.c, full.c)
    finally:
        schemes.unregister(Tolerant.name)
