"""``memdiff`` on odd values (issue 17, items 2, 4 and the command-line half of 9).

Every option of ``memdiff solve`` is checked by name before any work: a value outside its range
ends with exit code 2 and one line on stderr naming the option, the value and the range; a value
inside gives a readable file whose field has mass 1 (the band and the Gaussian are unit-mass on
any grid). ``memdiff params`` refuses inputs whose derived numbers are not finite normal doubles.
Ctrl-C during the set-up of a run is one line and exit code 130. ``memdiff msd`` on a file with
fewer than 3 saved times prints its table and one warning line; ``memdiff info`` prints the
version recorded in the file.

Most tests call :func:`memdiff.cli.main` in this process (the same exit code and output as the
command, without a new interpreter); the Ctrl-C test runs ``python -m memdiff`` in a child.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import memdiff
from checks import one_error_line, run_here
from memdiff import kernels


SOLVE = ("solve", "--kernel", "fickian", "--param", "D=1", "--t-final", "0.1", "--dt", "0.01", "--n-cells", "20",
         "--out", "o.nc", "--no-progress")


def _with(args, **options):
    """``args`` with ``--name value`` replaced, added, or (value None) removed."""
    out = list(args)
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if flag in out:
            i = out.index(flag)
            if value is None:
                del out[i:i + 2]
            else:
                out[i + 1] = value
        elif value is not None:
            out += [flag, value]
    return out


# --- issue 17, item 2: each value it names ------------------------------------------------------

ELL_RANGE = r"must be a finite number in \(0, 1\] \(the band's half-width as a fraction of L\), got "

ISSUE_17 = {
    # the API's own checks, already one line (kept here so that they stay so)
    "D=1e308": (dict(param="D=1e308"), r"kernel Fickian\(D=1e\+308\) under scheme 'exponential': the implicit "
                r"coefficient W0/dz² = 1e\+308 .* is above 1e\+20"),
    "L 1e-300": (dict(L="1e-300"), r"L must be a finite number in \[1e-100, 1e\+100\], got 1e-300"),
    "L 1e308": (dict(L="1e308"), r"L must be a finite number in \[1e-100, 1e\+100\], got 1e\+308"),
    "t-final 1e300 dt 1e299": (dict(t_final="1e300", dt="1e299"), r"implicit coefficient W0/dz² = 1e\+301"),
    # new checks, by option
    "ell 0": (dict(ell="0"), "--ell " + ELL_RANGE + "0.0$"),
    "ell -0": (dict(ell="-0"), "--ell " + ELL_RANGE + "-0.0$"),
    "ell -0.5": (dict(ell="-0.5"), "--ell " + ELL_RANGE + "-0.5$"),
    "ell nan": (dict(ell="nan"), "--ell " + ELL_RANGE + "nan$"),
    "ell inf": (dict(ell="inf"), "--ell " + ELL_RANGE + "inf$"),
    "ell 50": (dict(ell="50"), "--ell " + ELL_RANGE + "50.0$"),
    "gaussian ell 0": (dict(ic="gaussian", ell="0"), r"--ell must be a finite number in \(0, 1\] \(the Gaussian's "
                       r"width as a fraction of L\), got 0.0$"),
    "ell 1e-300": (dict(ell="1e-300"), r"--ell 1e-300: a band narrower than one cell; one cell this narrow needs "
                   r"1e\+300 cells, more than the 1e\+08 a grid may have: use --ell >= 1e-08$"),
    "n-cells 4": (dict(n_cells="4"), r"--ell 0.2 with --n-cells 4: the band \(2 ell L = 0.4\) is narrower than one "
                  r"cell \(dz = 0.5\); use --n-cells >= 5 or --ell >= 0.25$"),
    "gaussian n-cells 4": (dict(ic="gaussian", n_cells="4"), r"--ell 0.2 with --n-cells 4: the Gaussian \(2 ell L = "
                           r"0.4\) is narrower than one cell \(dz = 0.5\); use --n-cells >= 5 or --ell >= 0.25$"),
    "grading 400": (dict(dt=None, n_steps="10", grading="400"), r"--grading 400 with --n-steps 10 and --t-final 0.1: the "
                    r"first step t_final \(1/n_steps\)\^grading = 1e-401 is below 1e-300, where the step times underflow; "
                    r"use --grading <= 299$"),
    "t-final 1e308 dt 1e307": (dict(t_final="1e308", dt="1e307"), r"--t-final 1e\+308 with 10 steps: the step times j "
                               r"t_final / n_steps overflow .*; use --t-final <= 1.798e\+307 or rescale time$"),
    "t-final 1e-305": (dict(t_final="1e-305", dt="1e-306"), r"--t-final 1e-305 with 10 steps: the step t_final / "
                       r"n_steps = 1e-306 is below 1e-300"),
    "n-saves -3": (dict(n_saves="-3"), r"--n-saves must be an integer >= 2 \(t = 0 and t_final are always saved\), got "
                   r"-3$"),
    "n-saves 1": (dict(n_saves="1"), r"--n-saves must be an integer >= 2 .*got 1$"),
}


@pytest.mark.parametrize("name", list(ISSUE_17))
def test_the_values_of_issue_17_are_refused_in_one_line_naming_the_option(name, tmp_path):
    options, message = ISSUE_17[name]
    r = run_here(*_with(SOLVE, **options), cwd=tmp_path)
    line = one_error_line(r)
    assert re.fullmatch(r"memdiff solve: error: .*", line) and re.search(message, line), line
    assert not (tmp_path / "o.nc").exists()


def test_the_grid_refuses_a_half_length_beyond_its_range_naming_it():
    """``Grid(10, L=1e-300)`` raised OverflowError (dz² = 4e-602); now a ValueError naming L, its
    value and the range."""
    for L in (1e-300, 1e308, 9e-101, 1.1e100):
        with pytest.raises(ValueError, match=r"^L must be a finite number in \[1e-100, 1e\+100\], got " + re.escape(repr(L))):
            memdiff.Grid(10, L=L)


@pytest.mark.parametrize("n_cells, ic, ell", [(3, "pulse", 0.4), (7, "pulse", 0.2), (10, "pulse", 0.1),
                                              (20, "pulse", 0.2), (25, "pulse", 1.0), (5, "pulse", 0.2),
                                              (7, "gaussian", 0.2), (40, "gaussian", 1.0), (20, "gaussian", 0.05)])
def test_the_initial_band_and_gaussian_have_unit_mass_on_any_grid(n_cells, ic, ell, tmp_path):
    """The band of half-width ell L is projected on the cells (cell averages: mass 1 on any grid;
    before, 1/(2 ell L) in the cells whose centre lies inside gave mass 1.67 on 3 cells, 0.71 on 7
    and 0 on 10 cells with ell = 0.1, where the centres lie on the band's edges); the Gaussian is
    normalised to mass 1 on the grid (the walls cut its tails: 0.955 at ell = 0.5)."""
    r = run_here(*_with(SOLVE, n_cells=str(n_cells), ic=ic, ell=repr(ell)), cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    sol = memdiff.load(tmp_path / "o.nc")
    np.testing.assert_allclose(sol.mass(), 1.0, rtol=0, atol=1e-12)
    c0 = sol.c[0]
    assert np.all(c0 >= 0) and c0.max() > 0
    if ic == "pulse":  # the band's exact half-width: its variance (ell L)²/3 to O(dz² / ell L) on coarse grids
        z = sol.grid.z
        if ell == 1.0:
            assert np.all(c0 == c0[0])  # the uniform field, bit for bit
        else:
            inside = np.abs(z) + sol.grid.dz / 2 <= ell * sol.grid.L * (1 + 1e-12)
            assert np.allclose(c0[inside], 1.0 / (2 * ell * sol.grid.L), rtol=1e-12)


# --- memdiff params -----------------------------------------------------------------------------

@pytest.mark.parametrize("args, named, what", [
    (("--R", "1e308", "--L", "1e-308"), "R = 1e+308, phi = 0.5, delta0 = 0.001425", r"beta \[-\] = 1.425e-311"),
    (("--L", "1e200"), "L = 1e+200", r"Da \[-\] = D/\(k L\^2\) overflows"),
    (("--L", "1e-200"), "L = 1e-200", r"Da \[-\] = D/\(k L\^2\) divides by zero"),
    (("--D", "1e-320"), "D = 9.99989e-321", r"Da \[-\] = 1.792e-320"),
    (("--omega", "1e-310"), "R = 0.01425, omega = 1e-310, phi = 0.5, delta0 = 0.001425", r"k \[1/s\] = 1.592e-310"),
])
def test_params_refuses_inputs_whose_derived_numbers_are_not_finite(args, named, what):
    """``memdiff params --R 1e308 --L 1e-308`` printed Da nan (and a subnormal beta) with exit 0;
    --L 1e200 and 1e-200 ended in OverflowError and ZeroDivisionError tracebacks."""
    r = run_here("params", *args)
    line = one_error_line(r)
    assert re.fullmatch(r"memdiff params: error: the inputs .* give .*, not a finite number in \[2.2e-308, 1.8e\+308\] "
                        r"\(a normal double\); rescale the units", line), line
    assert named in line and re.search(what, line), line
    assert r.stdout == ""


def test_a_tumbler_with_non_finite_derived_numbers_is_refused_by_the_api():
    with pytest.raises(ValueError, match=r"^the inputs R = 1e\+308, phi = 0.5, delta0 = 0.001425 give beta \[-\] = "
                       r"1.425e-311"):
        memdiff.TumblerParameters(R=1e308, L=1e-308, omega=3.9, phi=0.5, delta0=0.001425, D=1e-6)
    with pytest.raises(ValueError, match=r"^the inputs L = 1e-300, D = 1e-06, k = 1e\+300 give Da \[-\] = D/\(k L\^2\) "
                       "divides by zero"):
        memdiff.TumblerParameters.from_rates(D=1e-6, k=1e300, beta=0.1, L=1e-300)
    assert memdiff.TumblerParameters.from_rates(D=1e-6, k=1e300, beta=0.1, L=1e-10).Da == pytest.approx(1e-286)
    assert memdiff.TumblerParameters.khan_morris_2005().Da > 0


# --- the fuzz: every solve option over the odd values -------------------------------------------

FLOATS = ("0", "-0", "nan", "inf", "-inf", "1e-308", "1e308", "1e-300", "1e300", "-0.5", "50", "1e-150", "1e150",
          "5e-324", "0.5", "1")
INTS = ("0", "-3", "1", "2", "3", "4", "9", "100000000000000000000", "9223372036854775808", "1000000000000")
#: (option, values, base options): each value of each option on a tiny run
FUZZ = [
    ("t_final", FLOATS, {}),
    ("dt", FLOATS, {}),
    ("L", FLOATS, {}),
    ("ell", FLOATS, {}),
    ("ell", FLOATS, {"ic": "gaussian"}),
    ("grading", FLOATS, {"dt": None, "n_steps": "10", "kernel": "power_law", "param": "D_alpha=1"}),
    ("tol", FLOATS, {"kernel": "power_law", "param": "D_alpha=1", "scheme": "soe"}),
    ("param", [f"D={v}" for v in FLOATS], {}),
    ("n_cells", INTS, {}),
    ("n_steps", INTS, {"dt": None}),
    ("n_saves", INTS, {}),
    ("t_final", FLOATS, {"kernel": "power_law", "param": "D_alpha=1", "scheme": "soe"}),
    ("t_final", FLOATS, {"kernel": "power_law", "param": "D_alpha=1", "scheme": "l1", "dt": None, "n_steps": "10",
                         "grading": "3"}),
]
#: pairs of the issue's values: a tiny or huge time with rates to match, and L with D to match
PAIRS = [dict(t_final="1e300", dt="1e299", param="D=1e-300"), dict(t_final="1e-300", dt="1e-301", param="D=1e300"),
         dict(L="1e100", param="D=1e200"), dict(L="1e-100", param="D=1e-200"), dict(t_final="1e307", dt="1e306"),
         dict(L="1e-100", ell="1e-300"), dict(n_cells="3", ell="1"), dict(n_cells="2", ell="0.5"),
         dict(n_cells="2", ell="0.49"), dict(dt=None, n_steps="3", grading="299"), dict(dt=None, n_steps="3", grading="1e9")]


def _fuzz_cases():
    for option, values, base in FUZZ:
        for value in values:
            options = dict(base)
            params = options.pop("param", None)
            kernel = options.pop("kernel", "fickian")
            argv = _with(SOLVE, kernel=kernel, **options)
            if params is not None or option == "param":
                i = argv.index("--param")
                argv[i + 1] = value if option == "param" else params
                if kernel == "power_law":
                    argv[i + 2:i + 2] = ["--param", "alpha=0.5"]
            if option != "param":
                argv = _with(argv, **{option: value})
            yield argv
    for pair in PAIRS:
        param = pair.pop("param", None)
        argv = _with(SOLVE, **pair)
        if param is not None:
            argv[argv.index("--param") + 1] = param
        yield argv


def test_solve_options_at_odd_values_answer_in_one_line_or_with_a_unit_mass_file(tmp_path):
    """Each solve option over 0, -0, nan, ±inf, the ends of the double range and the values of
    issue 17 (integers up to 2^63 and 10^20 for the counts), on tiny runs: exit 0 with a file that
    ``load`` and ``memdiff info`` read and whose mass is 1 to 1e-10 at every saved time, or exit 2
    with one line naming the option, never a traceback. The counts are printed (-s)."""
    outcomes, t0 = {"solved": 0, "refused": 0}, time.perf_counter()
    refusals = {}
    for i, argv in enumerate(_fuzz_cases()):
        out = tmp_path / f"run{i}.nc"
        argv = _with(argv, out=str(out))
        r = run_here(*argv)
        if r.returncode == 0:
            assert r.stderr == "", (argv, r.stderr)
            sol = memdiff.load(out)
            assert np.all(np.abs(sol.mass() - 1.0) <= 1e-10), (argv, sol.mass())
            assert sol.t[0] == 0.0 and sol.t[-1] == sol.time_grid.t_final, argv
            info = run_here("info", out)
            assert info.returncode == 0 and info.stderr == "", (argv, info.stderr)
            outcomes["solved"] += 1
        else:
            line = one_error_line(r)
            assert line.startswith(("memdiff solve: error: ", "usage: ")), (argv, line)
            assert not out.exists(), argv
            outcomes["refused"] += 1
            refusals[line.split(":")[2].strip().split()[0]] = refusals.get(line.split(":")[2].strip().split()[0], 0) + 1
    seconds = time.perf_counter() - t0
    print(f"\nsolve fuzz: {sum(outcomes.values())} inputs, {outcomes} in {seconds:.1f} s; refusals by first word: "
          f"{dict(sorted(refusals.items()))}")
    assert outcomes["solved"] >= 40 and outcomes["refused"] >= 100, outcomes


def test_huge_save_counts_save_every_step(tmp_path):
    """``--n-saves 2**63`` ended in IndexError and 1e20 in numpy's 'Maximum allowed size exceeded':
    more saves than steps save every step (saved times snap to step times)."""
    for n in ("9223372036854775808", "100000000000000000000", "11", "12"):
        r = run_here(*_with(SOLVE, n_saves=n), cwd=tmp_path)
        assert r.returncode == 0 and r.stderr == "", r.stderr
        sol = memdiff.load(tmp_path / "o.nc")
        np.testing.assert_array_equal(sol.t, sol.time_grid.t)
    r = run_here(*_with(SOLVE, n_saves="3"), cwd=tmp_path)
    np.testing.assert_allclose(memdiff.load(tmp_path / "o.nc").t, [0.0, 0.05, 0.1], rtol=1e-12)


def test_warnings_of_a_solve_are_one_line_each(tmp_path):
    """A RuntimeWarning of the solver (here GL at alpha < 0.1) is one 'memdiff solve: warning:' line,
    not Python's two-line format with a source line."""
    argv = list(SOLVE)
    i = argv.index("--param")
    argv[i:i + 2] = ["--param", "D_alpha=1", "--param", "alpha=0.05", "--scheme", "gl"]
    argv[argv.index("--kernel") + 1] = "power_law"
    r = run_here(*argv, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("memdiff solve: warning: scheme 'gl' with alpha=0.05 < 0.1"), \
        r.stderr


# --- item 4: Ctrl-C during the set-up -----------------------------------------------------------

def test_ctrl_c_during_the_set_up_is_one_line_and_exit_130(tmp_path):
    """The L1 weights of 2**16 steps (an O(N²) series inversion, about 5 s here) were one compiled
    call that Ctrl-C could not stop; it then surfaced as a KeyboardInterrupt traceback (exit -2 or
    1). Built a block of rows at a time, the set-up stops within a fraction of a second: one line,
    exit 130, no file. The child imports memdiff first and says so on stdout, so that the signal
    lands in the set-up, not in the imports."""
    # the compiled loops in numba's cache first: a Ctrl-C while numba compiles is lost in its callback
    memdiff.solve(kernels.PowerLaw(1.0, 0.5), memdiff.Grid(2), np.ones(2), t_final=1.0, dt=0.1, scheme="l1")
    code = ("import runpy, sys, memdiff.solver, memdiff.cli; print('ready', flush=True); "
            "runpy.run_module('memdiff', run_name='__main__', alter_sys=True)")
    args = ["solve", "--kernel", "power_law", "--param", "D_alpha=1", "--param", "alpha=0.5", "--scheme", "l1",
            "--t-final", "1", "--n-steps", str(2**16), "--n-cells", "2", "--ell", "0.5", "--out", str(tmp_path / "o.nc"), "--no-progress"]
    # a test runner's worker may ignore SIGINT, and children inherit that: give the child the default
    p = subprocess.Popen([sys.executable, "-c", code, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert p.stdout.readline() == "ready\n"
    time.sleep(0.7)  # parsing, the checks and the first rows of the weights
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    waited = time.perf_counter() - sent
    assert p.returncode == 130, (p.returncode, err[-2000:])
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert err == "memdiff solve: interrupted during set-up, before the first step; nothing was written\n"
    assert out == "" and not (tmp_path / "o.nc").exists()
    assert waited < 2.0, waited


def test_the_l1_weights_built_in_blocks_are_those_of_one_call():
    """The blocked series inversion does the same operations in the same order: bit for bit."""
    from memdiff import _numba
    from memdiff.quadrature.direct import l1_weights

    for n in (0, 1, 2, 3, 10, 4000, 20000):
        b = l1_weights(0.37, n)
        blocked = _numba.reciprocal_series(b)
        old = _numba.RECIPROCAL_BUDGET
        try:
            _numba.RECIPROCAL_BUDGET = 1e12  # one block
            whole = _numba.reciprocal_series(b)
            _numba.RECIPROCAL_BUDGET = 1.0  # one row a block
            rows = _numba.reciprocal_series(b) if n <= 4000 else whole
        finally:
            _numba.RECIPROCAL_BUDGET = old
        np.testing.assert_array_equal(blocked, whole)
        np.testing.assert_array_equal(rows, whole)


# --- item 9, the command line: memdiff msd on few saves; memdiff info's version ------------------

@pytest.mark.parametrize("saves", [[0.0], [0.0, 0.1]])
def test_msd_on_one_or_two_saved_times_prints_the_table_and_says_why_the_exponent_is_nan(saves, tmp_path):
    path = tmp_path / "few.nc"
    memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(20), lambda z: np.where(np.abs(z) < 0.2, 2.5, 0.0), t_final=0.1,
                  dt=0.01, save_at=saves).save(path)
    sol = memdiff.load(path)
    for extra in ((), ("--csv",)):
        r = run_here("msd", path, *extra)
        assert r.returncode == 0, r.stderr
        assert r.stderr == (f"memdiff msd: warning: the local exponent needs at least 3 saved times; '{path}' has "
                            f"{len(saves)}, so its column is nan\n")
        rows = [line for line in r.stdout.splitlines() if re.match(r"^ *\d", line)]
        assert len(rows) == len(saves)
        values = np.array([[float(x) for x in re.split(r"[ ,]+", row.strip())] for row in rows])
        np.testing.assert_allclose(values[:, 1], sol.msd(), rtol=1e-6)
        assert np.all(np.isnan(values[:, 3]))


def test_msd_warnings_of_the_moments_are_one_line_each(tmp_path):
    """A field without mass: the moments warn (RuntimeWarning naming the rows); memdiff msd prints
    each as one 'memdiff msd: warning:' line, not Python's two-line format."""
    path = tmp_path / "empty.nc"
    memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(10), np.zeros(10), t_final=0.1, dt=0.01).save(path)
    r = run_here("msd", path)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert lines and all(line.startswith("memdiff msd: warning: ") for line in lines), r.stderr
    assert any("mass" in line for line in lines), r.stderr
    assert "Traceback" not in r.stderr and "warnings.warn" not in r.stderr and ".py:" not in r.stderr


def test_info_prints_the_version_recorded_in_the_file(tmp_path):
    """Not the installed version: a file written by another memdiff says which."""
    from memdiff._netcdf import ENGINE
    from memdiff.io import xarray_module

    path, edited = tmp_path / "a.nc", tmp_path / "b.nc"
    memdiff.solve(kernels.Fickian(1.0), memdiff.Grid(10), np.ones(10), t_final=0.1, dt=0.01).save(path)
    xr = xarray_module()
    with xr.open_dataset(path, engine=ENGINE, mask_and_scale=False, decode_times=False) as ds:
        ds.load()
        ds.attrs["memdiff_version"] = "0.0.1-test"
        ds.to_netcdf(edited, engine=ENGINE)
    memdiff.load(edited)  # the version is not one of the digested attributes: the file still loads
    r = run_here("info", edited)
    assert r.returncode == 0, r.stderr
    assert "  written by memdiff 0.0.1-test; solve took " in r.stdout, r.stdout
    r = run_here("info", path)
    assert f"  written by memdiff {memdiff.__version__}; " in r.stdout


# --- bed laws on the command line ----------------------------------------------------------------

def test_solve_with_a_bed_law_writes_the_run_the_api_gives(tmp_path):
    """`--bed gamma:shape=0.5,mean=0.05` builds residence.Gamma(0.5, 0.05) for mobile_immobile (which
    the command line could not run: its bed "needs --param", which takes numbers only); the file
    holds that kernel and the field the API computes from the same initial state, bit for bit."""
    from memdiff import residence

    out = tmp_path / "mi.nc"
    r = run_here("solve", "--kernel", "mobile_immobile", "--param", "D=1", "--param", "k=20", "--bed",
                 "gamma:shape=0.5,mean=0.05", "--t-final", "0.1", "--dt", "1e-3", "--n-cells", "40", "--n-saves", "5",
                 "--out", out, "--no-progress")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    back = memdiff.load(out)
    kern = kernels.MobileImmobile(1.0, 20.0, residence.Gamma(0.5, 0.05))
    assert back.kernel == kern
    ref = memdiff.solve(kern, back.grid, back.c[0], t_final=0.1, dt=1e-3, save_at=back.t)
    np.testing.assert_array_equal(back.c, ref.c)
    r = run_here("kernels")
    assert "parameters: D > 0, k > 0, bed (a bed law: --bed LAW:NAME=VALUE,...)" in r.stdout


@pytest.mark.parametrize("extra, message", [
    ((), r"kernel 'mobile_immobile' needs parameters D, k, bed; missing: bed \(give them with --param NAME=VALUE; a bed "
         r"law with --bed\)"),
    (("--bed", "weibull:k=1"), r"argument --bed: --bed takes LAW:NAME=VALUE,\.\.\. with LAW one of exponential, gamma, .*"
                               r"got 'weibull:k=1'"),
    (("--bed", "gamma:shape=x"), r"argument --bed: --bed gamma: takes NAME=VALUE numbers separated by commas, got "
                                 r"'shape=x'"),
    (("--bed", "gamma:shape=-1,mean=0.05"), r"--bed gamma: shape must be a finite number > 0, got -1.0"),
    (("--bed", "gamma:shape=0.5"), r"--bed gamma takes shape, mean; missing: mean"),
    (("--bed", "gamma:shape=0.5,mean=1,scale=2"), r"--bed gamma takes shape, mean; unknown: scale"),
    (("--bed", "gamma:shape=1,shape=2"), r"argument --bed: --bed gamma: shape is given twice"),
])
def test_a_bad_bed_law_is_one_line_naming_bed(tmp_path, extra, message):
    r = run_here("solve", "--kernel", "mobile_immobile", "--param", "D=1", "--param", "k=20", *extra, "--t-final", "0.1",
                 "--dt", "1e-2", "--n-cells", "20", "--out", tmp_path / "x.nc")
    line = one_error_line(r)
    assert re.fullmatch(r"memdiff solve: error: " + message, line), line
    assert not (tmp_path / "x.nc").exists()


def test_resume_takes_the_bed_law_from_its_checkpoint(tmp_path):
    args = ("solve", "--kernel", "mobile_immobile", "--param", "D=1", "--param", "k=20", "--bed", "exponential:mean=0.5",
            "--t-final", "0.05", "--dt", "1e-3", "--n-cells", "20", "--out", tmp_path / "a.nc", "--checkpoint",
            tmp_path / "a.ckpt", "--checkpoint-every", "10", "--no-progress")
    assert run_here(*args).returncode == 0
    r = run_here("solve", "--resume", tmp_path / "a.ckpt", "--bed", "exponential:mean=1", "--out", tmp_path / "b.nc")
    assert one_error_line(r) == "memdiff solve: error: --resume takes the run from its checkpoint: drop --bed"
    r = run_here("solve", "--resume", tmp_path / "a.ckpt", "--out", tmp_path / "b.nc", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert memdiff.load(tmp_path / "b.nc").kernel == memdiff.load(tmp_path / "a.nc").kernel
