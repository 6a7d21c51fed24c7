r"""Laws of the time a grain spends in the bed (mobile–immobile renewal, ``DESIGN.md`` §6).

A law is a frozen dataclass with the survival :math:`\Phi(t) = P(T > t)`, the density
:math:`\psi` of its absolutely continuous part, its atoms, its mean, the Laplace transforms

.. math::

    \hat\Phi(s) = \int_0^\infty e^{-st}\Phi(t)\,dt,\qquad
    \hat\psi(s) = 1 - s\hat\Phi(s),\qquad
    \hat\Phi(s)/\bar\tau \ \text{(forward recurrence)},

each the analytic continuation to the plane cut along the negative real axis (principal
branches; on the cut the sign of ``s.imag``'s zero picks the side), and exact samplers of the
law and of its equilibrium residual (forward-recurrence) law, density :math:`\Phi(t)/\bar\tau`.

=============================  ===========================================================
:class:`Exponential`           mean m
:class:`MittagLeffler`         :math:`\Phi = E_\gamma(-(t/\tau)^\gamma)`, infinite mean
:class:`TemperedPowerLaw`      Mittag-Leffler density tempered by :math:`e^{-t/t_c}`
:class:`Gamma`                 shape k, mean m
:class:`Deterministic`         an atom at τ
:class:`Empirical`             the empirical law of measured times
:class:`TumblerBed`            the rotating bed of a partially filled drum (geometry)
=============================  ===========================================================

``law.delayed`` is True for laws with atoms or bounded support (Deterministic, Empirical,
TumblerBed): their transforms hold :math:`e^{-s\tau}` and grow to the left, so an inversion
contour that enters the left half-plane (Talbot) is not valid for them.

A law with a finite mean gives the memory kernel :math:`\hat K = D/(1 + k\hat\Phi(s))` of a
band tagged in equilibrium (:mod:`memdiff.kernels.renewal`).
"""

from __future__ import annotations

from .base import ResidenceLaw
from .base import layer_stay as layer_stay  # public (particles and exact use it) but not a law: outside __all__
from .powerlaw import MittagLeffler, TemperedPowerLaw
from .simple import Deterministic, Empirical, Exponential, Gamma
from .tumbler import TumblerBed

__all__ = [
    "ResidenceLaw",
    "Exponential",
    "MittagLeffler",
    "TemperedPowerLaw",
    "Gamma",
    "Deterministic",
    "Empirical",
    "TumblerBed",
]
