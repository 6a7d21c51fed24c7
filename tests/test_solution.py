"""memdiff.Solution and TwoSpeciesSolution: the moments against sums computed here (math.fsum,
two passes) and against fields whose moments are known exactly, read-only arrays with writable
results, interpolation, repr, pickling, and the errors naming what is wrong."""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle
import warnings

import numpy as np
import pytest

import memdiff
from memdiff import Grid, Solution, TimeGrid, TwoSpeciesSolution, kernels

GRID = Grid(37, L=2.5)
T = np.array([0.0, 0.1, 0.25, 0.7])
RNG = np.random.default_rng(20)
C = RNG.random((T.size, GRID.n_cells)) + 0.05
KERNEL = kernels.Jeffreys(1.0, 3.0, 0.5)


def make(c=C, t=T, grid=GRID, **kw) -> Solution:
    args = dict(t=t, z=grid.z, c=c, kernel=KERNEL, scheme="exponential", dt=0.05, n_steps=14, wall_time=0.01,
                grid=grid, time_grid=TimeGrid.uniform(0.7, 14))
    args.update(kw)
    return Solution(**args)


def make_two(cd=C, cnd=None, t=T) -> TwoSpeciesSolution:
    cnd = C[:, ::-1] * 0.5 if cnd is None else cnd
    return TwoSpeciesSolution(t=t, z=GRID.z, cd=cd, cnd=cnd, D=1.0, k=3.0, beta=0.5, dt=0.05, n_steps=14,
                              wall_time=0.01, grid=GRID)


def reference_moments(z, c, dz):
    """Mass, centroid and variance about it of each row, by correctly rounded sums in two passes."""
    mass, mean, var = [], [], []
    for row in np.atleast_2d(c):
        m0 = math.fsum(row)
        m1 = math.fsum(zi * ci for zi, ci in zip(z, row)) / m0
        mass.append(m0 * dz)
        mean.append(m1)
        var.append(math.fsum((zi - m1) ** 2 * ci for zi, ci in zip(z, row)) / m0)
    return np.array(mass), np.array(mean), np.array(var)


# -- moments ------------------------------------------------------------------------------


def test_mass_centroid_msd_against_two_pass_sums():
    sol = make()
    mass, mean, var = reference_moments(GRID.z, C, GRID.dz)
    np.testing.assert_allclose(sol.mass(), mass, rtol=1e-14)
    np.testing.assert_allclose(sol.centroid(), mean, rtol=0, atol=1e-14 * GRID.L)
    np.testing.assert_allclose(sol.msd(), var, rtol=1e-13)
    for got in (sol.mass(), sol.centroid(), sol.msd()):
        assert got.shape == (T.size,)


def test_moments_of_fields_known_exactly():
    """One occupied cell: mass dz·c, centroid at its centre, MSD 0. Two equal cells i and j:
    centroid half-way, MSD ((z_j - z_i)/2)². The uniform field: MSD of n points evenly spaced,
    dz²(n²-1)/12 (the cell-centre convention: a continuum band would give L²/3)."""
    n, dz, z = GRID.n_cells, GRID.dz, GRID.z
    c = np.zeros((3, n))
    c[0, 5] = 2.0
    c[1, [3, 20]] = 1.0
    c[2] = 1.0
    sol = make(c=c, t=T[:3])
    np.testing.assert_allclose(sol.mass(), [2.0 * dz, 2.0 * dz, n * dz], rtol=1e-14)
    np.testing.assert_allclose(sol.centroid(), [z[5], (z[3] + z[20]) / 2, 0.0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(sol.msd(), [0.0, ((z[20] - z[3]) / 2) ** 2, dz**2 * (n**2 - 1) / 12], rtol=1e-13, atol=1e-15)


def test_moments_follow_a_shift_and_a_scaling_of_the_field():
    """Scaling c by a scales the mass and leaves centroid and MSD; mirroring z -> -z flips the
    centroid and keeps the MSD (the grid is symmetric)."""
    sol, scaled, mirrored = make(), make(c=3.5 * C), make(c=C[:, ::-1])
    np.testing.assert_allclose(scaled.mass(), 3.5 * sol.mass(), rtol=1e-14)
    np.testing.assert_allclose(scaled.centroid(), sol.centroid(), rtol=0, atol=1e-14)
    np.testing.assert_allclose(scaled.msd(), sol.msd(), rtol=1e-13)
    np.testing.assert_allclose(mirrored.centroid(), -sol.centroid(), rtol=0, atol=1e-14)
    np.testing.assert_allclose(mirrored.msd(), sol.msd(), rtol=1e-13)


def test_spreading_is_the_variance_growth_since_t0():
    sol = make()
    var = reference_moments(GRID.z, C, GRID.dz)[2]
    got = sol.spreading()
    assert got[0] == 0.0
    np.testing.assert_allclose(got, var - var[0], rtol=0, atol=1e-13 * var.max())


def test_spreading_needs_the_initial_state():
    sol = make(c=C[1:], t=T[1:])
    with pytest.raises(ValueError, match=r"^spreading needs the initial state: include t = 0 in save_at \(the first saved time is 0.1\)"):
        sol.spreading()
    with pytest.raises(ValueError, match=r"spreading needs the initial state"):
        sol.fit_spreading(0.1, 0.7)


def power_law_spreading(grid, t, A, gamma):
    """Cell values whose spreading is A t^gamma exactly: b in each of the two central cells
    (variance dz²/4) plus a(t) in every cell (variance V = dz²(n²-1)/12 alone), with a(t) solved
    from (a n V + 2b dz²/4)/(a n + 2b) = dz²/4 + A t^gamma."""
    n, dz = grid.n_cells, grid.dz
    V, b = dz**2 * (n**2 - 1) / 12, 1.0
    v = dz**2 / 4 + A * t**gamma
    a = 2 * b * A * t**gamma / (n * (V - v))
    c = a[:, None] * np.ones(n)
    c[:, n // 2 - 1 : n // 2 + 1] += b
    return c


def test_fit_spreading_recovers_a_power_law():
    grid = Grid(400)
    t = np.r_[0.0, np.geomspace(0.01, 1.0, 30)]
    c = power_law_spreading(grid, t, 0.01, 0.6)
    sol = make(c=c, t=t, grid=grid, time_grid=TimeGrid.uniform(1.0, 100))
    var = reference_moments(grid.z, c, grid.dz)[2]
    np.testing.assert_allclose(var - var[0], 0.01 * t**0.6, rtol=1e-9)  # the construction holds
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # far from the walls and from the rounding of the initial variance
        fit = sol.fit_spreading(0.01, 1.0)
    assert fit.quantity == "spreading" and fit.n_points == 30 and (fit.t_min, fit.t_max) == (0.01, 1.0)
    assert fit.exponent == pytest.approx(0.6, rel=1e-8) and fit.prefactor == pytest.approx(0.01, rel=1e-8)


def test_fit_spreading_warns_where_the_walls_of_this_grid_take_over():
    """Spreading up to 0.05 > 0.1 L²/3 on L = 1: the window reaches the walls; on L = 2 it does not."""
    t = np.r_[0.0, np.geomspace(0.01, 1.0, 30)]
    for L, warns in ((1.0, True), (2.0, False)):
        grid = Grid(400, L=L)
        sol = make(c=power_law_spreading(grid, t, 0.05, 0.6), t=t, grid=grid)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sol.fit_spreading(0.01, 1.0)
        assert [("reaches the walls" in str(w.message)) for w in caught] == ([True] if warns else []), L


# -- interpolation ------------------------------------------------------------------------


def test_at_a_saved_time_and_between_two():
    sol = make()
    np.testing.assert_array_equal(sol.at(0.25), C[2])
    w = (0.4 - 0.25) / (0.7 - 0.25)
    np.testing.assert_allclose(sol.at(0.4), (1 - w) * C[2] + w * C[3], rtol=1e-15)
    np.testing.assert_array_equal(sol.at(0.25 + 1e-14), C[2])  # within rounding of a saved time
    for bad in (-0.01, 0.71):
        with pytest.raises(ValueError, match=rf"^t must lie in the saved range \[0, 0.7\], got {bad}"):
            sol.at(bad)
    with pytest.raises(TypeError, match=r"^t must be a real number, got 'a'"):
        sol.at("a")
    with pytest.raises(ValueError, match=r"^t must be a finite number, got nan"):
        sol.at(math.nan)


# -- read-only arrays, writable results ---------------------------------------------------


def test_arrays_are_read_only_and_the_callers_stay_writable():
    c = C.copy()
    t = T.copy()
    sol = make(c=c, t=t)
    for name in ("t", "z", "c"):
        arr = getattr(sol, name)
        assert not arr.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        sol.c[1:, :] *= 2.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.c = c
    # no copy is made, and the arrays handed in keep their own flags
    assert np.shares_memory(sol.c, c) and c.flags.writeable and t.flags.writeable
    np.testing.assert_array_equal(sol.c, C)


def test_derived_arrays_are_new_and_writable():
    sol = make()
    results = [sol.mass(), sol.centroid(), sol.msd(), sol.spreading(), sol.at(0.25), sol.at(0.4), sol.c.copy()]
    for r in results:
        assert r.flags.writeable and not np.shares_memory(r, sol.c)
        r[...] = -1.0
    np.testing.assert_array_equal(sol.c, C)  # writing into the results changed nothing
    np.testing.assert_allclose(sol.mass(), reference_moments(GRID.z, C, GRID.dz)[0], rtol=1e-14)


def test_pickle_copy_and_replace_keep_the_arrays_read_only():
    sol = make()
    for other in (pickle.loads(pickle.dumps(sol)), copy.deepcopy(sol), copy.copy(sol), dataclasses.replace(sol, c=2 * C)):
        for name in ("t", "z", "c"):
            assert not getattr(other, name).flags.writeable, name
    back = pickle.loads(pickle.dumps(sol))
    np.testing.assert_array_equal(back.c, sol.c)
    assert back.kernel == sol.kernel and back.grid == sol.grid
    np.testing.assert_array_equal(back.time_grid.t, sol.time_grid.t)


def test_repr_names_the_run_but_not_the_grids():
    text = repr(make(tol=None))
    assert text.startswith("Solution(t=array([") and "kernel=Jeffreys(D=1.0, k=3.0, beta=0.5)" in text
    assert "scheme='exponential'" in text and "dt=0.05" in text and "n_steps=14" in text and "tol=None" in text
    assert "grid=" not in text and "time_grid=" not in text
    two = repr(make_two())
    assert two.startswith("TwoSpeciesSolution(t=array([") and "D=1.0, k=3.0, beta=0.5" in two and "grid=" not in two


# -- two species -------------------------------------------------------------------------


def test_two_species_moments_per_species():
    cnd = RNG.random(C.shape)
    sol = make_two(cnd=cnd)
    total = C + cnd
    np.testing.assert_array_equal(sol.total, total)
    np.testing.assert_allclose(sol.mass(), reference_moments(GRID.z, total, GRID.dz)[0], rtol=1e-14)
    for species, field in (("cd", C), ("cnd", cnd), ("total", total)):
        var = reference_moments(GRID.z, field, GRID.dz)[2]
        np.testing.assert_allclose(sol.msd(species), var, rtol=1e-13)
        np.testing.assert_allclose(sol.spreading(species), var - var[0], rtol=0, atol=1e-13 * var.max())
    np.testing.assert_array_equal(sol.msd(), sol.msd("cd"))
    cd, cn = sol.at(0.4)
    w = (0.4 - 0.25) / (0.7 - 0.25)
    np.testing.assert_allclose(cd, (1 - w) * C[2] + w * C[3], rtol=1e-15)
    np.testing.assert_allclose(cn, (1 - w) * cnd[2] + w * cnd[3], rtol=1e-15)


def test_two_species_arrays_are_read_only_and_results_writable():
    sol = make_two()
    for name in ("t", "z", "cd", "cnd"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(sol, name)[0] = 1.0
    for r in (sol.total, sol.mass(), sol.msd("cnd"), sol.spreading("total"), *sol.at(0.25), *sol.at(0.4)):
        assert r.flags.writeable and not np.shares_memory(r, sol.cd) and not np.shares_memory(r, sol.cnd)
    back = pickle.loads(pickle.dumps(sol))
    assert not back.cd.flags.writeable and not back.cnd.flags.writeable


@pytest.mark.parametrize("call", [lambda s: s.msd("both"), lambda s: s.spreading("c"), lambda s: s.fit_spreading(0.1, 0.7, "cd ")])
def test_two_species_refuse_an_unknown_species_by_name(call):
    with pytest.raises(ValueError, match=r"^species must be one of 'cd', 'cnd', 'total', got '(both|c|cd )'$"):
        call(make_two())


# -- what the solver and the files hand back ---------------------------------------------


def test_a_solve_and_a_loaded_file_give_read_only_arrays(tmp_path):
    """A graded run: dt is its largest (last) step; the arrays of the solution and of the file
    read back are read-only, and a copy is the way to modify them."""
    grid = Grid(16)
    c0 = 1.0 + np.cos(np.pi * grid.z)
    tg = TimeGrid.graded(0.1, 12, 2.0)
    sol = memdiff.solve(kernels.PowerLaw(1.0, 0.5), grid, c0, time_grid=tg, scheme="l1")
    assert sol.dt == float(np.diff(tg.t).max()) == float(tg.t[-1] - tg.t[-2])
    back = memdiff.load(sol.save(tmp_path / "run.nc"))
    for s in (sol, back):
        for name in ("t", "z", "c"):
            assert not getattr(s, name).flags.writeable, name
    np.testing.assert_array_equal(back.c, sol.c)
    edited = back.c.copy()
    edited[-1] = 0.0
    assert edited.flags.writeable and back.c[-1].any()
    two = memdiff.solve_two_species(grid, c0, 0.5 * c0, D=1.0, k=2.0, beta=0.5, t_final=0.1, dt=0.01)
    assert not two.cd.flags.writeable and not two.cnd.flags.writeable and not two.t.flags.writeable
    np.testing.assert_allclose(two.mass(), two.mass()[0], rtol=1e-12)  # the two species together conserve mass
