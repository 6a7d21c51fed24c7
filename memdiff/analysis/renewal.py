r"""MSD and non-Gaussian parameter of renewal (mobile-immobile) grains, infinite line.

Grains alternate between the flowing layer (diffusivity D, left at rate k) and the bed, where
they stay a time with survival :math:`\Phi_b` (:mod:`memdiff.residence`). Started at the origin
with a fraction :math:`m_0` mobile and :math:`b_0 = 1 - m_0` in the bed (with residual bed times
of density :math:`\psi^0_b`), the Fourier transform in space of the mobile density is
(``DESIGN.md`` §6)

.. math:: \hat m(q, s) = \frac{N(s)}{A(s) + q^2 D},\qquad A = s(1 + k\hat\Phi_b),\quad
          N = m_0 + b_0\hat\psi^0_b,

and the bed holds :math:`\hat b = k\hat\Phi_b\,\hat m + b_0\hat\Phi^0_b` (grains that entered
it and stay, plus those there from the start that have not left; the latter have not moved).
Expanding in :math:`q^2`, the even moments of the mobile grains are
:math:`\widehat{\langle x^{2n}\rangle} = (2n)!\,N D^n/A^{n+1}`, those of the bed grains
:math:`k\hat\Phi_b` times them (plus the resting mass). Each moment is inverted numerically
(:func:`memdiff.exact.invert_laplace`), and

.. math:: \mathrm{MSD} = \frac{\langle x^2\rangle}{\langle 1\rangle},\qquad
          \alpha_2 = \frac{\langle x^4\rangle\langle 1\rangle}{3\langle x^2\rangle^2} - 1 .

Starts: ``"equilibrium"`` (:math:`m_0 = 1/(1 + k\bar\tau_b)`, residual bed times from the
forward-recurrence law :math:`\Phi_b/\bar\tau_b`; needs a finite mean) and ``"mobile"`` (every
grain just entered the layer). At equilibrium the mobile grains obey the memory-flux equation
with :math:`\hat K = D/(1 + k\hat\Phi_b)` (MSD: the inverse of :math:`2\hat K/s^2`) and all
grains spread as :math:`2D_F t` exactly; from a mobile start it is all grains that obey it.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate

__all__ = ["msd_renewal", "alpha2_renewal", "renewal_moments"]

OBSERVERS = ("mobile", "bed", "all")
STARTS = ("equilibrium", "mobile")


def _law(bed):
    from ..residence import ResidenceLaw

    if not isinstance(bed, ResidenceLaw):
        raise TypeError(f"bed must be a memdiff.residence.ResidenceLaw, got {bed!r}")
    return bed


def _choice(name, value, allowed):
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}")
    return value


def renewal_moments(t, *, D, k, bed, observer="mobile", start="equilibrium"):
    r"""``(mass, second, fourth)``: :math:`\langle 1\rangle, \langle x^2\rangle, \langle x^4\rangle` of the
    ``observer``'s grains at times ``t`` (> 0), for unit total mass started at the origin.

    ``observer`` is ``"mobile"`` (the flowing layer), ``"bed"`` or ``"all"``, or a tuple of them
    (then each of the three arrays has a last axis, one column per observer: one inversion for
    all); ``start`` is ``"equilibrium"`` or ``"mobile"`` (see the module docstring)."""
    from ..exact import invert_laplace

    D = _validate.positive("D", D)
    k = _validate.positive("k", k)
    bed = _law(bed)
    observers = (observer,) if isinstance(observer, str) else tuple(observer)
    for o in observers:
        _choice("observer", o, OBSERVERS)
    _choice("start", start, STARTS)
    t = _validate.nonnegative_times("t", t)
    if np.any(t == 0):
        raise ValueError("t must be > 0 (at t = 0 every moment but the mass is 0)")
    mean = bed.mean
    if start == "equilibrium":
        if math.isinf(mean):
            raise ValueError(f"{bed!r} has an infinite mean: no equilibrium exists (the grains age); use start='mobile'")
        m0 = 1.0 / (1.0 + k * mean)
    else:
        m0 = 1.0
    b0 = 1.0 - m0

    def transforms(s):
        phi = bed.laplace_survival(s)  # the one costly evaluation (a tumbler's law is a quadrature per point)
        kphi = k * phi
        A = s * (1.0 + kphi)
        if b0 > 0.0:
            psi0 = phi / mean  # the forward-recurrence density's transform
            N = m0 + b0 * psi0
            rest = b0 * (1.0 - psi0) / s  # the initial bed grains still resting: they have not moved
        else:
            N = m0 + 0.0 * s
            rest = 0.0 * s
        cols = []
        for o in observers:
            weight = {"mobile": 1.0, "bed": kphi, "all": 1.0 + kphi}[o]
            cols += [weight * N / A + (0.0 if o == "mobile" else rest), 2.0 * weight * N * D / A**2,
                     24.0 * weight * N * D**2 / A**3]
        return np.stack(cols, axis=-1)

    out = invert_laplace(transforms, t, delayed=not bed.contour_safe)
    out = out.reshape(out.shape[:-1] + (len(observers), 3))
    if isinstance(observer, str):
        out = out[..., 0, :]
    return out[..., 0], out[..., 1], out[..., 2]


def msd_renewal(t, *, D, k, bed, observer="mobile", start="equilibrium") -> np.ndarray:
    """Mean-squared displacement of the ``observer``'s grains (see :func:`renewal_moments`).

    At equilibrium ``observer="all"`` is :math:`2D_F t`, :math:`D_F = D/(1 + k\\bar\\tau_b)`, for
    every finite-mean law; only the mobile (or bed) grains reveal the memory."""
    mass, second, _ = renewal_moments(t, D=D, k=k, bed=bed, observer=observer, start=start)
    return second / mass


def alpha2_renewal(t, *, D, k, bed, observer="mobile", start="equilibrium") -> np.ndarray:
    r"""Non-Gaussian parameter :math:`\alpha_2 = \langle x^4\rangle/(3\langle x^2\rangle^2) - 1` of the
    ``observer``'s grains (see :func:`renewal_moments`); independent of D."""
    mass, second, fourth = renewal_moments(t, D=D, k=k, bed=bed, observer=observer, start=start)
    return fourth * mass / (3.0 * second**2) - 1.0
