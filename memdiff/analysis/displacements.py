r"""Moments of tracked-grain displacements, with their sampling errors.

For displacements :math:`d_j = x_j(t) - x_{0,j}` of n grains (the tracking convention:
each grain's displacement from its own start, not the spread about the centroid),

.. math::

    \mathrm{MSD} = \overline{d^2},\qquad m_4 = \overline{d^4},\qquad
    \alpha_2 = \frac{m_4}{3\,\mathrm{MSD}^2} - 1 .

Standard errors are the sample standard error of the mean of :math:`d^2`, and for
:math:`\alpha_2` the delta method on the pair of means :math:`(\overline{d^2}, \overline{d^4})`,
both from the sample itself, so they shrink like :math:`n^{-1/2}`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate

__all__ = ["DisplacementMoments", "displacement_moments"]


@dataclass(frozen=True)
class DisplacementMoments:
    r"""Per time row of a particle sample.

    Attributes
    ----------
    n : ndarray of int
        Grains counted at each time (the non-NaN entries).
    msd, fourth, alpha2 : ndarray
        :math:`\overline{d^2}`, :math:`\overline{d^4}` and :math:`\alpha_2`.
    msd_stderr, alpha2_stderr : ndarray
        Their standard errors from the sample.
    msd_cov : ndarray, shape (n_t, n_t), or None
        Covariance of the MSD estimates across times (the same grains are seen at every
        time, so the errors are correlated); computed when ``covariance=True``. It is
        what :func:`memdiff.fit.fit_msd` needs as ``sigma`` for a generalised
        least-squares fit.
    """

    n: np.ndarray
    msd: np.ndarray
    fourth: np.ndarray
    alpha2: np.ndarray
    msd_stderr: np.ndarray
    alpha2_stderr: np.ndarray
    msd_cov: np.ndarray | None = None


def displacement_moments(x, x0=0.0, *, covariance=False) -> DisplacementMoments:
    r"""MSD, fourth moment and non-Gaussian parameter of displacements ``x - x0``.

    Parameters
    ----------
    x : array_like, shape (n_particles,) or (n_t, n_particles)
        Positions; NaN marks a grain not seen at that time (e.g. buried), which is left
        out of that time's averages.
    x0 : float or array_like, shape (n_particles,)
        Starting positions.
    covariance : bool
        Also return the covariance matrix of the MSD estimates across times (``msd_cov``),
        over the grains seen at both times.

    Returns
    -------
    DisplacementMoments
        Arrays of shape (n_t,) (or scalars' shape () for 1-D ``x``).
    """
    x = np.asarray(x, dtype=float)
    if x.ndim not in (1, 2) or x.shape[-1] == 0:
        raise ValueError(f"x must have shape (n_particles,) or (n_t, n_particles) with n_particles >= 1, got {x.shape}")
    if np.any(np.isinf(x)):
        raise ValueError("x must not contain inf (NaN marks a grain not seen)")
    x0 = _validate.real_array("x0", x0, ndim=(0, 1))
    if x0.ndim == 1 and x0.shape[0] != x.shape[-1]:
        raise ValueError(f"x0 must be a scalar or have n_particles = {x.shape[-1]} values, got shape {x0.shape}")
    d2 = (x - x0) ** 2
    seen = ~np.isnan(d2)
    n = seen.sum(axis=-1)
    if np.any(n < 2):
        raise ValueError("every time needs at least 2 grains seen (non-NaN) to estimate moments and errors")
    d2z = np.where(seen, d2, 0.0)
    m2 = d2z.sum(axis=-1) / n
    m4 = (d2z * d2z).sum(axis=-1) / n
    dev2 = np.where(seen, d2 - m2[..., None], 0.0)
    dev4 = np.where(seen, d2 * d2 - m4[..., None], 0.0)
    v22 = (dev2 * dev2).sum(axis=-1) / (n - 1)
    v44 = (dev4 * dev4).sum(axis=-1) / (n - 1)
    v24 = (dev2 * dev4).sum(axis=-1) / (n - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        alpha2 = m4 / (3.0 * m2**2) - 1.0
        g4 = 1.0 / (3.0 * m2**2)
        g2 = -2.0 * m4 / (3.0 * m2**3)
        a2_var = (g2 * g2 * v22 + 2.0 * g2 * g4 * v24 + g4 * g4 * v44) / n
    cov = None
    if covariance:
        if x.ndim == 1:
            cov = np.atleast_2d(v22 / n)
        else:
            both = seen.astype(float) @ seen.T.astype(float)
            cov = (dev2 @ dev2.T) / np.maximum(both - 1.0, 1.0) * both / np.outer(n, n)
    return DisplacementMoments(
        n=n, msd=m2, fourth=m4, alpha2=alpha2, msd_stderr=np.sqrt(v22 / n),
        alpha2_stderr=np.sqrt(np.maximum(a2_var, 0.0)), msd_cov=cov,
    )
