r"""Exact reference solutions, dimensionless (Z in [-1, 1], T as in Eq. (10) (``cd_single_eq_nd1``)).

All pulse solutions are vectorised: ``Z`` array-like, ``T`` scalar or 1-D, result
shape ``T.shape + Z.shape``; keyword-only ``n_terms`` (cosine modes kept,
default 1000) and ``sigma`` (Lanczos σ-factors, for plots; default False).

=========================  ==========================================================
:func:`two_species_pulse`  consistent Jeffreys band (γ = 1): ``.cd``, ``.cnd``, ``.total``
:func:`paper_pulse`        C_d exactly as Eq. (15) (``an_t``) prints it (γ = Da)
:func:`fickian_pulse`      Eq. (18) (``cd_exact_soln_pulse_Da0``)
:func:`fractional_pulse`   unit band under Eq. (25) (``tfrac_de``)
:func:`mittag_leffler`     E_{α,β}(z)
:func:`laplace_modes`      m(t)/m(0) per mode, any kernel with ``laplace``
:func:`pulse`              unit band in [-L, L], any kernel with ``laplace``
:func:`invert_laplace`     f(t) from F(s), many times and columns at once
:func:`renewal_modes`      per-mode mobile and bed amplitudes, renewal model (§6)
=========================  ==========================================================

The per-mode functions (``two_species_modes``, ``paper_modes``, ``heat_modes``,
``fractional_modes``) take the eigenvalue ``x`` of -d²/dZ² directly, so they also
give semi-discrete references on a grid.
"""

from ._mittag_leffler import mittag_leffler
from .fickian import fickian_pulse, heat_modes
from .fractional import fractional_modes, fractional_pulse
from .jeffreys import TwoSpeciesPulse, paper_modes, paper_pulse, two_species_modes, two_species_pulse
from .laplace import invert_laplace, laplace_modes, pulse
from .renewal import renewal_modes

__all__ = [
    "TwoSpeciesPulse",
    "fickian_pulse",
    "fractional_modes",
    "fractional_pulse",
    "heat_modes",
    "invert_laplace",
    "laplace_modes",
    "mittag_leffler",
    "paper_modes",
    "paper_pulse",
    "pulse",
    "renewal_modes",
    "two_species_modes",
    "two_species_pulse",
]
