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
    cov : ndarray, shape (2 n_t, 2 n_t), or None
        Joint covariance of the observables ``(msd[0], ..., msd[n_t-1], alpha2[0], ...,
        alpha2[n_t-1])`` (MSD block first, then α₂, times in order within each; its
        upper-left block is ``msd_cov``); computed when ``covariance=True``. What
        :func:`memdiff.fit.fit_moments` fits with.
    displacements : ndarray, shape (n_t, n_particles), or None
        The displacements the moments were computed from (read-only copy, NaN where a grain
        was not seen), kept when ``covariance=True``: :func:`memdiff.fit.fit_moments`
        resamples them (a bootstrap over grains) when they are too few for ``cov``.
    """

    n: np.ndarray
    msd: np.ndarray
    fourth: np.ndarray
    alpha2: np.ndarray
    msd_stderr: np.ndarray
    alpha2_stderr: np.ndarray
    msd_cov: np.ndarray | None = None
    cov: np.ndarray | None = None
    displacements: np.ndarray | None = None

    @property
    def n_grains(self) -> int:
        """The fewest grains counted at any time: what the covariance was estimated from."""
        return int(np.min(self.n))


def _alpha2_and_variance(n, m2, m4, v22, v44, v24):
    """α₂ from the means of d² and d⁴, the delta-method variance of its estimate from n grains (given the
    per-grain variances and covariance of d² and d⁴), and the two partial derivatives."""
    with np.errstate(invalid="ignore", divide="ignore"):
        alpha2 = m4 / (3.0 * m2**2) - 1.0
        g4 = 1.0 / (3.0 * m2**2)
        g2 = -2.0 * m4 / (3.0 * m2**3)
        a2_var = (g2 * g2 * v22 + 2.0 * g2 * g4 * v24 + g4 * g4 * v44) / n
    return alpha2, a2_var, g2, g4


def resampled_moments(d, counts):
    r"""MSD and α₂ with their standard errors for many resamples of the grains at once.

    ``d`` (n_t, n) are displacements (NaN: not seen), ``counts`` (B, n) how often each grain is
    drawn in each resample (multinomial). Returns ``(msd, msd_stderr, alpha2, alpha2_stderr)``, each
    (B, n_t), as :func:`displacement_moments` gives them for ``d[:, idx]`` -- from the power sums
    :math:`\sum c\,d^{2k}`, k = 0..4, one matrix product for all resamples (the variance of d² is
    comparable to its squared mean, so the sums lose no accuracy that matters here). A time with
    fewer than 2 grains drawn gives NaN."""
    seen = ~np.isnan(d)
    d2 = np.where(seen, d * d, 0.0)
    powers = np.concatenate([seen.astype(float), d2, d2**2, d2**3, d2**4], axis=0).T  # (n, 5 n_t)
    sums = np.asarray(counts, dtype=float) @ powers
    n_t = d.shape[0]
    n, s2, s4, s6, s8 = (sums[:, i * n_t:(i + 1) * n_t] for i in range(5))
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.where(n >= 2, n, np.nan)
        m2, m4 = s2 / n, s4 / n
        v22 = (s4 - n * m2 * m2) / (n - 1)
        v44 = (s8 - n * m4 * m4) / (n - 1)
        v24 = (s6 - n * m2 * m4) / (n - 1)
        alpha2, a2_var, _, _ = _alpha2_and_variance(n, m2, m4, v22, v44, v24)
        return m2, np.sqrt(np.maximum(v22, 0.0) / n), alpha2, np.sqrt(np.maximum(a2_var, 0.0))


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
        over the grains seen at both times, and the joint covariance of MSD and α₂ across
        times (``cov``): with :math:`v = (d^2(t_1), \dots, d^4(t_1), \dots)` per grain, the
        sample covariance of the means of v, carried to :math:`\alpha_2` by the delta method
        (:math:`\partial\alpha_2/\partial\overline{d^2} = -2\overline{d^4}/(3\overline{d^2}^3)`,
        :math:`\partial\alpha_2/\partial\overline{d^4} = 1/(3\overline{d^2}^2)`).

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
    alpha2, a2_var, g2, g4 = _alpha2_and_variance(n, m2, m4, v22, v44, v24)
    msd_cov = joint = kept = None
    if covariance:
        if x.ndim == 1:
            msd_cov = np.atleast_2d(v22 / n)
            c22, c24, c44 = msd_cov, np.atleast_2d(v24 / n), np.atleast_2d(v44 / n)
        else:
            both = seen.astype(float) @ seen.T.astype(float)
            scale = both / np.maximum(both - 1.0, 1.0) / np.outer(n, n)
            c22 = (dev2 @ dev2.T) * scale
            c24 = (dev2 @ dev4.T) * scale
            c44 = (dev4 @ dev4.T) * scale
            msd_cov = c22
        G2, G4 = np.atleast_1d(g2), np.atleast_1d(g4)
        with np.errstate(invalid="ignore"):
            cross = c22 * G2[None, :] + c24 * G4[None, :]  # Cov(MSD_i, alpha2_j)
            a2a2 = (G2[:, None] * G2[None, :] * c22 + G2[:, None] * G4[None, :] * c24
                    + G4[:, None] * G2[None, :] * c24.T + G4[:, None] * G4[None, :] * c44)
        joint = np.block([[c22, cross], [cross.T, a2a2]])
        kept = np.array(x - x0, dtype=float, copy=True).reshape(-1, x.shape[-1])
        for a in (msd_cov, joint, kept):
            a.setflags(write=False)
    return DisplacementMoments(
        n=n, msd=m2, fourth=m4, alpha2=alpha2, msd_stderr=np.sqrt(v22 / n),
        alpha2_stderr=np.sqrt(np.maximum(a2_var, 0.0)), msd_cov=msd_cov, cov=joint, displacements=kept,
    )
