r"""What exponent a power-law fit reports for a kernel's exact spreading over a window.

On the infinite line the spreading of a point source is :func:`~memdiff.analysis.msd_kernel`.
In the tumbler [−L, L] with no-flux walls, the point source at the centre is a cosine series:
mode n (wavenumber :math:`q_n = n\pi/L`) has amplitude :math:`a_n(t)` with
:math:`\dot a_n = -q_n^2 \int_0^t K(t-s)\,a_n(s)\,ds`, :math:`a_n(0) = 1`, and

.. math::

    \sigma^2(t) = \frac{L^2}{3} + \sum_{n\ge1} \frac{4L^2(-1)^n}{(n\pi)^2}\,a_n(t),

which is 0 at t = 0 (:math:`\sum (-1)^n/n^2 = -\pi^2/12`) and L²/3 as t → ∞. While the spreading
is below 10⁻³ L² the walls change it by less than 10⁻¹² relative and the series would lose digits
to cancellation, so there the infinite-line :func:`msd_kernel` is used. The amplitudes are
exact: :math:`E_\alpha(-D_\alpha q_n^2 t^\alpha)` for a Riemann–Liouville kernel, and the
(M+1)-dimensional linear system of the local part and M exponential memories otherwise
(:math:`\dot a = -q^2(D_\text{loc} a + \sum_i w_i h_i)`, :math:`\dot h_i = a - a_i h_i`),
solved by its eigen-decomposition.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate
from .scaling import PowerLawFit, fit_spreading, msd_kernel

__all__ = ["apparent_exponent", "spreading_tumbler"]

#: the series is summed until its terms fall below this fraction of L²
_SERIES_TOL = 1e-13
#: below this fraction of L² the infinite-line spreading is used: the series would lose digits to
#: cancellation against L²/3 (relative error ~ eps L²/σ²), and the walls' effect there is below
#: 1e-12 relative (measured against the series for Fickian, Jeffreys and power laws with alpha
#: down to 0.02, whose fat tails feel the walls first: 3e-10 at 3e-3 L², 2e-12 at 1e-3 L²)
_FAR_WALLS = 1e-3


def _n_modes(kernel, t_min: float, L: float) -> int:
    """Enough modes that the neglected terms are below ``_SERIES_TOL``·L² at ``t_min``.

    Fickian-like decay e^{−D q² t} needs q² D t ≳ 40; the amplitudes of a kernel with memory
    decay only like 1/q² (a frozen fraction for Jeffreys, the Mittag-Leffler tail for a power
    law), so the terms fall like 1/n⁴, whose tail Σ_{n>N} n⁻⁴ < 1/(3N³) sets a floor.
    """
    rl = kernel.riemann_liouville
    d = rl.D_alpha * t_min**rl.alpha if rl is not None else kernel.local_diffusivity * t_min
    n_heat = L / math.pi * math.sqrt(40.0 / d) if d > 0 else math.inf
    n_tail = (4.0 / (3.0 * math.pi**2 * _SERIES_TOL)) ** (1 / 3)
    return int(min(max(n_heat, n_tail, 64), 200_000))


def _amplitudes(kernel, t: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """a_n(t), shape (t.size, q2.size)."""
    rl = kernel.riemann_liouville
    if rl is not None:
        from ..exact import mittag_leffler

        return mittag_leffler(-rl.D_alpha * np.multiply.outer(t**rl.alpha, q2), rl.alpha)
    es = kernel.exponential_sum()
    if es is None:
        raise ValueError(f"kernel: the tumbler's exact spreading needs an exponential-sum or Riemann-Liouville kernel "
                         f"(one whose modes are exact); {kernel!r} is neither, use L=None (infinite line)")
    D, w, a = kernel.local_diffusivity, es.weights, es.rates
    m = w.size
    A = np.zeros((q2.size, m + 1, m + 1))
    A[:, 0, 0] = -q2 * D
    A[:, 0, 1:] = -np.multiply.outer(q2, w)
    A[:, 1:, 0] = 1.0
    A[:, np.arange(1, m + 1), np.arange(1, m + 1)] = -a
    lam, V = np.linalg.eig(A)
    # a_n(t) = e_0^T V e^{Λt} V^{-1} e_0
    coef = V[:, 0, :] * np.linalg.solve(V, np.eye(m + 1)[None, :, :1].repeat(q2.size, 0))[:, :, 0]
    out = np.einsum("nk,tnk->tn", coef, np.exp(np.multiply.outer(t, lam)))
    return out.real


def spreading_tumbler(kernel, t, *, L) -> np.ndarray:
    r"""Exact spreading :math:`\sigma^2(t)` of a point source at the centre of the tumbler [−L, L].

    Parameters
    ----------
    kernel : MemoryKernel
        With an exponential sum (Fickian, Jeffreys, …) or a Riemann–Liouville form (PowerLaw).
    t : array_like
        Times ≥ 0, in the kernel's units.
    L : float
        Half-length, in the kernel's units of length.

    Returns
    -------
    ndarray, shape of ``t``
        Rises as :func:`msd_kernel` while the walls are far, and saturates at L²/3.
    """
    from ..kernels import MemoryKernel

    if not isinstance(kernel, MemoryKernel):
        raise TypeError(f"kernel must be a MemoryKernel, got {kernel!r}")
    L = _validate.positive("L", L)
    t = _validate.nonnegative_times("t", t)
    flat = np.atleast_1d(t).ravel()
    out = msd_kernel(kernel, flat)
    pos = out > _FAR_WALLS * L**2
    if np.any(pos):
        n = np.arange(1, _n_modes(kernel, float(flat[pos].min()), L) + 1, dtype=float)
        weights = 4.0 * L**2 * np.where(n % 2 == 0, 1.0, -1.0) / (n * math.pi) ** 2
        series = _amplitudes(kernel, flat[pos], (n * math.pi / L) ** 2) @ weights
        out[pos] = np.maximum(L**2 / 3.0 + series, 0.0)
    return out.reshape(t.shape)


def apparent_exponent(kernel, t1, t2, *, L=None, n_points=50) -> PowerLawFit:
    r"""The exponent (and its standard error) that a power-law fit reports for a kernel's exact
    spreading over the window [``t1``, ``t2``].

    The exact spreading of a point source — :func:`msd_kernel` on the infinite line, or
    :func:`spreading_tumbler` in the tumbler [−L, L] when ``L`` is given — is sampled at
    ``n_points`` log-spaced times and fitted in log-log by least squares with the weighting that
    :func:`fit_spreading` uses by default (every decade counts equally), so the two agree
    whatever the sampling of the measured curve. Units are the kernel's: for a drum in SI units use
    ``TumblerParameters.jeffreys()`` (D, k, β in m²/s and 1/s), t in seconds and ``L=p.L`` in metres.

    Returns
    -------
    PowerLawFit
        ``quantity == "spreading"``; it unpacks as ``exponent, stderr``. The stderr measures how
        far the exact curve is from a power law over the window (it is 0 for an exact power law).

    Examples
    --------
    >>> from memdiff import kernels
    >>> round(apparent_exponent(kernels.PowerLaw(D_alpha=1.0, alpha=0.5), 0.01, 1.0).exponent, 12)
    0.5
    """
    t1 = _validate.positive("t1", t1)
    t2 = _validate.positive("t2", t2)
    if not t1 < t2:
        raise ValueError(f"t1 must be < t2 = {t2:g}, got {t1!r}")
    n_points = _validate.positive_int("n_points", n_points, minimum=3)
    t = np.geomspace(t1, t2, n_points)
    s = msd_kernel(kernel, t) if L is None else spreading_tumbler(kernel, t, L=L)
    if np.any(s <= 0):
        raise ValueError(f"the kernel's spreading is not positive on [{t1:g}, {t2:g}]; no power law can be fitted")
    # every sample lies in [t1, t2] (geomspace hits both ends exactly): the fit of fit_spreading, no warning asked for
    return fit_spreading(t, s, t_min=t1, t_max=t2)
