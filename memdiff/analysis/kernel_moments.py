r"""The fourth moment and the non-Gaussian parameter of any memory kernel's field, and the
moments a tracking experiment sees for each observer.

From a point source on the infinite line, :math:`\partial_t c = \partial_z\int_0^t K(t-s)\,\partial_z c(s)\,ds`
has :math:`\hat c(q, s) = 1/(s + q^2\hat K(s))`; expanding in :math:`q^2`,
:math:`\widehat{\langle x^{2n}\rangle} = (2n)!\,\hat K^n/s^{n+1}`, so

.. math::

    \widehat{\langle x^2\rangle} = \frac{2\hat K}{s^2},\qquad
    \widehat{\langle x^4\rangle} = \frac{24\hat K^2}{s^3},\qquad
    \alpha_2 = \frac{\langle x^4\rangle}{3\langle x^2\rangle^2} - 1 .

Closed forms: Fickian :math:`\langle x^4\rangle = 12D^2t^2` (:math:`\alpha_2 = 0`); power law
:math:`24D_\alpha^2t^{2\alpha}/\Gamma(1+2\alpha)` (:func:`alpha2_fractional`); Jeffreys,
:math:`\hat K = D(s + k\beta)/(s + k(1+\beta))`, whose field is the mobile grains of the
two-state model at equilibrium (:mod:`.nongaussian`): with :math:`x = k(1+\beta)t`,
:math:`p = \beta/(1+\beta)`, :math:`q = 1 - p`, :math:`F = (x - 1 + e^{-x})/x^2` and
:math:`H = (1 - (1+x)e^{-x})/x^2` (series for small x),

.. math:: \langle x^4\rangle = 12D^2 E\tau^2 = 24D^2t^2\,[p^2/2 + 2pqF(x) + q^2H(x)],

every term positive. A kernel with a ``time_change`` :math:`\theta(t)` (the heat equation of unit
diffusivity run on the clock θ) is Gaussian: MSD :math:`2\theta`, :math:`\langle x^4\rangle = 12\theta^2`.
Any other kernel goes through the numerical inversion (:func:`memdiff.exact.invert_laplace`) of
:math:`24\hat K^2/s^3`, with :math:`\hat K` its :meth:`~memdiff.kernels.MemoryKernel.laplace` or, for
an exponential sum, :math:`D_\text{loc} + \sum_i w_i/(s + a_i)`.

For the renewal kernels :math:`\hat K = D/(1 + k\hat\Phi_b)` the field is the mobile grains at
equilibrium (and all grains from a mobile start: the same moments); :func:`kernel_moments` says
what the other observers see (:mod:`.renewal`).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate
from ._closed import FH, rate_times
from .nongaussian import alpha2_fractional, alpha2_two_state, msd_two_state
from .renewal import renewal_moments
from .scaling import msd_kernel

__all__ = ["OBSERVERS", "fourth_kernel", "alpha2_kernel", "kernel_moments"]

#: who is watching: the grains of the flowing layer, or every tagged grain
OBSERVERS = ("mobile", "all")


def _kernel(kernel):
    from ..kernels import MemoryKernel

    if not isinstance(kernel, MemoryKernel):
        raise TypeError(f"kernel must be a MemoryKernel, got {kernel!r}")
    return kernel


def _clock(kernel) -> bool:
    """Whether ``kernel`` has a ``time_change`` θ: its field is then the heat equation of unit
    diffusivity in the clock θ, whatever its other methods say (:func:`msd_kernel`, 2θ, reads it)."""
    return getattr(kernel, "time_change", None) is not None


def _fourth_jeffreys(t, D, k, beta):
    p, q = beta / (1.0 + beta), 1.0 / (1.0 + beta)
    F, H = FH(rate_times(k * (1.0 + beta), t))
    with np.errstate(over="ignore"):  # a moment beyond the double range is inf
        return 24.0 * (D * t) ** 2 * (0.5 * p * p + 2.0 * p * q * F + q * q * H)


def _fourth_fractional(t, D_alpha, alpha):
    with np.errstate(over="ignore", under="ignore", divide="ignore"):
        return 24.0 * D_alpha**2 * np.exp(2.0 * alpha * np.log(t) - math.lgamma(1.0 + 2.0 * alpha))


def _transform(kernel):
    """``(K^(s), delayed)`` for the inversion: the exponential sum's D_loc + sum w/(s + a) if there
    is one (no laplace needed), else the kernel's laplace; None if it has neither."""
    es = kernel.exponential_sum()
    if es is not None:
        d_loc, w, a = float(kernel.local_diffusivity), es.weights, es.rates
        return (lambda s: d_loc + (w / (s[..., None] + a)).sum(axis=-1)), False
    if kernel.has_laplace:
        return kernel.laplace, bool(getattr(kernel, "laplace_delayed", False))
    return None


def _invert(kernel, t, *, with_msd):
    """``24 K^2/s^3`` (and ``2 K/s^2`` if ``with_msd``) inverted at t, 0 at t = 0; last axis the columns."""
    from ..exact import invert_laplace

    found = _transform(kernel)
    if found is None:
        raise ValueError(f"kernel {kernel!r} has no closed-form fourth moment, exponential sum or Laplace transform: "
                         "implement MemoryKernel.laplace (K^(s), local part included) to get its fourth moment")
    khat, delayed = found

    def F(s):
        K = khat(s)
        cols = [24.0 * K * K / s**3] + ([2.0 * K / s**2] if with_msd else [])
        return np.stack(cols, axis=-1)

    flat = np.atleast_1d(t).ravel()
    out = np.zeros(flat.shape + (2 if with_msd else 1,))
    pos = flat > 0
    if np.any(pos):
        out[pos] = invert_laplace(F, flat[pos], delayed=delayed)
    return out.reshape(np.shape(t) + out.shape[-1:])


def fourth_kernel(kernel, t) -> np.ndarray:
    r""":math:`\langle x^4\rangle(t)` of the field of ``kernel`` from a point source on the infinite line.

    Parameters
    ----------
    kernel : memdiff.kernels.MemoryKernel
    t : float or 1-D array_like
        Times >= 0 (the moment is 0 at t = 0).

    Returns
    -------
    ndarray, shape of ``t``
        The inverse Laplace transform of :math:`24\hat K(s)^2/s^3`: :math:`12\theta^2` for a
        ``time_change``, :math:`12D^2t^2` (Fickian), :math:`24D_\alpha^2t^{2\alpha}/\Gamma(1+2\alpha)`
        (a Riemann-Liouville kernel), the two-state form of the module docstring (Jeffreys);
        otherwise numerical (exponential sums and ``laplace``: ≤ 3e-11 relative on the contour,
        measured against the closed forms for t over six decades; the Bromwich line for
        ``laplace_delayed`` kernels, tolerance 1e-12, with a RuntimeWarning where it does not settle).

    Raises
    ------
    TypeError
        ``kernel`` is not a MemoryKernel.
    ValueError
        A negative time, or a kernel with none of these forms.
    """
    from ..kernels import Fickian, Jeffreys

    kernel = _kernel(kernel)
    t = _validate.nonnegative_times("t", t)
    if _clock(kernel):
        with np.errstate(over="ignore"):
            return 3.0 * msd_kernel(kernel, t) ** 2  # 12 theta^2
    if type(kernel) is Jeffreys:
        return _fourth_jeffreys(t, kernel.D, kernel.k, kernel.beta)
    if type(kernel) is Fickian:
        with np.errstate(over="ignore"):
            return 12.0 * (kernel.D * t) ** 2
    rl = kernel.riemann_liouville
    if rl is not None:
        return _fourth_fractional(t, rl.D_alpha, rl.alpha)
    return _invert(kernel, t, with_msd=False)[..., 0]


def _alpha2_at_zero(kernel) -> float:
    """The t -> 0 limit of alpha_2 for the numerical routes: 0 when K^ -> D_loc > 0 as s -> inf
    (a local part and an integrable regular part: Gaussian at short times); -2/3 for an
    exponential sum without a local part and sum w > 0 (K^ ~ W/s: two fronts at +-sqrt(W) t);
    NaN otherwise (the limit is set by K^ at s -> inf, which such a kernel does not state)."""
    d_loc = float(kernel.local_diffusivity)
    es = kernel.exponential_sum()
    if d_loc > 0 and (es is not None or kernel.integrable):
        return 0.0
    if es is not None and d_loc == 0 and float(es.weights.sum()) > 0:
        return -2.0 / 3.0
    return math.nan


def _ratio(fourth, msd, at_zero):
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        a2 = fourth / msd / (3.0 * msd) - 1.0  # msd**2 would overflow before the ratio does
    return np.where(msd == 0, at_zero, a2)


def alpha2_kernel(kernel, t) -> np.ndarray:
    r"""The non-Gaussian parameter :math:`\alpha_2 = \langle x^4\rangle/(3\,\mathrm{MSD}^2) - 1` of the
    field of ``kernel`` from a point source on the infinite line.

    Parameters
    ----------
    kernel : memdiff.kernels.MemoryKernel
    t : float or 1-D array_like
        Times >= 0.

    Returns
    -------
    ndarray, shape of ``t``
        Closed forms without cancellation where they exist: 0 (``time_change``, Fickian),
        :func:`alpha2_fractional` at every t (Riemann-Liouville kernels),
        ``alpha2_two_state(species="mobile")`` (Jeffreys: a variance over a mean squared, accurate
        relative to itself where it is small, :math:`\approx 2/(\beta a t)` at long times).
        Otherwise :func:`fourth_kernel` over :math:`3\,\mathrm{MSD}^2`, both from one inversion
        (``laplace``), or the inverted fourth moment over :func:`msd_kernel`'s closed form
        (exponential sums). That ratio minus 1 cancels where α₂ is small, inherently (the
        transform of :math:`3\,\mathrm{MSD}^2` is not at hand to subtract before inverting): the
        **absolute** error is about :math:`10^{-10}(1 + \alpha_2)` on the contour (measured
        ≤ 3e-11 against the Jeffreys, power-law and Fickian closed forms for t over six decades of
        the memory time, ``tests/test_kernel_moments.py``), more on the Bromwich line near the
        kinks of a delayed kernel.

        At t = 0 (both moments 0) the limit: 0, α₂(α) or 0 for the closed forms; for the numerical
        routes 0 when :math:`\hat K(s) \to D_\text{loc} > 0` (a local part and an integrable
        regular part: the renewal kernels), -2/3 for an exponential sum with no local part and
        :math:`\sum w_i > 0` (:math:`\hat K \sim W/s`: two ballistic fronts), NaN otherwise
        (the limit is set by :math:`\hat K` as s → ∞, which such a kernel does not state).
    """
    from ..kernels import Fickian, Jeffreys

    kernel = _kernel(kernel)
    t = _validate.nonnegative_times("t", t)
    if _clock(kernel) or type(kernel) is Fickian:
        return np.zeros(t.shape)
    if type(kernel) is Jeffreys:
        return alpha2_two_state(t, k=kernel.k, beta=kernel.beta, species="mobile")
    rl = kernel.riemann_liouville
    if rl is not None:
        return np.full(t.shape, alpha2_fractional(rl.alpha))
    at_zero = _alpha2_at_zero(kernel)
    if kernel.exponential_sum() is not None:
        return _ratio(_invert(kernel, t, with_msd=False)[..., 0], msd_kernel(kernel, t), at_zero)
    both = _invert(kernel, t, with_msd=True)
    return _ratio(both[..., 0], both[..., 1], at_zero)


def _choice(observer):
    if observer not in OBSERVERS:
        raise ValueError(f"observer must be one of {', '.join(map(repr, OBSERVERS))}, got {observer!r}")
    return observer


def _renewal_observed(kernel, t, observer, start, at_zero):
    """``(msd, alpha2)`` of renewal grains from :func:`renewal_moments` (one inversion), t = 0 filled in."""
    msd = np.zeros(t.shape)
    a2 = np.full(t.shape, at_zero)
    pos = t > 0
    if np.any(pos):
        mass, second, fourth = renewal_moments(t[pos], D=kernel.D, k=kernel.k, bed=kernel.bed, observer=observer,
                                               start=start)
        msd[pos] = second / mass
        a2[pos] = fourth * mass / (3.0 * second**2) - 1.0
    return msd, a2


def kernel_moments(kernel, t, *, observer="mobile") -> tuple[np.ndarray, np.ndarray]:
    r"""``(msd, alpha2)`` that a tracking experiment sees for ``observer``, point source on the
    infinite line.

    Parameters
    ----------
    kernel : memdiff.kernels.MemoryKernel
    t : float or 1-D array_like
        Times >= 0.
    observer : {"mobile", "all"}
        ``"mobile"``: the grains in the flowing layer at t. ``"all"``: every tagged grain.

    Returns
    -------
    msd, alpha2 : ndarray, shape of ``t``

    Notes
    -----
    Who sees what:

    - Fickian, PowerLaw (any Riemann-Liouville kernel), a ``time_change``: one population, both
      observers see the field (:func:`msd_kernel`, :func:`alpha2_kernel`). The CTRW behind the
      power law adds :math:`\Gamma(1+\alpha)(\tau/t)^\alpha` to α₂ at finite waiting-time scale τ
      (:func:`alpha2_ctrw`); the field is its τ → 0 limit.
    - Jeffreys: ``"mobile"`` is the field; ``"all"`` is ``msd_two_state`` /
      ``alpha2_two_state(species="all")``, :math:`2D_Ft` and :math:`(2/\beta)F(at)`.
    - MobileImmobile, Tempered with a finite-mean bed: ``"mobile"`` is the field (the layer at
      equilibrium); ``"all"`` is ``renewal_moments(observer="all", start="equilibrium")``, MSD
      :math:`2D_Ft`.
    - HeavyTailed (or any infinite-mean bed): ``"all"`` is the field, all grains started in the
      layer; ``"mobile"`` is ``renewal_moments(observer="mobile", start="mobile")``.
    - Any other kernel: ``"mobile"`` is the field; ``"all"`` is refused (ValueError).

    The field of a renewal kernel is the mobile grains at equilibrium, and all grains from a
    mobile start. A bed of infinite mean has no equilibrium: its grains are started in the layer,
    so the field is what all of them do, and the grains in the layer at t are a different,
    computed population (they have just left the bed or never entered it), not the field. A
    kernel with no microscopic model behind it (a user kernel, a fitted exponential sum) has no
    "all grains" to speak of: ``"all"`` is refused rather than silently returning the field.

    At t = 0: MSD 0 and α₂ its limit (:func:`alpha2_kernel`; :math:`1/\beta = k\bar\tau_b` for all
    grains at equilibrium, the resting fraction not having moved; 0 for the layer from a mobile start).

    Raises
    ------
    ValueError
        ``observer`` not one of :data:`OBSERVERS`, or ``"all"`` for a kernel with no
        microscopic model.
    TypeError
        ``kernel`` is not a MemoryKernel.
    """
    from ..kernels import Fickian, HeavyTailed, Jeffreys, MobileImmobile, Tempered

    observer = _choice(observer)
    kernel = _kernel(kernel)
    t = _validate.nonnegative_times("t", t)
    single = (_clock(kernel) or isinstance(kernel, Fickian)
              or kernel.riemann_liouville is not None)
    renewal = isinstance(kernel, (MobileImmobile, HeavyTailed, Tempered))
    aging = renewal and math.isinf(kernel.bed.mean)
    if aging and observer == "mobile":
        return _renewal_observed(kernel, t, "mobile", "mobile", 0.0)
    if observer == "mobile" or single or aging:
        return msd_kernel(kernel, t), alpha2_kernel(kernel, t)
    if isinstance(kernel, Jeffreys):
        return (msd_two_state(t, D=kernel.D, k=kernel.k, beta=kernel.beta, species="all"),
                alpha2_two_state(t, k=kernel.k, beta=kernel.beta, species="all"))
    if renewal:
        return _renewal_observed(kernel, t, "all", "equilibrium", kernel.k * kernel.bed.mean)
    raise ValueError(f"observer='all' needs a microscopic model behind the kernel (Fickian, PowerLaw, a time_change, "
                     f"Jeffreys, MobileImmobile, HeavyTailed, Tempered); {kernel!r} has none: observer='mobile' gives "
                     "its field")
