"""Moments of concentration profiles: mass, mean, variance (MSD about the centroid),
fourth central moment and the non-Gaussian parameter."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .. import _validate
from .._stack import caller_stacklevel

__all__ = ["Moments", "moments", "msd", "non_gaussian"]


@dataclass(frozen=True)
class Moments:
    r"""Per time row: ``mass`` = Σ c Δz, ``mean`` = Σ z c / Σ c, ``variance`` = Σ (z - mean)² c / Σ c,
    ``fourth`` = Σ (z - mean)⁴ c / Σ c.

    :attr:`alpha2` is the non-Gaussian parameter
    :math:`\alpha_2 = \mu_4/(3\mu_2^2) - 1`: zero for a Gaussian, −0.4 for a uniform band,
    −1 + 1/3 for two symmetric points.
    """

    mass: np.ndarray
    mean: np.ndarray
    variance: np.ndarray
    fourth: np.ndarray

    @property
    def alpha2(self) -> np.ndarray:
        """Non-Gaussian parameter ``fourth / (3 variance²) - 1``."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.fourth / (3.0 * self.variance**2) - 1.0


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


def _warn_without_mass(name: str, mass: np.ndarray, t) -> None:
    """A RuntimeWarning for rows whose mass is not positive: their moments divide by it."""
    bad = ~(np.atleast_1d(mass) > 0)
    if t is not None:
        t = _validate.real_array("t", t, ndim=(0, 1)).ravel()
        if t.size != bad.size:
            raise ValueError(f"t must have one time per row of {name}, {bad.size}, got {t.size}")
    if not bad.any():
        return
    i = int(np.argmax(bad))
    if np.ndim(mass) == 0:
        what, whose = f"{name} has no positive mass (mass {float(mass):.6g})", "its"
    else:
        what, whose = (f"{name}: {int(bad.sum())} of {bad.size} rows have no positive mass (first: row {i}"
                       f"{'' if t is None else f' at t = {float(t[i]):.6g}'}, mass {float(mass[i]):.6g})"), "their"
    warnings.warn(f"{what}; {whose} moments are NaN (zero mass) or not those of a distribution (negative mass): "
                  "the mean, variance and fourth moment divide by the mass", RuntimeWarning, stacklevel=caller_stacklevel())


def moments(z, c, dz=None, *, t=None, name: str = "c") -> Moments:
    r"""Mass, mean, variance and fourth central moment of cell values ``c`` (shape (n_z,) or (n_t, n_z)) at centres ``z``.

    Cell values are point masses at the centres (:math:`\sum_i c_i\,\Delta z`), the same
    convention as the finite-volume solver; ``dz`` defaults to the spacing of ``z``.

    A row whose mass is zero or negative gives a ``RuntimeWarning`` (its mean, variance and
    fourth moment are NaN at zero mass, and no distribution's at a negative one), naming the
    rows by ``name`` and, when ``t`` (one time per row) is given, the first one's time.
    """
    z, c, dz = _cells(z, c, dz)
    mass = c.sum(axis=-1) * dz
    _warn_without_mass(name, mass, t)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (c * z).sum(axis=-1) * dz / mass
        d2 = (z - mean[..., None]) ** 2
        var = (c * d2).sum(axis=-1) * dz / mass
        fourth = (c * d2 * d2).sum(axis=-1) * dz / mass
    return Moments(mass=mass, mean=mean, variance=var, fourth=fourth)


def msd(z, c, dz=None, *, t=None) -> np.ndarray:
    """Mean-squared displacement about the centroid: the variance of :func:`moments` (which warns
    for a row without positive mass)."""
    return moments(z, c, dz, t=t).variance


def non_gaussian(z, c, dz=None, *, t=None) -> np.ndarray:
    r"""Non-Gaussian parameter :math:`\alpha_2 = \mu_4/(3\mu_2^2) - 1` of each profile (central moments;
    :func:`moments` warns for a row without positive mass)."""
    return moments(z, c, dz, t=t).alpha2
