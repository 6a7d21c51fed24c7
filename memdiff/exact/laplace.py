r"""Exact references for any kernel with a Laplace transform, by numerical inversion.

Per Neumann cosine mode with eigenvalue μ of :math:`-\partial_z^2` the memory-flux equation
(half-delta convention for the local part) is

.. math:: \frac{dm}{dt} = -\mu\int_0^t K(t - t')\,m(t')\,dt',\qquad
          \hat m(s) = \frac{m(0)}{s + \mu\hat K(s)},

with :math:`\hat K` the kernel's :meth:`~memdiff.kernels.MemoryKernel.laplace`, local part
included (Fickian: D; Jeffreys: :math:`D(s + k\beta)/(s + k(1+\beta))`; power law:
:math:`D_\alpha s^{1-\alpha}`). :func:`laplace_modes` inverts it for many modes and times at
once (:mod:`memdiff.exact._inversion`): :math:`\hat K` depends on s only, so it is evaluated once
per node and :math:`1/(s + \mu\hat K)` formed for every μ.

Methods (:mod:`memdiff.exact._inversion` has the formulas and the measurements):

- ``"contour"``: Weideman-Trefethen hyperbolas shared by the times of each decade. Valid when
  :math:`1/(s + \mu\hat K)` is analytic off the negative real axis -- true whenever K̂ is a complete
  Bernstein function: Fickian, Jeffreys, power law, and the mobile-immobile kernels
  :math:`D/(1 + k\hat\Phi_b)` of completely monotone bed survivals Φ_b. Absolute error <= 2e-15
  measured for t in [1e-4, 1e2].
- ``"bromwich"``: a filtered Fourier series on a vertical line, for kernels whose
  ``laplace_delayed`` is True (bed laws with atoms or bounded support: factors :math:`e^{-s\tau}`
  that grow in the left half-plane and poles off the real axis there, outside any contour).
  <= 1.4e-14 measured where m is smooth; near the times where m is not smooth (t = nτ for a
  deterministic bed time) the error grows, up to 4e-5 at t = τ itself, and a RuntimeWarning says
  which times did not settle.

The two are verified against references memdiff did not compute with them in
``tests/test_laplace_exact.py`` (two-species closed form, Mittag-Leffler modes, e^{-μDt}, mpmath's
30-digit Talbot, the exact series of a deterministic bed).
"""

from __future__ import annotations

import warnings

import numpy as np

from .. import _validate
from ..kernels.base import MemoryKernel
from . import _inversion, _series

__all__ = ["laplace_modes", "pulse", "invert_laplace", "METHODS"]

METHODS = ("contour", "bromwich")
#: positive times must lie in this range: the contour's nodes scale like 1/t, and beyond it
#: they (or e^{st}) leave the double range
TIME_RANGE = (1e-100, 1e100)
#: mode values below this are 0: near the subnormal range doubles lose their precision, and the
#: error estimates of the sums underflow
UNRESOLVED = 1e-300


def _times(t) -> np.ndarray:
    t = _validate.nonnegative_times("t", t)
    pos = t[t > 0]
    lo, hi = TIME_RANGE
    if pos.size and not (lo <= pos.min() and pos.max() <= hi):
        bad = float(pos.min()) if pos.min() < lo else float(pos.max())
        raise ValueError(f"t must be 0 or in [{lo:g}, {hi:g}] (the nodes of the inversion scale like 1/t and would leave "
                         f"the double range), got {bad!r} in it; rescale time")
    return t


def _method(method, delayed: bool, who: str) -> str:
    if method is None:
        return "bromwich" if delayed else "contour"
    if method not in METHODS:
        raise ValueError(f"method must be None or one of {', '.join(map(repr, METHODS))}, got {method!r}")
    if method == "contour" and delayed:
        raise ValueError(f"{who} is delayed (laplace_delayed = True): its transform has factors e^(-s tau) that grow in the "
                         "left half-plane and poles off the real axis there, so no contour into the left half-plane is "
                         "valid; use method='bromwich' (or None)")
    return method


def _warn_unsettled(result: _inversion.Inversion, stacklevel: int) -> None:
    """Warn, ``stacklevel`` frames above the caller, of the groups of times that did not settle."""
    if result.unsettled:
        worst = max(result.unsettled, key=lambda g: g[2])
        where = ", ".join(f"[{lo:.4g}, {hi:.4g}]" for lo, hi, _ in result.unsettled)
        warnings.warn(f"the Fourier-series (Bromwich) inversion did not settle to {_inversion.BROMWICH_TOL:g} with "
                      f"{_inversion.BROMWICH_MAX_TERMS} terms for t in {where} (largest relative change between the last "
                      f"two sums {worst[2]:.2g}): the inverse is not smooth there (an atom of a residence law, say); "
                      "the values carry errors of that size", RuntimeWarning, stacklevel=stacklevel + 1)


def _scales(mu: np.ndarray):
    """``c = min(1, 1/mu)``, ``d = min(mu, 1)`` as row vectors: ``1/(s + mu K)`` is ``c/(cs + dK)``,
    which cannot overflow for mu up to the double limit (for mu > 1 it is ``mu^-1/(s/mu + K)``)."""
    return np.minimum(1.0, 1.0 / mu)[None, :], np.minimum(mu, 1.0)[None, :]


def _kernel_laplace(kernel: MemoryKernel, s: np.ndarray) -> np.ndarray:
    Kh = np.asarray(kernel.laplace(s), dtype=complex)
    if Kh.shape != s.shape:
        raise ValueError(f"{kernel!r}.laplace(s) must return an array shaped like s {s.shape}, got {Kh.shape}")
    if not np.all(np.isfinite(Kh)):
        bad = complex(s[~np.isfinite(Kh)][0])
        raise FloatingPointError(f"{kernel!r}.laplace(s) is not finite at s = {bad!r}")
    return Kh[:, None]


def _mode_transform(kernel: MemoryKernel, mu: np.ndarray):
    r""":math:`s \mapsto 1/(s + \mu\hat K(s))` for every μ > 0 (a column each)."""
    c, d = _scales(mu)

    def F(s):
        Kh = _kernel_laplace(kernel, s)
        with np.errstate(under="ignore"):
            z = s[:, None] * c
            z += Kh * d
            return np.divide(c, z, out=z)

    return F


def _mode_remainder(kernel: MemoryKernel, mu: np.ndarray):
    r""":math:`s \mapsto 1/(s + \mu\hat K) - 1/(s + \mu D_\text{loc})
    = \mu(D_\text{loc} - \hat K)/((s + \mu\hat K)(s + \mu D_\text{loc}))`, the transform of
    :math:`m(t) - e^{-\mu D_\text{loc}t}`: it starts at 0 with (nearly) zero slope, so the Fourier
    series needs fewer terms than for m itself, whose fast modes drop from 1 at once."""
    c, d = _scales(mu)
    D_loc = float(kernel.local_diffusivity)

    def F(s):
        Kh = _kernel_laplace(kernel, s)
        sc = s[:, None] * c
        with np.errstate(under="ignore"):
            return (c * d) * (D_loc - Kh) / ((sc + Kh * d) * (sc + D_loc * d))

    return F


def laplace_modes(kernel, mu, t, *, method=None) -> np.ndarray:
    r"""Mode amplitudes :math:`m(t)/m(0)` of the memory-flux equation, by numerical inversion.

    .. math:: \hat m(s)/m(0) = \frac{1}{s + \mu\hat K(s)}

    Parameters
    ----------
    kernel : MemoryKernel
        A kernel with :meth:`~memdiff.kernels.MemoryKernel.laplace` (``kernel.has_laplace``).
    mu : float or 1-D array_like
        Eigenvalues (>= 0) of :math:`-\partial_z^2`: :math:`(n\pi/L)^2` for the continuum, or
        :meth:`memdiff.Grid.laplacian_eigenvalues` for semi-discrete references.
    t : float or 1-D array_like
        Times (>= 0, any order; positive ones in :data:`TIME_RANGE`).
    method : {None, "contour", "bromwich"}
        None picks ``"bromwich"`` when ``kernel.laplace_delayed`` is True, else ``"contour"``;
        ``"contour"`` is refused for delayed kernels (it would be wrong). ``"bromwich"`` works for
        every kernel, some hundred times slower.

    Returns
    -------
    ndarray, shape ``(len(t), len(mu))``
        Exactly 1 at t = 0 and for μ = 0 (mass conservation).

    Examples
    --------
    >>> import numpy as np
    >>> from memdiff.kernels import Fickian, Jeffreys
    >>> np.round(laplace_modes(Fickian(1.0), [0.0, 1.0, 1e6], [0.0, 1.0]), 12).tolist()  # e^{-mu t}
    [[1.0, 1.0, 1.0], [1.0, 0.367879441171, 0.0]]
    >>> mu, t = np.pi**2, 0.1
    >>> m = laplace_modes(Jeffreys(1.0, 20.0, 0.1), [0.0, mu], [0.0, t])
    >>> m.shape, bool(np.exp(-mu * t) < m[1, 1] < np.exp(-mu * (0.1 / 1.1) * t))  # between D and D_F
    ((2, 2), True)

    Notes
    -----
    Largest absolute error measured (``tests/test_laplace_exact.py``; t in [1e-4, 1e2]):

    ==================================================  ========  ===========================
    kernel and reference                                method    error
    ==================================================  ========  ===========================
    Jeffreys, 5 (β, Da), 201 μ in [0, 1e6]; 2 species   contour   1.8e-15
    PowerLaw, α = 0.1 ... 0.9; Mittag-Leffler modes     contour   1.7e-15
    PowerLaw, μ = 1e8 ... 1e16; Mittag-Leffler modes    contour   2.5e-14 relative
    Fickian, μ up to 1.8e308; :math:`e^{-\mu Dt}`        contour   1.6e-15
    Gamma (a = 1/2) and Mittag-Leffler beds; mpmath     contour   5.6e-16
    Jeffreys; 2 species                                 bromwich  3.1e-14
    deterministic bed, \|t - nτ\| >= 0.1τ; its series   bromwich  1.4e-14
    deterministic bed, τ = 1.5, \|t - nτ\| = 0.01       bromwich  8e-12 (with a RuntimeWarning)
    deterministic bed, t = τ, 2τ, 3τ, 4τ                bromwich  4e-5, 1e-8, 2e-11, 4e-14
    ==================================================  ========  ===========================

    Values at or below the estimated error of their own sum, or below :data:`UNRESOLVED` (a mode
    that has decayed to ~1e-16 or less, e.g. :math:`e^{-\mu Dt}` for large μt), are returned as 0:
    the exact value is that small, so 0 is accurate to the sum's error, and no rounding noise of
    either sign reaches the caller. Large μ cannot overflow (the transform is formed as
    :math:`\mu^{-1}/(s/\mu + \hat K)`); a mode that decays only algebraically (power law:
    :math:`m \approx t^{-\alpha}/(\mu D_\alpha\Gamma(1-\alpha))`) keeps ~1e-14 relative accuracy.
    ``"bromwich"`` inverts :math:`m - e^{-\mu D_\text{loc}t}` (exact start, no initial layer) and adds
    the exponential back.

    Speed (``experiments/bench/laplace.py``, 1000 modes × 100 times, 2-core Xeon shared with other
    jobs at load 6, ``experiments/results/bench_laplace.json``): contour 29 ms of CPU for Jeffreys,
    30 ms for PowerLaw (6 groups × 48 nodes × 1000 modes; 60-75 ms of wall time at that load,
    about 20 ms at load 3); bromwich for a deterministic bed 5 s of CPU (~76 000 nodes, most of
    them for the times near t = nτ).
    """
    return _modes(kernel, mu, t, method, stacklevel=3)


def _modes(kernel, mu, t, method, stacklevel: int) -> np.ndarray:
    """:func:`laplace_modes`; a RuntimeWarning points ``stacklevel`` frames up from here."""
    if not isinstance(kernel, MemoryKernel):
        raise TypeError(f"kernel must be a memdiff.kernels.MemoryKernel, got {kernel!r}")
    if not kernel.has_laplace:
        raise ValueError(f"kernel {kernel!r} has no Laplace transform (MemoryKernel.laplace is optional and "
                         f"{type(kernel).__name__} does not implement it), so it has no Laplace-exact reference")
    delayed = bool(getattr(kernel, "laplace_delayed", False))
    method = _method(method, delayed, f"kernel {kernel!r}")
    mu = _validate.nonnegative_array("mu", mu)
    if mu.ndim > 1:
        raise ValueError(f"mu must be a scalar or 1-D, got shape {mu.shape}")
    mu = np.atleast_1d(mu)
    t = np.atleast_1d(_times(t))
    out = np.ones((t.size, mu.size))
    later, moving = t > 0, mu > 0
    if not (np.any(later) and np.any(moving)):
        return out
    if method == "contour":
        result = _inversion.contour_inverse(_mode_transform(kernel, mu[moving]), t[later])
    else:
        result = _inversion.bromwich_inverse(_mode_remainder(kernel, mu[moving]), t[later], scale=1.0)
        _warn_unsettled(result, stacklevel)
        with np.errstate(over="ignore", under="ignore"):  # e^-inf = 0 is exact
            fast = np.exp(-np.outer(t[later], mu[moving] * float(kernel.local_diffusivity)))
        result = _inversion.Inversion(result.values + fast, result.error, result.unsettled)
    values = np.where(np.abs(result.values) <= np.maximum(result.error, UNRESOLVED), 0.0, result.values)
    out[np.ix_(later, moving)] = values
    return out


def pulse(kernel, z, t, *, ell, L=1.0, n_terms=_series.DEFAULT_N_TERMS, sigma=False, method=None) -> np.ndarray:
    r"""The unit-area band of half-width ``ell`` centred in [-L, L], no-flux walls, under any
    kernel with a Laplace transform:

    .. math::

        c(z, t) = \frac{1}{2L}\Big[1 + 2\sum_{n=1}^{N}\operatorname{sinc}(n\pi\ell/L)\,m_n(t)
                  \cos(n\pi z/L)\Big],\qquad \mu_n = (n\pi/L)^2,

    :math:`m_n` from :func:`laplace_modes`.

    Parameters
    ----------
    kernel : MemoryKernel
        With :meth:`~memdiff.kernels.MemoryKernel.laplace`.
    z : array_like
        Positions in [-L, L].
    t : float or 1-D array_like
        Times (>= 0).
    ell : float
        Band half-width, in (0, L].
    L : float
        Half-length of the tumbler (> 0).
    n_terms, sigma
        Modes kept (default 1000) and Lanczos σ-factors (plots only), as in
        :func:`memdiff.exact.two_species_pulse`.
    method : {None, "contour", "bromwich"}
        As in :func:`laplace_modes`.

    Returns
    -------
    ndarray, shape ``t.shape + z.shape``

    Notes
    -----
    Measured with 1000 modes (``tests/test_laplace_exact.py``): against :func:`two_species_pulse`
    (its ``.cd`` is β/(1+β) times this for Jeffreys(D, k, β), in the units Z = z/L, T = Dt/L²,
    Da = D/(kL²); L = 1 and 2.5) 2.1e-15, against :func:`fractional_pulse` 4.5e-16.
    """
    L = _validate.positive("L", L)
    z = _validate.real_array("z", z)
    if np.any(np.abs(z) > L):
        bad = float(z[np.abs(z) > L].ravel()[0])
        raise ValueError(f"z must lie in [-L, L] = [{-L:g}, {L:g}], got {bad!r} in it")
    ell = _validate.in_interval("ell", ell, 0.0, L, closed="right")
    t = _times(t)
    n_terms = _validate.positive_int("n_terms", n_terms)
    if n_terms > _series.MAX_N_TERMS:
        raise ValueError(f"n_terms must be an integer in [1, {_series.MAX_N_TERMS}], got {n_terms}")
    sigma = _validate.boolean("sigma", sigma)
    n = _series.mode_numbers(n_terms)
    modes = _modes(kernel, (np.pi * n / L) ** 2, t.ravel(), method, stacklevel=3)
    coeffs = _series.band_coefficients(n, ell / L)[None, :] * modes
    return _series.evaluate(coeffs, z / L, t, sigma) / L


def invert_laplace(F, t, *, delayed=False) -> np.ndarray:
    r"""The inverse Laplace transform f(t) of a transform F, for many times and columns at once.

    Parameters
    ----------
    F : callable
        ``F(s)`` for a 1-D complex array ``s`` returns ``s.shape + tail`` (``tail`` e.g. one
        column per mode), with :math:`F(\bar s) = \overline{F(s)}` (f real).
    t : float or 1-D array_like
        Times, > 0, in :data:`TIME_RANGE`.
    delayed : bool
        False: F is analytic in the plane cut along the negative real axis, its singularities on
        it (or within the contour's 44° about it); the Weideman-Trefethen hyperbolas are used
        (e^{-t}, 1, erfc(1/(2√t)): <= 1e-15 absolute on [1e-4, 1e2]; f = t: 1.3e-13 relative,
        f = t²: 2e-11). True: F has factors :math:`e^{-s\tau}` (poles off the axis in the left
        half-plane), or is only known to be analytic for Re s > 0 with f growing at most
        polynomially; a filtered Fourier series on a vertical line is used, to a relative tolerance
        1e-12 per column (the same pairs: <= 6e-14), and a RuntimeWarning says where it did not
        settle -- near times where f is not smooth.

    Returns
    -------
    ndarray, shape ``t.shape + tail``

    Examples
    --------
    >>> import numpy as np
    >>> f = invert_laplace(lambda s: np.stack([1 / (s + 1), 1 / s**2], axis=-1), [0.5, 2.0])
    >>> np.round(f, 12).tolist()  # e^{-t} and t
    [[0.606530659713, 0.5], [0.135335283237, 2.0]]
    >>> round(float(invert_laplace(lambda s: np.exp(-s) / (s + 1), 3.0, delayed=True)), 12)  # e^{-(t-1)}, t > 1
    0.135335283237
    """
    if not callable(F):
        raise TypeError(f"F must be a callable F(s), got {F!r}")
    delayed = _validate.boolean("delayed", delayed)
    t = _times(t)
    if np.any(t == 0):
        raise ValueError("t must be > 0 (f(0+) is the limit of s F(s), not a value of the inversion)")
    flat = t.reshape(-1)
    if delayed:
        result = _inversion.bromwich_inverse(F, flat)
        _warn_unsettled(result, 2)
    else:
        result = _inversion.contour_inverse(F, flat)
    return result.values.reshape(t.shape + result.values.shape[1:])
