r"""Closed-form MSD and non-Gaussian parameter of the microscopic models, infinite line.

**Two-state grains** (Eq. (1) (``react_diff``) seen grain by grain): mobile (Brownian, diffusivity
D) or frozen, switching mobile→frozen at rate k and frozen→mobile at rate kβ, in
equilibrium partition :math:`p = \beta/(1+\beta)` mobile. Given its time τ spent mobile
up to t, a grain's displacement is :math:`N(0, 2D\tau)`, so
:math:`\mathrm{MSD} = 2D\,E\tau` and :math:`\alpha_2 = E\tau^2/(E\tau)^2 - 1`.
Reversing time, grains seen in state s at t are chains started in s, whose probability
of being mobile after r is :math:`p + c_s e^{-ar}`, :math:`a = k(1+\beta)`, with
:math:`c = q = 1-p` (``"mobile"``: the flowing layer, the field c_d), :math:`c = -p`
(``"frozen"``: the bed, c_nd) and :math:`c = 0` (``"all"``: every tagged grain).
With :math:`x = at`, :math:`E_1 = (1-e^{-x})/x`, :math:`F = (x-1+e^{-x})/x^2`,
:math:`H = (1-(1+x)e^{-x})/x^2`:

.. math::

    E\tau = t\,[(p + c) - c\,xF],\qquad
    E\tau^2 = 2t^2\,[p^2/2 + (q + c)\,pF + cqH].

So all grains spread exactly like Fickian grains, :math:`2D_F t`, while their profile is
non-Gaussian, :math:`\alpha_2 = (2/\beta)F(at)`, from :math:`1/\beta` at t = 0 down as
:math:`2/(\beta a t)`. The mobile grains have the Jeffreys MSD (:func:`msd_jeffreys`) and
:math:`\alpha_2 \to 0` at both ends.

**Fractional diffusion** from a point source: :math:`\alpha_2 = 2\Gamma(1+\alpha)^2/\Gamma(1+2\alpha) - 1`
at all t. The Mittag-Leffler CTRW with waiting-time scale τ and Gaussian jumps has the
same MSD exactly and :math:`\alpha_2` larger by :math:`1/\bar N`,
:math:`\bar N = (t/\tau)^\alpha/\Gamma(1+\alpha)` the mean number of jumps.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

from .. import _validate
from ._closed import E1, FH, rate_times

__all__ = ["SPECIES", "alpha2_ctrw", "alpha2_fractional", "alpha2_two_state", "msd_two_state"]

#: grains seen in this state at the observation time
SPECIES = ("all", "mobile", "frozen")


def _series(x, coefficients):
    """``sum_j c_j x^j`` (j >= 1) by Horner's rule."""
    acc = np.zeros_like(x)
    for c in coefficients[::-1]:
        acc = (acc + c) * x
    return acc


# G = (x - 2 + (2+x) e^{-x})/x^2 = sum_{m>=1} (-1)^{m+1} m x^m/(m+2)!  and
# K = (1 - 2x e^{-x} - e^{-2x})/x^2 = sum_{m>=1} (-1)^{m+2} (2(m+2) - 2^{m+2}) x^m/(m+2)!:
# both O(x) from O(1) terms, so their closed forms cancel for x < 1 (30 terms: error < 1e-20 there).
_G_SERIES = [(-1.0) ** (m + 1) * m / math.factorial(m + 2) for m in range(1, 31)]
_K_SERIES = [(-1.0) ** m * (2.0 * (m + 2) - 2.0 ** (m + 2)) / math.factorial(m + 2) for m in range(1, 31)]


def _G(x):
    """:math:`G = F - H = 2F - E_1 = (x - 2 + (2+x)e^{-x})/x^2`."""
    x = np.asarray(x, dtype=float)
    big = np.where(x >= 1.0, x, 1.0)
    closed = (1.0 - 2.0 / big + (1.0 + 2.0 / big) * np.exp(-big)) / big
    return np.where(x >= 1.0, closed, _series(np.where(x < 1.0, x, 0.0), _G_SERIES))


def _K(x):
    """:math:`K = 2H - E_1^2 = (1 - 2xe^{-x} - e^{-2x})/x^2`."""
    x = np.asarray(x, dtype=float)
    big = np.where(x >= 1.0, x, 1.0)
    with np.errstate(under="ignore"):
        closed = (1.0 / big - 2.0 * np.exp(-big) - np.exp(-2.0 * big) / big) / big
    return np.where(x >= 1.0, closed, _series(np.where(x < 1.0, x, 0.0), _K_SERIES))


def _occupation(t, k, beta, species):
    """``(t, x, E tau / t)`` for grains of ``species``, x = k(1+β)t."""
    k = _validate.positive("k", k)
    beta = _validate.positive("beta", beta)
    if species not in SPECIES:
        raise ValueError(f"species must be one of {', '.join(map(repr, SPECIES))}, got {species!r}")
    t = _validate.nonnegative_times("t", t)
    p = beta / (1.0 + beta)
    q = 1.0 / (1.0 + beta)
    x = rate_times(k * (1.0 + beta), t)
    if species == "all":
        m1 = np.full(x.shape, p)
    elif species == "mobile":
        m1 = p + q * E1(x)
    else:
        m1 = p * _one_minus_E1(x)
    return t, x, m1


def msd_two_state(t, *, D, k, beta, species="all") -> np.ndarray:
    r"""MSD of the two-state grains seen in ``species`` (``"all"``, ``"mobile"``, ``"frozen"``)
    at time t, equilibrium start, infinite line: :math:`2D\,E\tau`.

    ``"all"`` is :math:`2D_F t`; ``"mobile"`` equals :func:`msd_jeffreys`; ``"frozen"`` is
    :math:`2D_F[t - (1-e^{-at})/a]`, quadratic at first (a frozen grain must first have moved).
    """
    D = _validate.positive("D", D)
    t, _, m1 = _occupation(t, k, beta, species)
    with np.errstate(over="ignore"):  # an MSD beyond the double range is inf
        return 2.0 * D * (t * m1)


def alpha2_two_state(t, *, k, beta, species="all") -> np.ndarray:
    r"""Non-Gaussian parameter :math:`E\tau^2/(E\tau)^2 - 1` of the two-state grains in
    ``species`` (independent of D). At t = 0 it is the limit: 1/β for ``"all"``, 0 for
    ``"mobile"``, and +inf for ``"frozen"`` (most frozen grains have not moved yet: an atom at
    the origin plus a thin spread, :math:`\alpha_2 \approx 4/(3k\beta t)`)."""
    t, x, _ = _occupation(t, k, beta, species)
    beta = float(beta)
    # Var tau / t^2 is 2pq F ("all"), 2pq G + q^2 K ("mobile"), 2pq G + p^2 K ("frozen"), with
    # G = F - H and K = 2H - E1^2 free of cancellation; times (1+beta)^2 over (E tau / t)^2:
    if species == "all":
        F, _ = FH(x)
        return 2.0 * F / beta
    G, K = _G(x), _K(x)
    if species == "mobile":
        # (2 beta G + K)/(beta + E1)^2; for x > 1 scaled by x^2 (G, K ~ 1/x, 1/x^2 underflow while
        # the ratio is O(1)): [2u (Gx) + K x^2]/(u + x E1)^2, u = beta x, each factor finite
        small = x <= 1.0
        den = beta + E1(x)
        low = (2.0 * beta * G + K) / den / den
        xl = np.where(small, 1.0, x)
        with np.errstate(over="ignore", divide="ignore"):
            u = beta * xl
            xe = np.minimum(xl, 800.0)  # e^-x = 0 beyond: keeps x e^-x from inf * 0
            Gx = 1.0 - 2.0 / xl + (1.0 + 2.0 / xl) * np.exp(-xe)
            Kx2 = 1.0 - 2.0 * xe * np.exp(-xe) - np.exp(-2.0 * xe)
            E1x = -np.expm1(-xe)
            high = (2.0 * Gx / (1.0 + E1x / u) + Kx2 / (u + E1x)) / (u + E1x)
        return np.where(small, low, high)
    xF = _one_minus_E1(x)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        out = (2.0 * G / beta + K) / xF / xF
    # x = 0 (t = 0, or k(1+beta)t below the double range): the limit +inf
    return np.where(x == 0, np.inf, out)


def _one_minus_E1(x):
    """:math:`1 - E_1 = xF`, accurate for small x, 1 at x = inf."""
    F, _ = FH(x)
    small = np.where(x < 1.0, x, 0.0)
    return np.where(x < 1.0, small * F, 1.0 - E1(x))


#: (k, zeta(k) (2 - 2^k)/k), k = 2 .. 70: the series of alpha2_fractional near alpha = 1 (2e <= 0.5)
_ALPHA2_SERIES = [(k, float(special.zeta(k)) * (2.0 - 2.0**k) / k) for k in range(2, 71)]


def alpha2_fractional(alpha) -> float:
    r""":math:`2\Gamma(1+\alpha)^2/\Gamma(1+2\alpha) - 1` (0 at α = 1, ≈ 0.571 at α = 1/2)."""
    alpha = _validate.in_interval("alpha", alpha, 0.0, 1.0, closed="right")
    if alpha < 0.5:  # alpha2 >= 0.57: no cancellation in the "- 1"
        return 2.0 * math.exp(2.0 * math.lgamma(1.0 + alpha) - math.lgamma(1.0 + 2.0 * alpha)) - 1.0
    if alpha < 0.75:  # alpha2 = expm1(g), g = ln(2 Gamma(1+a)^2/Gamma(1+2a)) >= 0.2
        return math.expm1(2.0 * math.lgamma(1.0 + alpha) - math.lgamma(1.0 + 2.0 * alpha) + math.log(2.0))
    # near alpha = 1 alpha2 -> 0 and lgamma's absolute error (~1e-15 near 2 and 3) would be all
    # of g: with e = 1 - alpha and ln Gamma(1-z) = gamma z + sum zeta(k) z^k/k (|z| < 1),
    # g = log1p(-e) - log1p(-2e) + sum_{k>=2} zeta(k) (2 - 2^k) e^k/k  (the gamma terms cancel)
    e = 1.0 - alpha
    g = math.log1p(-e) - math.log1p(-2.0 * e) + sum(c * e**k for k, c in _ALPHA2_SERIES)
    return math.expm1(g)


def alpha2_ctrw(t, *, alpha, tau) -> np.ndarray:
    r""":math:`\alpha_2` of the Mittag-Leffler CTRW with Gaussian jumps:
    :func:`alpha2_fractional` + :math:`\Gamma(1+\alpha)(\tau/t)^\alpha` (t > 0)."""
    tau = _validate.positive("tau", tau)
    t = _validate.nonnegative_times("t", t)
    a2 = alpha2_fractional(alpha)
    # (tau/t)^alpha through logs: tau/t itself overflows for tau = 1e10, t = 1e-300 at alpha < 1;
    # inf at t = 0 (and where the value itself is beyond the double range)
    with np.errstate(divide="ignore", over="ignore"):
        return a2 + math.gamma(1.0 + alpha) * np.exp(alpha * (math.log(tau) - np.log(t)))
