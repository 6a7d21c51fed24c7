r"""Exact per-mode reference of the mobile-immobile renewal model (``DESIGN.md`` §6).

A grain alternates between the flowing layer (mobile: diffuses with D; stays Exp(k), or drawn from a
law ψ_f) and the bed (frozen; stays drawn from a law ψ_b, survival Φ_b, mean τ̄_b). Per Fourier or
cosine mode with eigenvalue μ (μ = q² on the line, (nπ/L)² for cos(nπx/L) on the tumbler [-L, L]),
a grain that has spent a mobile time M carries the factor :math:`e^{-\mu D M}` of its mode, so the
mobile and bed amplitudes m(t), b(t) of a band with unit total amplitude are Laplace transforms in
closed form, inverted numerically (:func:`memdiff.exact.invert_laplace`).

**Exponential layer stays** (rate k). Grains enter the bed at rate k m(t') and stay Φ_b(t − t');
grains in the bed at t = 0 leave with the density ψ_b⁰ (survival Φ_b⁰):

.. math::

    \hat m = \frac{m_0 + b_0\hat\psi_b^0(s)}{s(1 + k\hat\Phi_b(s)) + \mu D},\qquad
    \hat b = k\hat\Phi_b(s)\,\hat m + b_0\hat\Phi_b^0(s),\qquad
    \hat\Phi_b^0 = \frac{1 - \hat\psi_b^0}{s}.

Start ``"mobile"``: m₀ = 1, b₀ = 0. Start ``"equilibrium"``: m₀ = 1/(1 + kτ̄_b), b₀ = 1 − m₀,
ψ_b⁰ = Φ_b/τ̄_b (the forward-recurrence law), so b₀ψ̂_b⁰ = k m₀ Φ̂_b and

.. math::

    \hat m = \frac{m_0}{s + \mu\hat K(s)},\quad \hat K = \frac{D}{1 + k\hat\Phi_b},\qquad
    \hat b = \frac{b_0}{s} - \frac{k m_0\,\mu D\,\hat\Phi_b}{s\,(s(1 + k\hat\Phi_b) + \mu D)}

(the form used: at μ = 0 it is m₀/s, b₀/s exactly).

**Any layer law** ψ_f (survival Φ_f, mean τ̄_f), with u = s + μD (the mode factor decays while the
grain is mobile) and :math:`\Delta = 1 - \hat\psi_f(u)\hat\psi_b(s) = u\hat\Phi_f(u) + \hat\psi_f(u)\,s\hat\Phi_b(s)`.
A grain that has just entered the layer (start ``"mobile"``):

.. math::

    \hat m = \frac{\hat\Phi_f(u)}{\Delta},\qquad \hat b = \frac{\hat\psi_f(u)\hat\Phi_b(s)}{\Delta}

(their sum is DESIGN's P̂). Equilibrium: a grain is mobile with probability p_f = τ̄_f/c,
c = τ̄_f + τ̄_b, and in either state its remaining stay has the forward-recurrence law Φ/τ̄ of that
state. Summing the two starts (a residual stay, then the fresh alternation),

.. math::

    \hat m = \frac{\bar\tau_f - \hat\Phi_f(u)}{c\,u}
           + \frac{\hat\Phi_f(u)\,[\hat\Phi_f(u)\hat\psi_b(s) + \hat\Phi_b(s)]}{c\,\Delta},\qquad
    \hat b = \frac{\bar\tau_b - \hat\Phi_b(s)}{c\,s}
           + \frac{\hat\Phi_b(s)\,[\hat\Phi_f(u) + \hat\psi_f(u)\hat\Phi_b(s)]}{c\,\Delta}.

At μ = 0, m̂ = τ̄_f/(cs) and m̂ + b̂ = 1/s; with ψ_f = Exp(k) both starts reduce to the forms above.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _validate

__all__ = ["renewal_modes"]

STARTS = ("equilibrium", "mobile")


def renewal_modes(mu, t, *, D, k, bed, start="equilibrium", flowing=None):
    r"""Mobile and bed amplitudes of each mode of the renewal model, for unit total initial amplitude.

    Parameters
    ----------
    mu : float or 1-D array_like
        Eigenvalues (>= 0): q² on the free line, (nπ/L)² for the mode cos(nπx/L) on [-L, L].
    t : float or 1-D array_like
        Times (>= 0); t = 0 gives the initial partition.
    D : float
        Diffusivity in the flowing layer (> 0).
    k : float or None
        Rate of leaving the layer (> 0); with ``flowing`` given, None or 1/flowing.mean.
    bed : memdiff.residence.ResidenceLaw
        Law of the bed stays.
    start : {"equilibrium", "mobile"}
        As in :func:`memdiff.particles.renewal`: the equilibrium partition with residual stays
        (finite means only), or every grain just entered the layer.
    flowing : memdiff.residence.ResidenceLaw or None
        Law of the layer stays instead of Exp(k) (finite mean).

    Returns
    -------
    mobile, bed : ndarray, shape (len(t), len(mu))
        m(t), b(t): multiply by the initial coefficient of each mode (the band's, e.g.
        sinc(nℓ/L)) to get the coefficients of the mobile and bed concentrations.

    Notes
    -----
    The closed forms are in the module docstring. The inversion is
    :func:`memdiff.exact.invert_laplace`: on its contour when every law is completely monotone
    (all poles on the negative real axis), else on the Bromwich line (``delayed=True``), after
    subtracting the jump at t = 0 and the initial decay of each mode exactly. Checked against
    :func:`memdiff.particles.renewal` by chi-square tests of histograms and by second moments
    (``tests/test_renewal.py``); at μ = 0 the total is 1; from equilibrium the mobile fraction is
    constant and :math:`-2\,\partial_\mu(m + b)|_{\mu=0} = 2D_F t`.
    """
    from .. import residence
    from .laplace import invert_laplace

    mu = np.atleast_1d(_validate.nonnegative_array("mu", mu))
    t = np.atleast_1d(_validate.nonnegative_times("t", t))
    if mu.ndim != 1 or t.ndim != 1:
        raise ValueError(f"mu and t must be scalars or 1-D, got shapes {mu.shape} and {t.shape}")
    D = _validate.positive("D", D)
    if not isinstance(bed, residence.ResidenceLaw):
        raise TypeError(f"bed must be a memdiff.residence.ResidenceLaw, got {bed!r}")
    if start not in STARTS:
        raise ValueError(f"start must be one of {', '.join(map(repr, STARTS))}, got {start!r}")
    mean_b = float(bed.mean)
    k_layer, mean_f = residence.layer_stay(k, flowing)
    if flowing is None:
        k = k_layer
    if start == "equilibrium" and not math.isfinite(mean_b):
        raise ValueError(f"start='equilibrium' needs a bed law of finite mean, got {bed!r} with mean {mean_b!r}: it has "
                         "no equilibrium (the grains age); use start='mobile'")

    m0 = 1.0 if start == "mobile" else mean_f / (mean_f + mean_b)
    mobile = np.empty((t.size, mu.size))
    frozen = np.empty((t.size, mu.size))
    mobile[t == 0] = m0
    frozen[t == 0] = 1.0 - m0
    later = t > 0
    if not np.any(later):
        return mobile, frozen
    muD = mu * D
    # The contour bends into the left half-plane: valid only when every singularity is on the
    # negative real axis, which completely monotone laws guarantee (a reversible chain on their
    # phases); other laws put poles off it or grow like e^{-s tau}: the Bromwich line.
    delayed = not all(law.contour_safe for law in (bed, flowing) if law is not None)
    if flowing is None:
        parts = _exponential_layer(muD, k, bed, start, m0)
    else:
        parts = _any_layer(muD, bed, flowing, start, mean_f, mean_b)
    if not delayed:
        both = invert_laplace(lambda s: np.concatenate(parts(s), axis=-1), t[later], delayed=False)
    else:
        # The Fourier series on the line converges slowly where the periodic extension of f is not
        # smooth: at t = 0, f jumps from 0 to (m0, b0) and a mode of large mu falls off within
        # 1/(mu D). Both are taken out exactly: m0 e^{-a t} with the initial decay rate a = mu D
        # (+ the layer's exit density at 0+, k, for grains that have just entered it; at
        # equilibrium exits and entries balance), and b0 e^{-ct}, c = 1/max(t) (b'(0+) = 0 at
        # equilibrium). And e^{-ct} (unit size, smooth) is added to every column: the series stops
        # when a column changes by 1e-12 of its largest value, which a column that is ~0 (a fast
        # mode, or mu = 0 at equilibrium once m0 is out) could never meet.
        c = 1.0 / float(t.max())
        exit_rate = 0.0
        if start == "mobile":
            exit_rate = k if flowing is None else float(flowing.pdf(0.0))
            exit_rate = exit_rate if math.isfinite(exit_rate) else 0.0  # any finite rate is exact
        a = muD + c + exit_rate
        b0 = 1.0 - m0

        def remainder(s):
            m, b = parts(s)
            unit = 1.0 / (s[:, None] + c)
            return np.concatenate([m - m0 / (s[:, None] + a) + unit, b + (1.0 - b0) * unit], axis=-1)

        both = invert_laplace(remainder, t[later], delayed=True)
        tl = t[later][:, None]
        both[:, :mu.size] += m0 * np.exp(-a * tl) - np.exp(-c * tl)
        both[:, mu.size:] -= (1.0 - b0) * np.exp(-c * tl)
    mobile[later], frozen[later] = both[:, :mu.size], both[:, mu.size:]
    return mobile, frozen




def _exponential_layer(muD, k, bed, start, m0):
    """(m̂, b̂) at complex nodes s (any shape), each with a trailing axis over the modes."""

    def transforms(s):
        s = np.asarray(s, dtype=complex)[..., None]
        phi_b = bed.laplace_survival(s)
        den = s * (1.0 + k * phi_b) + muD
        if start == "mobile":
            m = 1.0 / den
            return m, k * phi_b * m  # broadcast: phi_b has one mode column
        b0 = 1.0 - m0
        return m0 * (1.0 + k * phi_b) / den, b0 / s - k * m0 * muD * phi_b / (s * den)

    return transforms


def _any_layer(muD, bed, flowing, start, mean_f, mean_b):
    """(m̂, b̂) with a layer law: the alternating-renewal forms of the module docstring."""

    def transforms(s):
        s = np.asarray(s, dtype=complex)[..., None]
        u = s + muD
        phi_f, psi_f = flowing.laplace_survival(u), flowing.laplace_pdf(u)
        phi_b, psi_b = bed.laplace_survival(s), bed.laplace_pdf(s)
        delta = u * phi_f + psi_f * s * phi_b
        if start == "mobile":
            return phi_f / delta, psi_f * phi_b / delta
        c = mean_f + mean_b
        m = (mean_f - phi_f) / (c * u) + phi_f * (phi_f * psi_b + phi_b) / (c * delta)
        b = (mean_b - phi_b) / (c * s) + phi_b * (phi_f + psi_f * phi_b) / (c * delta)
        return m, b

    return transforms
