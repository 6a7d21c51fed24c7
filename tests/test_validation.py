"""Every public entry point refuses bad input with a ValueError or TypeError whose message names
the argument (and, for values, what was got); the CLI turns each into one line on stderr and exit
code 2, never a traceback (a hypothesis fuzz over its argument space)."""

from __future__ import annotations

import contextlib
import io
import math
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import memdiff
from memdiff import TimeGrid, analysis as A, cli, exact, kernels, particles
from memdiff.fit import compare, fit_msd
from memdiff.quadrature import soe_approximation

G = memdiff.Grid(10)
C0 = np.ones(10)
J = kernels.Jeffreys(1.0, 1.0, 1.0)
P = kernels.PowerLaw(1.0, 0.5)
NAN, INF = float("nan"), float("inf")


def solve(**kw):
    args = dict(kernel=J, grid=G, c0=C0, t_final=1.0, dt=0.1)
    args.update(kw)
    return memdiff.solve(args.pop("kernel"), args.pop("grid"), args.pop("c0"), **args)


# (call, exception type, a regex the message must match: the argument's name, usually the value)
CASES = {
    # grids, time grids, kernels, parameters
    "Grid n_cells str": (lambda: memdiff.Grid("10"), TypeError, "n_cells must be an integer"),
    "Grid n_cells 1": (lambda: memdiff.Grid(1), ValueError, "n_cells must be an integer >= 2, got 1"),
    "Grid n_cells float": (lambda: memdiff.Grid(10.0), TypeError, "n_cells must be an integer"),
    "Grid L nan": (lambda: memdiff.Grid(10, L=NAN), ValueError, "L must be a finite number > 0, got nan"),
    "Grid L inf": (lambda: memdiff.Grid(10, L=INF), ValueError, "L must be a finite number > 0, got inf"),
    "Grid L 0": (lambda: memdiff.Grid(10, L=0), ValueError, "L must be a finite number > 0, got 0"),
    "TimeGrid uniform n 0": (lambda: TimeGrid.uniform(1.0, 0), ValueError, "n_steps must be an integer >= 1"),
    "TimeGrid graded r<1": (lambda: TimeGrid.graded(1.0, 10, 0.5), ValueError, "grading must be .* >= 1, got 0.5"),
    "TimeGrid t not from 0": (lambda: TimeGrid(np.array([0.1, 0.2])), ValueError, "t must start at 0"),
    "TimeGrid t decreasing": (lambda: TimeGrid(np.array([0.0, 0.2, 0.1])), ValueError, "t must be strictly increasing"),
    "TimeGrid t nan": (lambda: TimeGrid(np.array([0.0, NAN])), ValueError, "t must contain only finite"),
    "Fickian D -1": (lambda: kernels.Fickian(-1.0), ValueError, "D must be a finite number > 0, got -1"),
    "Jeffreys k nan": (lambda: kernels.Jeffreys(1, NAN, 1), ValueError, "k must be a finite number > 0, got nan"),
    "Jeffreys D str": (lambda: kernels.Jeffreys("a", 1, 1), TypeError, "D must be a real number"),
    "Jeffreys beta bool": (lambda: kernels.Jeffreys(1, 1, True), TypeError, "beta must be a real number"),
    "PowerLaw alpha 1": (lambda: kernels.PowerLaw(1, 1.0), ValueError, r"alpha must be a finite number in \(0, 1\), got 1.0"),
    "PowerLaw alpha 0": (lambda: kernels.PowerLaw(1, 0.0), ValueError, "alpha must be .* got 0.0"),
    "kernels.get unknown": (lambda: kernels.get("maxwell"), ValueError, "unknown kernel 'maxwell'; available"),
    "kernels.get missing": (lambda: kernels.get("jeffreys", D=1, k=1), TypeError, "kernel 'jeffreys'.*beta"),
    "kernels.get extra": (lambda: kernels.get("jeffreys", D=1, k=1, beta=1, g=2), TypeError, "unexpected keyword argument 'g'"),
    "Tumbler phi 0": (lambda: memdiff.TumblerParameters(R=1, L=1, omega=1, phi=0, delta0=0.1, D=1), ValueError, "phi must be"),
    "Tumbler delta0 big": (lambda: memdiff.TumblerParameters(R=1, L=1, omega=1, phi=0.5, delta0=2, D=1), ValueError, "delta0 must be < 2"),
    "Tumbler R nan": (lambda: memdiff.TumblerParameters(R=NAN, L=1, omega=1, phi=0.5, delta0=0.1, D=1), ValueError, "R must be"),
    # solve
    "solve kernel str": (lambda: solve(kernel="jeffreys"), TypeError, "kernel must be a memdiff.kernels.MemoryKernel"),
    "solve grid int": (lambda: solve(grid=10), TypeError, "grid must be a memdiff.Grid, got 10"),
    "solve c0 nan": (lambda: solve(c0=np.full(10, NAN)), ValueError, "c0 must contain only finite values"),
    "solve c0 inf": (lambda: solve(c0=np.full(10, INF)), ValueError, "c0 must contain only finite values"),
    "solve c0 shape": (lambda: solve(c0=np.ones(9)), ValueError, r"c0 must have shape \(10,\).*got \(9,\)"),
    "solve c0 2-D": (lambda: solve(c0=np.ones((2, 10))), ValueError, r"c0 must have shape \(10,\)"),
    "solve c0 empty": (lambda: solve(c0=[]), ValueError, "c0 must not be empty"),
    "solve c0 str": (lambda: solve(c0="abc"), TypeError, "c0 must be an array of real numbers"),
    "solve c0 complex": (lambda: solve(c0=np.ones(10) * 1j), TypeError, "c0 must be an array of real numbers"),
    "solve c0 callable shape": (lambda: solve(c0=lambda z: z[:3]), ValueError, r"c0 must have shape \(10,\)"),
    "solve t_final -1": (lambda: solve(t_final=-1), ValueError, "t_final must be a finite number > 0, got -1"),
    "solve t_final nan": (lambda: solve(t_final=NAN), ValueError, "t_final must be a finite number > 0, got nan"),
    "solve dt inf": (lambda: solve(dt=INF), ValueError, "dt must be a finite number > 0, got inf"),
    "solve dt str": (lambda: solve(dt="0.1"), TypeError, "dt must be a real number"),
    "solve dt tiny": (lambda: solve(dt=1e-300), ValueError, r"dt must be >= t_final / 1e\+09.*got 1e-300"),
    "solve no dt": (lambda: memdiff.solve(J, G, C0, t_final=1.0), ValueError, "t_final and dt are required"),
    "solve both grids": (lambda: solve(time_grid=TimeGrid.uniform(1, 10)), ValueError, "either t_final and dt, or time_grid"),
    "solve time_grid type": (lambda: memdiff.solve(J, G, C0, time_grid=[0, 1]), TypeError, "time_grid must be a memdiff.TimeGrid"),
    "solve scheme unknown": (lambda: solve(scheme="rk4"), ValueError, "unknown scheme 'rk4'; available"),
    "solve scheme mismatch": (lambda: solve(scheme="gl"), ValueError, "scheme 'gl' does not support kernel Jeffreys"),
    "solve gl graded": (lambda: memdiff.solve(P, G, C0, time_grid=TimeGrid.graded(1, 10, 2), scheme="gl"), ValueError,
                        "time_grid: scheme 'gl' supports uniform time grids only"),
    "solve unknown keyword": (lambda: solve(foo=1), TypeError, "unexpected keyword argument 'foo'"),
    "solve save_at beyond": (lambda: solve(save_at=[2.0]), ValueError, r"save_at must lie in \[0, t_final\] = \[0, 1\], got 2.0"),
    "solve save_at negative": (lambda: solve(save_at=[-0.5]), ValueError, "save_at must lie in .* got -0.5"),
    "solve save_at nan": (lambda: solve(save_at=[NAN]), ValueError, "save_at must contain only finite values"),
    "solve save_at empty": (lambda: solve(save_at=[]), ValueError, "save_at must not be empty"),
    "solve progress str": (lambda: solve(progress="yes"), TypeError, "progress must be True or False, got 'yes'"),
    "solve source not callable": (lambda: solve(source=3.0), TypeError, "source must be a callable"),
    "solve source shape": (lambda: solve(source=lambda t, z: np.ones(3)), ValueError, r"source\(t, z\) must return .* broadcastable"),
    "solve source nan": (lambda: solve(source=lambda t, z: NAN * t * z), ValueError, r"source\(t, z\) must be finite, got nan"),
    "solve source str": (lambda: solve(source=lambda t, z: "x"), ValueError, r"source\(t, z\) must return real values"),
    "solve tol not soe": (lambda: solve(tol=1e-8), ValueError, "tol applies to scheme 'soe' only"),
    "solve tol 2": (lambda: memdiff.solve(P, G, C0, t_final=1, dt=0.1, scheme="soe", tol=2), ValueError, r"tol must be a finite number in \(0, 1\), got 2"),
    "solve checkpoint + source": (lambda: solve(checkpoint="x", source=lambda t, z: 0 * t * z), ValueError, "checkpoint: a run with a source"),
    "solve checkpoint_every str": (lambda: solve(checkpoint="x.ckpt", checkpoint_every="10"), TypeError, "checkpoint_every must be an int"),
    "solve checkpoint_every 0": (lambda: solve(checkpoint="x.ckpt", checkpoint_every=0), ValueError, "checkpoint_every must be an integer >= 1"),
    "two_species cnd0 shape": (lambda: memdiff.solve_two_species(G, C0, C0[:3], D=1, k=1, beta=1, t_final=1, dt=0.1), ValueError, "cnd0 must have shape"),
    "two_species D nan": (lambda: memdiff.solve_two_species(G, C0, C0, D=NAN, k=1, beta=1, t_final=1, dt=0.1), ValueError, "D must be .* got nan"),
    "two_species progress": (lambda: memdiff.solve_two_species(G, C0, C0, D=1, k=1, beta=1, t_final=1, dt=0.1, progress=1), TypeError, "progress must be True or False"),
    # exact solutions and special functions
    "exact Z outside": (lambda: exact.two_species_pulse([2.0], 0.1, beta=1, Da=1, ell=0.2), ValueError, r"Z must lie in \[-1, 1\].*got 2.0"),
    "exact Z nan": (lambda: exact.fickian_pulse([NAN], 0.1, beta=1, ell=0.2), ValueError, "Z must contain only finite"),
    "exact Z empty": (lambda: exact.fractional_pulse([], 0.1, alpha=0.5, ell=0.2), ValueError, "Z must not be empty"),
    "exact T negative": (lambda: exact.two_species_pulse([0.0], -0.1, beta=1, Da=1, ell=0.2), ValueError, "T must be >= 0, got -0.1"),
    "exact T 2-D": (lambda: exact.two_species_pulse([0.0], np.ones((2, 2)), beta=1, Da=1, ell=0.2), ValueError, "T must have 0 or 1 dimension"),
    "exact n_terms 0": (lambda: exact.paper_pulse([0.0], 0.1, beta=1, Da=1, ell=0.2, n_terms=0), ValueError, "n_terms must be an integer >= 1, got 0"),
    "exact n_terms 10.5": (lambda: exact.paper_pulse([0.0], 0.1, beta=1, Da=1, ell=0.2, n_terms=10.5), TypeError, "n_terms must be an integer"),
    "exact ell 0": (lambda: exact.two_species_pulse([0.0], 0.1, beta=1, Da=1, ell=0), ValueError, r"ell must be a finite number in \(0, 1\], got 0"),
    "exact ell 2": (lambda: exact.two_species_pulse([0.0], 0.1, beta=1, Da=1, ell=2), ValueError, "ell must be"),
    "exact Da 0": (lambda: exact.two_species_pulse([0.0], 0.1, beta=1, Da=0, ell=0.2), ValueError, "Da must be a finite number > 0, got 0"),
    "exact alpha 1.5": (lambda: exact.fractional_pulse([0.0], 0.1, alpha=1.5, ell=0.2), ValueError, r"alpha must be a finite number in \(0, 1\]"),
    "modes x negative": (lambda: exact.two_species_modes(-1.0, 0.1, 1, 0, beta=1, Da=1), ValueError, "x must be >= 0, got -1.0"),
    "modes T nan": (lambda: exact.heat_modes(1.0, NAN), ValueError, "T must contain only finite"),
    "modes a0 nan": (lambda: exact.two_species_modes(1.0, 0.1, NAN, 0, beta=1, Da=1), ValueError, "a0 must contain only finite"),
    "fractional_modes T<0": (lambda: exact.fractional_modes(1.0, -1.0, alpha=0.5), ValueError, "T must be >= 0, got -1.0"),
    "paper_modes x<0": (lambda: exact.paper_modes(-2.0, 0.1, beta=1, Da=1), ValueError, "x must be >= 0"),
    "ml alpha 0": (lambda: memdiff.mittag_leffler(1.0, 0.0), ValueError, "alpha must be a finite number > 0, got 0.0"),
    "ml z nan": (lambda: memdiff.mittag_leffler(NAN, 0.5), ValueError, "z must not contain NaN"),
    "ml z +inf": (lambda: memdiff.mittag_leffler(INF, 0.5), ValueError, r"z = \+inf"),
    "ml z str": (lambda: memdiff.mittag_leffler("x", 0.5), TypeError, "z must be an array of real or complex"),
    "ml beta nan": (lambda: memdiff.mittag_leffler(1.0, 0.5, NAN), ValueError, "beta must be a finite number"),
    "soe dt -1": (lambda: soe_approximation(0.5, -1, 1, 1e-9), ValueError, "dt must be a finite number > 0, got -1"),
    "soe tol 0": (lambda: soe_approximation(0.5, 1e-3, 1, 0.0), ValueError, "tol must be"),
    # analysis
    "moments empty": (lambda: A.moments([], []), ValueError, "z must not be empty"),
    "moments c nan": (lambda: A.moments([0.0, 1.0], [NAN, 1.0]), ValueError, "c must contain only finite"),
    "moments shapes": (lambda: A.moments([0.0, 1.0], [1.0, 2.0, 3.0]), ValueError, "c must have z.size = 2"),
    "msd_jeffreys t nan": (lambda: A.msd_jeffreys(NAN, D=1, k=1, beta=1), ValueError, "t must contain only finite"),
    "msd_jeffreys t<0": (lambda: A.msd_jeffreys(-1.0, D=1, k=1, beta=1), ValueError, "t must be >= 0"),
    "msd_fractional alpha": (lambda: A.msd_fractional(1.0, D_alpha=1, alpha=0), ValueError, "alpha must be"),
    "local_exponent window": (lambda: A.local_exponent([1, 2, 3.0], [1, 2, 3.0], window=2), ValueError, "window must be an integer >= 3"),
    "local_exponent shapes": (lambda: A.local_exponent([1, 2, 3.0], [1, 2.0]), ValueError, "t and msd must have the same shape"),
    "fit_power_law window": (lambda: A.fit_power_law([1, 2, 3.0], [1, 2, 3.0], t_min=2, t_max=1), ValueError, "t_min must be < t_max"),
    "alpha2_two_state species": (lambda: A.alpha2_two_state(1.0, k=1, beta=1, species="bed"), ValueError, "species must be one of"),
    "displacement x0 shape": (lambda: A.displacement_moments(np.zeros((3, 4)), x0=np.zeros(5)), ValueError, "x0 must"),
    # files
    "load missing": (lambda: memdiff.load("/nonexistent/x.nc"), ValueError, "path: no file at"),
    "resume missing": (lambda: memdiff.resume("/nonexistent/x.ckpt"), ValueError, "checkpoint: no file at"),
    # particles and fitting
    "particles n 0": (lambda: particles.two_state(0, D=1, k=1, beta=1, t=[1.0]), ValueError, "n_particles must be an integer >= 1, got 0"),
    "particles t unsorted": (lambda: particles.ctrw(5, alpha=0.5, D_alpha=1, t=[1.0, 0.5]), ValueError, "t must be non-decreasing"),
    "particles x0 outside": (lambda: particles.two_state(5, D=1, k=1, beta=1, t=[1.0], x0=2.0), ValueError, r"x0 must lie in \[-L, L\]"),
    "particles alpha 0": (lambda: particles.ctrw(5, alpha=0.0, D_alpha=1, t=[1.0]), ValueError, "alpha must be"),
    "particles seed -1": (lambda: particles.ctrw(5, alpha=0.5, D_alpha=1, t=[1.0], seed=-1), ValueError, "seed must be"),
    "fit t unsorted": (lambda: fit_msd([2.0, 1.0], [1.0, 2.0], model="fickian"), ValueError, "t must be strictly increasing"),
    "fit shapes": (lambda: fit_msd([1.0, 2.0], [1.0], model="fickian"), ValueError, "msd must have the shape of t"),
    "fit model unknown": (lambda: fit_msd([1.0, 2.0], [1.0, 2.0], model="maxwell"), ValueError, "model must be one of"),
    "fit sigma shape": (lambda: fit_msd([1.0, 2.0], [1.0, 2.0], model="fickian", sigma=[1.0, 1.0, 1.0]), ValueError, "sigma must be"),
    "compare criterion": (lambda: compare([1.0, 2.0], [1.0, 2.0], criterion="dic"), ValueError, "criterion must be one of"),
    "sweep spec": (lambda: memdiff.sweep("x", G), TypeError, "spec must be a SolveSpec or a callable"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_refused_naming_the_argument(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    call, exc, pattern = CASES[name]
    with pytest.raises(exc, match=pattern):
        call()


def test_save_at_snaps_to_the_nearest_step_time_and_is_sorted():
    """Documented behaviour: requested save times snap to the nearest step (so the error in time is at
    most dt/2), come out sorted and unique, and Solution.t reports the times actually saved."""
    sol = solve(save_at=[0.56, 0.21, 0.2, 0.94])
    np.testing.assert_allclose(sol.t, [0.2, 0.6, 0.9], rtol=0, atol=1e-15)


# --- the command line --------------------------------------------------------------------

def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as stop:  # argparse: --help (0) or a usage error (2)
            code = stop.code
    return code, out.getvalue(), err.getvalue()


VALUES = st.sampled_from(["1", "0", "-1", "0.5", "1e-3", "nan", "inf", "-inf", "abc", "", "1e400", "3", "0.05",
                          "10", "2.5", "1e-9", "x=1", "D=1", "k=nan", "beta=-1", "D_alpha=1", "alpha=1.5",
                          "alpha=0.5", "jeffreys", "fickian", "power_law", "maxwell", "exponential", "soe", "gl",
                          "l1", "product", "rk4", "pulse", "gaussian", "out.nc", "missing/out.nc", ".", "ckpt",
                          # issue 17 (2): the ends of the double range, -0, the counts beyond int64
                          "-0", "5e-324", "1e-308", "1e308", "1e-300", "1e300", "-0.5", "50", "400", "4", "2",
                          "9223372036854775808", "100000000000000000000", "D=1e308", "D=1e-300"])
OPTIONS = {
    "solve": ["--kernel", "--param", "--t-final", "--dt", "--n-steps", "--grading", "--n-cells", "--L", "--ic",
              "--ell", "--scheme", "--tol", "--n-saves", "--out", "--checkpoint", "--checkpoint-every",
              "--resume", "--progress", "--no-progress", "--bogus"],
    "params": ["--R", "--L", "--omega", "--phi", "--delta0", "--D", "--bogus"],
    "info": ["--bogus"],
    "msd": ["--fit", "--csv", "--bogus"],
    "kernels": ["--bogus"],
}


@st.composite
def argvs(draw):
    command = draw(st.sampled_from([*OPTIONS, "bogus"]))
    argv = [command]
    if command in ("info", "msd") and draw(st.booleans()):
        argv.append(draw(st.sampled_from(["out.nc", "missing.nc", ".", "ckpt"])))
    for _ in range(draw(st.integers(0, 8))):
        if command in OPTIONS:
            argv.append(draw(st.sampled_from(OPTIONS[command])))
        if draw(st.booleans()):
            argv.append(draw(VALUES))
    return argv


def _small_enough(argv):
    """Keep valid runs cheap: no more than ~1e5 cell-steps (the fuzz is about errors, not speed)."""
    def number(flag, default):
        if flag in argv and argv.index(flag) + 1 < len(argv):
            try:
                return float(argv[argv.index(flag) + 1])
            except ValueError:
                return default
        return default

    n = number("--n-cells", 1)
    steps = number("--n-steps", 1)
    t, dt = number("--t-final", 1), number("--dt", 1)
    per = t / dt if (math.isfinite(t / dt) if dt else False) else 1
    return abs(n) * max(abs(steps), abs(per), 1) <= 1e5 or not all(math.isfinite(v) for v in (n, steps, per))


@settings(max_examples=400, deadline=None, derandomize=True)
@given(argv=argvs())
def test_cli_fuzz_never_shows_a_traceback(argv, tmp_path_factory):
    from hypothesis import assume

    assume(_small_enough(argv))
    os.chdir(tmp_path_factory.mktemp("cli"))
    memdiff.solve(J, G, C0, t_final=0.2, dt=0.1).save("out.nc")  # a real file for info/msd
    code, out, err = run_cli(argv)
    assert code in (0, 1, 2), (argv, code, err)
    assert "Traceback" not in err and "Traceback" not in out
    if code != 0:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert lines and lines[-1].startswith(("memdiff", "usage:")) and ": error: " in lines[-1], (argv, err)


def test_ill_posed_user_kernel_warns_and_physical_ones_do_not():
    """A memory that takes away more diffusivity than the local part gives (D_loc + ∫K_reg < 0) makes
    the problem ill-posed; the solver says so. Jeffreys always has D_loc + ∫K_reg = D β/(1+β) > 0."""
    import warnings
    from dataclasses import dataclass

    @dataclass(frozen=True, repr=False)
    class OverDamped(kernels.MemoryKernel):
        D: float = 1.0

        @property
        def local_diffusivity(self):
            return self.D

        def regular(self, t):
            return -5.0 * self.D * np.exp(-np.asarray(t, dtype=float))

        def exponential_sum(self):
            return kernels.ExponentialSum(np.array([-5.0 * self.D]), np.array([1.0]))

    with pytest.warns(RuntimeWarning, match=r"long-time diffusivity .* = -4 is negative.*ill-posed"):
        memdiff.solve(OverDamped(), G, C0, t_final=0.1, dt=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for beta in (1e-62, 1e-4, 1.0, 10.0):  # D beta/(1+beta) - D rounds to -1e-16 at beta = 1e-62: no warning
            memdiff.solve(kernels.Jeffreys(1.0, 1e3, beta), G, C0, t_final=0.1, dt=0.05)
