"""memdiff.Grid: cell centres, faces and widths, the discrete Neumann Laplacian's spectrum against
a matrix built here and its closed form, integration, and the refusals at the ends of its ranges."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from memdiff import Grid
from memdiff.grid import L_RANGE, MAX_CELLS


def neumann_laplacian(n: int, dz: float) -> np.ndarray:
    """-d²/dz² of the finite-volume scheme with no-flux walls: the flux between cells i and i+1
    is (c[i+1] - c[i])/dz and none crosses the walls, so rows 0 and n-1 have one neighbour."""
    a = np.zeros((n, n))
    for i in range(n):
        for j in (i - 1, i + 1):
            if 0 <= j < n:
                a[i, i] += 1.0
                a[i, j] -= 1.0
    return a / dz**2


@pytest.mark.parametrize("n,L", [(2, 1.0), (5, 1.0), (40, 0.3), (101, 7.0)])
def test_centres_faces_and_width(n, L):
    """Faces -L + 2L i/n (walls exactly at ±L), centres half-way between faces, width 2L/n:
    checked against exact rational arithmetic (n and L are exact doubles here)."""
    g = Grid(n, L=L)
    Lq = Fraction(L)
    faces = [-Lq + 2 * Lq * i / n for i in range(n + 1)]
    centres = [(a + b) / 2 for a, b in zip(faces[:-1], faces[1:])]
    assert g.n_cells == n and g.L == L
    assert g.dz == pytest.approx(float(2 * Lq / n), rel=1e-15)
    assert g.edges.shape == (n + 1,) and g.z.shape == (n,)
    assert g.edges[0] == -L and g.edges[-1] == L
    np.testing.assert_allclose(g.edges, [float(f) for f in faces], rtol=0, atol=4 * np.finfo(float).eps * L)
    np.testing.assert_allclose(g.z, [float(c) for c in centres], rtol=0, atol=4 * np.finfo(float).eps * L)
    # mirror symmetry about 0 and equal spacing
    np.testing.assert_allclose(g.z, -g.z[::-1], rtol=0, atol=4 * np.finfo(float).eps * L)
    np.testing.assert_allclose(np.diff(g.z), g.dz, rtol=1e-12)


def test_a_grid_is_frozen_and_its_arrays_read_only():
    g = Grid(8)
    for arr in (g.z, g.edges):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 0.0
    with pytest.raises(AttributeError):
        g.n_cells = 9
    assert Grid(8) == g and Grid(8, L=2.0) != g and hash(Grid(8)) == hash(g)
    assert repr(g) == "Grid(n_cells=8, L=1.0)"


@pytest.mark.parametrize("n,L", [(2, 1.0), (3, 1.0), (16, 0.5), (33, 2.0), (200, 1.0)])
def test_laplacian_eigenvalues_are_the_spectrum_of_the_neumann_matrix(n, L):
    """The eigenvalues of the matrix above (LAPACK), and the closed form 4/dz² sin²(kπ/(2n));
    each DCT-II mode cos(kπ(z+L)/(2L)) sampled at the centres is its eigenvector."""
    g = Grid(n, L=L)
    lam = g.laplacian_eigenvalues()
    a = neumann_laplacian(n, g.dz)
    scale = 4.0 / g.dz**2
    assert lam.shape == (n,) and lam[0] == 0.0 and np.all(np.diff(lam) > 0)
    np.testing.assert_allclose(lam, np.linalg.eigvalsh(a), rtol=0, atol=1e-12 * scale)
    k = np.arange(n)
    np.testing.assert_allclose(lam, scale * np.sin(k * np.pi / (2 * n)) ** 2, rtol=1e-13, atol=1e-13 * scale)
    modes = np.cos(np.outer(k, g.z + L) * np.pi / (2 * L))  # row k: mode k at the centres
    np.testing.assert_allclose(modes @ a.T, lam[:, None] * modes, rtol=0, atol=1e-11 * scale)


def test_even_modes_are_the_cosines_of_the_exact_solutions():
    """Mode k = 2m is cos(mπz/L), the Neumann cosine of the exact series, and its eigenvalue
    tends to (mπ/L)² as the cells shrink (second order)."""
    L, m = 1.5, 3
    errors = []
    for n in (40, 80, 160):
        g = Grid(n, L=L)
        k = 2 * m
        np.testing.assert_allclose(np.cos(k * np.pi * (g.z + L) / (2 * L)), (-1) ** m * np.cos(m * np.pi * g.z / L),
                                   rtol=0, atol=1e-13)
        errors.append(abs(g.laplacian_eigenvalues()[k] - (m * np.pi / L) ** 2))
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.01) and errors[1] / errors[2] == pytest.approx(4.0, rel=0.01)


def test_integrate_sums_cell_values_times_the_width():
    g = Grid(25, L=0.8)
    rng = np.random.default_rng(3)
    c = rng.random((4, 25))
    got = g.integrate(c)
    assert got.shape == (4,)
    np.testing.assert_allclose(got, [math.fsum(row) * 2 * 0.8 / 25 for row in c], rtol=1e-14)
    assert g.integrate(np.ones(25)) == pytest.approx(2 * 0.8, rel=1e-14)
    assert g.integrate(list(c[0])) == pytest.approx(got[0], rel=1e-15)  # any array-like


def test_the_ends_of_the_ranges_are_accepted():
    """n_cells = 2 and L at both ends of L_RANGE give the grid of the formulas (dz², 1/dz² are doubles)."""
    g = Grid(2)
    np.testing.assert_array_equal(g.z, [-0.5, 0.5])
    np.testing.assert_allclose(g.laplacian_eigenvalues(), [0.0, 2.0], rtol=1e-15, atol=0)  # [[1, -1], [-1, 1]]
    for L in L_RANGE:
        g = Grid(MAX_CELLS // 10**6, L=L)  # 100 cells: dz from 2e-102 to 2e98
        assert g.dz == pytest.approx(2 * L / 100, rel=1e-15)
        assert math.isfinite(g.dz**2) and g.dz**2 > 0 and math.isfinite(1 / g.dz**2)
        assert np.all(np.isfinite(g.laplacian_eigenvalues()))


@pytest.mark.slow
def test_the_largest_grid():
    """MAX_CELLS = 1e8 cells is accepted, its first and last centres one half-width from the
    walls (1.6 GB of centres and faces: 2-7 s, all of it allocation)."""
    assert MAX_CELLS == 10**8
    g = Grid(MAX_CELLS)
    try:
        assert g.z.size == MAX_CELLS and g.dz == 2e-8
        assert g.z[0] == pytest.approx(-1 + 1e-8, abs=1e-15) and g.z[-1] == pytest.approx(1 - 1e-8, abs=1e-15)
        assert g.edges[0] == -1.0 and g.edges[-1] == 1.0
    finally:
        del g


@pytest.mark.parametrize("kwargs,exc,match", [
    (dict(n_cells=1), ValueError, r"^n_cells must be an integer >= 2, got 1$"),
    (dict(n_cells=0), ValueError, r"^n_cells must be an integer >= 2, got 0$"),
    (dict(n_cells=-5), ValueError, r"^n_cells must be an integer >= 2, got -5$"),
    (dict(n_cells=MAX_CELLS + 1), ValueError, r"^n_cells must be an integer in \[2, 1e\+08\], got 100000001 \(each field"),
    (dict(n_cells=10.0), TypeError, r"^n_cells must be an integer >= 2, got 10.0$"),
    (dict(n_cells=True), TypeError, r"^n_cells must be an integer >= 2, got True$"),
    (dict(n_cells="10"), TypeError, r"^n_cells must be an integer >= 2, got '10'$"),
    (dict(n_cells=8, L=0.0), ValueError, r"^L must be a finite number > 0, got 0.0$"),
    (dict(n_cells=8, L=-1.0), ValueError, r"^L must be a finite number > 0, got -1.0$"),
    (dict(n_cells=8, L=math.nan), ValueError, r"^L must be a finite number > 0, got nan$"),
    (dict(n_cells=8, L=math.inf), ValueError, r"^L must be a finite number > 0, got inf$"),
    (dict(n_cells=8, L="1"), TypeError, r"^L must be a real number > 0, got '1'$"),
    (dict(n_cells=8, L=L_RANGE[0] * 0.99), ValueError, r"^L must be a finite number in \[1e-100, 1e\+100\], got 9.9e-101: "),
    (dict(n_cells=8, L=L_RANGE[1] * 1.01), ValueError, r"^L must be a finite number in \[1e-100, 1e\+100\], got 1.01e\+100: "),
])
def test_refusals_name_the_argument_and_the_value(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        Grid(**kwargs)


def test_numpy_integers_are_accepted():
    g = Grid(np.int64(12), L=np.float64(2.0))
    assert type(g.n_cells) is int and type(g.L) is float and g == Grid(12, L=2.0)
