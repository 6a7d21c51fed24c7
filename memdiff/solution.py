"""Results of a solve: frozen, typed, with the moments researchers ask for."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _validate
from .analysis.moments import moments
from .grid import Grid
from .kernels import MemoryKernel
from .timegrid import TimeGrid

__all__ = ["Solution", "TwoSpeciesSolution"]


def _moments(z: np.ndarray, c: np.ndarray, dz: float, t: np.ndarray, name: str = "c"):
    """Mass, centroid and variance per saved time; a time without positive mass warns, naming it."""
    m = moments(z, c, dz, t=t, name=name)
    return m.mass, m.mean, m.variance


def _mass(c: np.ndarray, dz: float) -> np.ndarray:
    """Σ c Δz per row, as :func:`~memdiff.analysis.moments` sums it (a zero mass is an answer here)."""
    return c.sum(axis=-1) * dz


def _spreading(t: np.ndarray, variance: np.ndarray) -> np.ndarray:
    if t.size == 0 or t[0] != 0.0:
        raise ValueError("spreading needs the initial state: include t = 0 in save_at "
                         f"(the first saved time is {t[0]:g})" if t.size else "spreading: no saved times")
    return variance - variance[0]


def _fit_spreading(t, variance, L, t_min, t_max):
    from .analysis.scaling import fit_spreading

    return fit_spreading(t, _spreading(t, variance), t_min=t_min, t_max=t_max, L=L, initial_variance=variance[0])


def _read_only(obj, names) -> None:
    """Replace each array attribute ``names`` of the frozen ``obj`` by a read-only view of it (no
    copy: the solver's buffers, and arrays a caller passed in, keep their own flags)."""
    for name in names:
        view = np.asarray(getattr(obj, name)).view()
        view.setflags(write=False)
        object.__setattr__(obj, name, view)


def _interpolate(t_saved: np.ndarray, fields: np.ndarray, t) -> np.ndarray:
    t = _validate.real_scalar("t", t)
    lo, hi = t_saved[0], t_saved[-1]
    tol = 1e-12 * max(abs(hi), 1.0)
    if not lo - tol <= t <= hi + tol:
        raise ValueError(f"t must lie in the saved range [{lo:g}, {hi:g}], got {t!r}")
    i = int(np.searchsorted(t_saved, t))
    for j in (i - 1, i):
        if 0 <= j < t_saved.size and abs(t_saved[j] - t) <= tol:
            return fields[j].copy()
    i = min(max(i, 1), t_saved.size - 1)
    w = (t - t_saved[i - 1]) / (t_saved[i] - t_saved[i - 1])
    return (1.0 - w) * fields[i - 1] + w * fields[i]


@dataclass(frozen=True)
class Solution:
    """A solve of the memory-flux equation.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        Saved times (step times: requested times snap to the nearest step).
    z : ndarray, shape (n_cells,)
        Cell centres.
    c : ndarray, shape (n_t, n_cells)
        Cell values at the saved times.
    kernel : MemoryKernel
    scheme : str
        Name of the convolution rule used.
    dt : float
        The largest step of the run, ``time_grid.steps.max()``: on a uniform time grid the
        step, ``t_final / n_steps`` (at most the requested dt); on any other the largest
        (the last, for :meth:`TimeGrid.graded`). Every step is in ``time_grid.steps``.
    n_steps : int
    wall_time : float
        Seconds spent stepping.
    grid : Grid
    time_grid : TimeGrid
        All step times.
    tol : float or None
        The sum-of-exponentials tolerance (scheme ``"soe"``), else None.

    ``t``, ``z`` and ``c`` are read-only (writing into them raises ``ValueError``); the
    methods return new, writable arrays, and ``sol.c.copy()`` is one to modify.
    """

    t: np.ndarray
    z: np.ndarray
    c: np.ndarray
    kernel: MemoryKernel
    scheme: str
    dt: float
    n_steps: int
    wall_time: float
    grid: Grid = field(repr=False)
    time_grid: TimeGrid | None = field(default=None, repr=False)
    tol: float | None = None

    def __post_init__(self) -> None:
        _read_only(self, ("t", "z", "c"))

    def __setstate__(self, state) -> None:  # unpickled or deep-copied arrays come back writable
        self.__dict__.update(state)
        _read_only(self, ("t", "z", "c"))

    def mass(self) -> np.ndarray:
        r""":math:`\sum_i c_i\,\Delta z` at each saved time, shape (n_t,)."""
        return _mass(self.c, self.grid.dz)

    def centroid(self) -> np.ndarray:
        r""":math:`\bar z = \sum_i z_i c_i / \sum_i c_i`, shape (n_t,)."""
        return _moments(self.z, self.c, self.grid.dz, self.t)[1]

    def msd(self) -> np.ndarray:
        r"""Mean-squared displacement about the centroid, :math:`\sum_i (z_i-\bar z)^2 c_i/\sum_i c_i`, shape (n_t,).

        Cell values are treated as point masses at the centres, so a field
        uniform in each cell is low by :math:`\Delta z^2/12`. A saved time whose mass is not
        positive gives NaN (zero mass) and a ``RuntimeWarning`` naming the first such time.
        """
        return _moments(self.z, self.c, self.grid.dz, self.t)[2]

    def spreading(self) -> np.ndarray:
        r"""The spreading :math:`\sigma^2(t) - \sigma^2(0)`, shape (n_t,): the growth of the variance
        about the centroid since t = 0, the quantity whose exponent a tracer experiment reports.

        Unlike :meth:`msd` it does not contain the initial band's own variance (ℓ²/3 for a band
        of half-width ℓ), which would flatten a power-law fit at early times. Needs t = 0 among
        the saved times.
        """
        return _spreading(self.t, self.msd())

    def fit_spreading(self, t_min, t_max):
        """The spreading exponent over [``t_min``, ``t_max``]: :func:`memdiff.analysis.fit_spreading`
        with this tumbler's half-length (a window that reaches the walls warns) and initial
        variance (a window that starts within its rounding warns)."""
        return _fit_spreading(self.t, self.msd(), self.grid.L, t_min, t_max)

    def at(self, t) -> np.ndarray:
        """The field at time ``t``: the saved state if ``t`` is a saved time, else linear
        interpolation between the two neighbouring saved states."""
        return _interpolate(self.t, self.c, t)

    def to_xarray(self):
        """An ``xarray.Dataset`` with dims (t, z), units and provenance (see :mod:`memdiff.io`)."""
        from ._netcdf import to_xarray

        return to_xarray(self)

    def save(self, path):
        """Write NetCDF atomically (see :mod:`memdiff.io`); :func:`memdiff.load` reads it back."""
        from ._netcdf import save

        return save(self, path)


@dataclass(frozen=True)
class TwoSpeciesSolution:
    """A solve of the two-species system Eq. (1) (``react_diff``).

    Attributes
    ----------
    t, z, dt, n_steps, wall_time, grid
        As in :class:`Solution`.
    cd, cnd : ndarray, shape (n_t, n_cells)
        Diffusing and non-diffusing species.
    D, k, beta : float
        The model's parameters.

    ``t``, ``z``, ``cd`` and ``cnd`` are read-only, as in :class:`Solution`; ``total`` and the
    methods return new, writable arrays.
    """

    t: np.ndarray
    z: np.ndarray
    cd: np.ndarray
    cnd: np.ndarray
    D: float
    k: float
    beta: float
    dt: float
    n_steps: int
    wall_time: float
    grid: Grid = field(repr=False)

    def __post_init__(self) -> None:
        _read_only(self, ("t", "z", "cd", "cnd"))

    def __setstate__(self, state) -> None:
        self.__dict__.update(state)
        _read_only(self, ("t", "z", "cd", "cnd"))

    @property
    def total(self) -> np.ndarray:
        """``cd + cnd``."""
        return self.cd + self.cnd

    def mass(self) -> np.ndarray:
        """Total mass of both species at each saved time (conserved)."""
        return _mass(self.total, self.grid.dz)

    def msd(self, species: str = "cd") -> np.ndarray:
        """MSD about the centroid of ``'cd'``, ``'cnd'`` or ``'total'``."""
        fields = {"cd": self.cd, "cnd": self.cnd, "total": self.total}
        if species not in fields:
            raise ValueError(f"species must be one of 'cd', 'cnd', 'total', got {species!r}")
        return _moments(self.z, fields[species], self.grid.dz, self.t, species)[2]

    def spreading(self, species: str = "cd") -> np.ndarray:
        r""":math:`\sigma^2(t)-\sigma^2(0)` of ``'cd'``, ``'cnd'`` or ``'total'`` (see :meth:`Solution.spreading`)."""
        return _spreading(self.t, self.msd(species))

    def fit_spreading(self, t_min, t_max, species: str = "cd"):
        """The spreading exponent of one species over [``t_min``, ``t_max``] (see :meth:`Solution.fit_spreading`)."""
        return _fit_spreading(self.t, self.msd(species), self.grid.L, t_min, t_max)

    def at(self, t) -> tuple[np.ndarray, np.ndarray]:
        """``(cd, cnd)`` at time ``t`` (saved state, or linear interpolation)."""
        return _interpolate(self.t, self.cd, t), _interpolate(self.t, self.cnd, t)
