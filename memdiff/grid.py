"""Uniform cell-centred finite-volume grid on [-L, L] with no-flux walls."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _validate
from .timegrid import check_memory

__all__ = ["Grid"]

#: the accepted half-lengths: with up to MAX_CELLS cells, dz² and 1/dz² (which every flux and
#: implicit coefficient divides by) stay well inside the double range (dz in [2e-108, 1e100])
L_RANGE = (1e-100, 1e100)
#: the most cells a grid may have: each field takes 8 n_cells bytes, the grid itself 16 n_cells
MAX_CELLS = 10**8


@dataclass(frozen=True)
class Grid:
    r"""``n_cells`` equal cells on :math:`[-L, L]`.

    Attributes
    ----------
    n_cells : int
        Number of cells, in [2, 1e8].
    L : float
        Half-length, in [1e-100, 1e100].
    dz : float
        Cell width ``2 L / n_cells``.
    z : ndarray, shape (n_cells,)
        Cell centres.
    edges : ndarray, shape (n_cells + 1,)
        Cell faces, walls included.

    Notes
    -----
    The Neumann modes :math:`\cos(k\pi(z+L)/(2L))`, k = 0 .. n_cells-1, sampled at
    the centres are exact eigenvectors of the discrete Laplacian with no-flux
    walls (the DCT-II basis), with eigenvalues :meth:`laplacian_eigenvalues`.
    Mode k = 2n is :math:`\cos(n\pi z/L)`.

    Examples
    --------
    >>> g = Grid(4)
    >>> g.z, g.dz
    (array([-0.75, -0.25,  0.25,  0.75]), 0.5)
    >>> float(g.integrate([1.0, 2.0, 3.0, 4.0]))
    5.0
    """

    n_cells: int
    L: float = 1.0
    dz: float = field(init=False, repr=False)
    z: np.ndarray = field(init=False, repr=False, compare=False)
    edges: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = _validate.positive_int("n_cells", self.n_cells, minimum=2)
        if n > MAX_CELLS:
            raise ValueError(f"n_cells must be an integer in [2, {MAX_CELLS:.0e}], got {n} (each field would take "
                             f"{8 * n / 2**30:.3g} GiB)")
        L = _validate.positive("L", self.L)
        lo, hi = L_RANGE
        if not lo <= L <= hi:
            raise ValueError(f"L must be a finite number in [{lo:g}, {hi:g}], got {self.L!r}: beyond it dz² or 1/dz² "
                             "(every flux and implicit coefficient divides by dz²) leaves the double range; rescale "
                             "lengths (the model is invariant under z -> z/L with D -> D/L²)")
        # the centres and faces (16 n_cells bytes), against the memory limit before they are allocated
        check_memory(f"n_cells = {n}: the grid's centres and faces", 16.0 * n + 8.0, "use fewer cells")
        object.__setattr__(self, "n_cells", n)
        object.__setattr__(self, "L", L)
        dz = 2.0 * L / n
        edges = np.linspace(-L, L, n + 1)
        z = -L + (np.arange(n) + 0.5) * dz
        z.setflags(write=False)
        edges.setflags(write=False)
        object.__setattr__(self, "dz", dz)
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "edges", edges)

    def laplacian_eigenvalues(self) -> np.ndarray:
        r"""Eigenvalues :math:`x_k = (2/\Delta z)^2\sin^2(k\pi\Delta z/(4L))` of :math:`-\partial_z^2`
        (discrete, Neumann) for the DCT-II modes k = 0 .. n_cells-1."""
        k = np.arange(self.n_cells)
        return (2.0 / self.dz) ** 2 * np.sin(k * np.pi * self.dz / (4.0 * self.L)) ** 2

    def integrate(self, c) -> np.ndarray:
        """``sum_i c[..., i] dz``: the total mass of cell values (last axis = cells)."""
        return np.asarray(c).sum(axis=-1) * self.dz
