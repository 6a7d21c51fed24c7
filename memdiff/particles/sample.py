"""The result of every sampler of :mod:`memdiff.particles`: :class:`ParticleSample`, the grains'
positions (and states) at the output times, with their moments and histograms."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..grid import Grid

SPECIES = ("all", "mobile", "frozen")


@dataclass(frozen=True, eq=False)
class ParticleSample:
    r"""Positions of tagged grains at the output times.

    Attributes
    ----------
    model : str
        ``"two_state"``, ``"renewal"``, ``"ctrw"``, ``"fbm"`` or ``"sbm"``.
    t : ndarray, shape (n_t,)
        Output times (non-decreasing, >= 0).
    x : ndarray, shape (n_t, n_particles)
        Positions in [-L, L] (unfolded positions on the line when L is infinite).
    x0 : ndarray, shape (n_particles,)
        Positions at t = 0.
    mobile : ndarray of bool, shape (n_t, n_particles), or None
        State at each output time (``two_state``, ``renewal``; False is frozen, in the bed); None for
        ``ctrw``, ``fbm`` and ``sbm``.
    L : float
        Half-length of the tumbler; ``math.inf`` for the free line.
    params : Mapping
        The model parameters, read-only (``D, k, beta``; ``D, k, bed, flowing, start``;
        ``alpha, D_alpha, tau, jump_std``; or ``alpha, K`` for ``fbm`` and ``sbm``).
    seed : int, numpy.random.Generator or None
        The ``seed`` passed in.

    All arrays are read-only.
    """

    model: str
    t: np.ndarray
    x: np.ndarray
    x0: np.ndarray
    mobile: np.ndarray | None
    L: float
    params: Mapping
    seed: int | np.random.Generator | None = None

    @property
    def n_particles(self) -> int:
        """Number of grains."""
        return self.x.shape[1]

    def displacement(self) -> np.ndarray:
        """``x - x0``, shape (n_t, n_particles) (folded positions: bounded by 2L)."""
        return self.x - self.x0

    def _mask(self, species: str) -> np.ndarray | None:
        if species not in SPECIES:
            raise ValueError(f"species must be one of {', '.join(map(repr, SPECIES))}, got {species!r}")
        if species == "all":
            return None
        if self.mobile is None:
            raise ValueError(f"species={species!r} needs a two-state sample; model {self.model!r} has only 'all'")
        return self.mobile if species == "mobile" else ~self.mobile

    def msd(self, species: str = "all") -> np.ndarray:
        r"""Mean squared displacement per output time, shape (n_t,):

        .. math::

            \mathrm{MSD}(t_j) = \frac{1}{|S_j|}\sum_{p\in S_j}(x_p(t_j) - x_p(0))^2,

        :math:`S_j` all grains, or those mobile (``"mobile"``) or frozen (``"frozen"``)
        at :math:`t_j` (two-state samples). NaN where :math:`S_j` is empty.
        """
        mask = self._mask(species)
        d2 = self.displacement() ** 2
        if mask is None:
            return d2.mean(axis=1)
        count = mask.sum(axis=1)
        total = np.where(mask, d2, 0.0).sum(axis=1)
        out = np.full(self.t.shape, np.nan)
        np.divide(total, count, out=out, where=count > 0)
        return out

    def moments(self, species: str = "all", *, covariance: bool = False):
        """MSD, fourth moment, non-Gaussian parameter and their standard errors per output time,
        over the grains of ``species`` at each time
        (:func:`memdiff.analysis.displacement_moments`; ``covariance=True`` adds the MSD
        covariance across times that :func:`memdiff.fit.fit_msd` takes as ``sigma``)."""
        from ..analysis import displacement_moments

        mask = self._mask(species)
        d = self.displacement()
        if mask is not None:
            d = np.where(mask, d, np.nan)
        return displacement_moments(d, covariance=covariance)

    def histogram(self, grid: Grid, species: str = "all") -> np.ndarray:
        r"""Cell values of the grain density, shape (n_t, grid.n_cells):

        .. math::

            c_{j,i} = \frac{\#\{p \in S_j : x_p(t_j) \in \text{cell } i\}}{n\,\Delta z},

        n = ``n_particles``, so :math:`\sum_i c_{j,i}\Delta z` is the fraction of all grains
        in species :math:`S_j` (1 for ``"all"``) -- the same normalisation as c_d and c_nd
        of :func:`memdiff.exact.two_species_pulse`. ``grid.L`` must equal ``L`` (finite).
        """
        if not isinstance(grid, Grid):
            raise TypeError(f"grid must be a memdiff.Grid, got {grid!r}")
        if not math.isfinite(self.L) or grid.L != self.L:
            raise ValueError(f"grid must span the sample's [-L, L] with L = {self.L!r}, got grid.L = {grid.L!r}")
        mask = self._mask(species)
        n_cells = grid.n_cells
        out = np.empty((self.t.size, n_cells))
        scale = 1.0 / (self.n_particles * grid.dz)
        for j in range(self.t.size):
            row = self.x[j] if mask is None else self.x[j][mask[j]]
            # a grain exactly on the right wall belongs to the last cell
            idx = np.minimum(((row + self.L) / grid.dz).astype(np.int64), n_cells - 1)
            out[j] = np.bincount(idx, minlength=n_cells) * scale
        return out
