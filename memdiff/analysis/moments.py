"""Moments of concentration profiles: mass, mean, variance (MSD about the centroid)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate

__all__ = ["Moments", "moments", "msd"]


@dataclass(frozen=True)
class Moments:
    """Per time row: ``mass`` = Σ c Δz, ``mean`` = Σ z c / Σ c, ``variance`` = Σ (z - mean)² c / Σ c."""

    mass: np.ndarray
    mean: np.ndarray
    variance: np.ndarray


def _cells(z, c, dz):
    z = _validate.real_array("z", z, ndim=(1,))
    c = _validate.real_array("c", c, ndim=(1, 2))
    if c.shape[-1] != z.size:
        raise ValueError(f"c must have z.size = {z.size} values per row, got shape {c.shape}")
    if dz is None:
        if z.size < 2:
            raise ValueError("dz is needed when z has a single point")
        step = np.diff(z)
        if not np.allclose(step, step[0], rtol=1e-9, atol=0):
            raise ValueError("z must be uniformly spaced (cell centres); pass dz for other weights")
        dz = float(step[0])
    return z, c, _validate.positive("dz", dz)


def moments(z, c, dz=None) -> Moments:
    r"""Mass, mean and variance of cell values ``c`` (shape (n_z,) or (n_t, n_z)) at centres ``z``.

    Cell values are point masses at the centres (:math:`\sum_i c_i\,\Delta z`), the same
    convention as the finite-volume solver; ``dz`` defaults to the spacing of ``z``.
    """
    z, c, dz = _cells(z, c, dz)
    mass = c.sum(axis=-1) * dz
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (c * z).sum(axis=-1) * dz / mass
        var = (c * (z - mean[..., None]) ** 2).sum(axis=-1) * dz / mass
    return Moments(mass=mass, mean=mean, variance=var)


def msd(z, c, dz=None) -> np.ndarray:
    """Mean-squared displacement about the centroid: the variance of :func:`moments`."""
    return moments(z, c, dz).variance
