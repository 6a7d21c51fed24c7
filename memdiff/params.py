"""Physical parameters of a partially filled rotating tumbler, and the
dimensionless numbers of the memory-diffusion models built on them.

All quantities are SI. The formulas are those of the paper (Christov & Stone);
equation labels are given in the docstrings. Where the paper's own reasoning
gives a different number than the printed formula (Eq. ``k``, and the
expression it quotes for Da), the printed formula is the one implemented and the
alternative is exposed under a separate, labelled name; see
``docs/paper-notes.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import _validate

__all__ = ["TumblerParameters"]


@dataclass(frozen=True)
class TumblerParameters:
    r"""A tumbler of radius ``R`` and half-length ``L`` rotating at ``omega``.

    Parameters
    ----------
    R : float
        Drum radius [m], > 0.
    L : float
        Axial *half*-length [m], > 0; the drum spans ``z`` in ``[-L, L]``.
    omega : float
        Angular velocity [rad/s], > 0.
    phi : float
        Fill fraction, in (0, 1].
    delta0 : float
        Maximal depth of the flowing layer [m], with ``0 < delta0 < 2 phi R``.
    D : float
        Axial diffusivity of grains in the flowing layer [m²/s], > 0.

    Notes
    -----
    .. math::

        \beta = \frac{\delta_0}{2\phi R - \delta_0}\quad(\text{Eq. beta}),\qquad
        k = \frac{\omega}{\pi}\,\phi\left(\frac{\delta_0}{R}\right)^{-1}\quad(\text{Eq. k}),

    :math:`\mathrm{Da} = D/(kL^2)` and :math:`D_F = \beta/(1+\beta)`.

    Examples
    --------
    >>> p = TumblerParameters.khan_morris_2005()
    >>> round(p.beta, 6)
    0.111111
    """

    R: float
    L: float
    omega: float
    phi: float
    delta0: float
    D: float

    def __post_init__(self) -> None:
        for name in ("R", "L", "omega", "delta0", "D"):
            object.__setattr__(self, name, _validate.positive(name, getattr(self, name)))
        object.__setattr__(
            self, "phi", _validate.in_interval("phi", self.phi, 0.0, 1.0, closed="right")
        )
        limit = 2.0 * self.phi * self.R
        if not self.delta0 < limit:
            raise ValueError(
                f"delta0 must be < 2*phi*R = {limit:g} (the flowing layer must be thinner "
                f"than the bed), got {self.delta0!r}"
            )

    @classmethod
    def khan_morris_2005(cls) -> "TumblerParameters":
        """The paper's example (its reference km05).

        R = 14.25 mm, 2L = 600 mm, ω = 0.62 rev/s, δ₀/R = 0.1, D = 1 mm²/s.
        The fill fraction φ = 0.5 is an *assumption*: the paper uses a half-full
        tumbler for β = 1/9 but does not state φ for this example.
        """
        R = 14.25e-3
        return cls(R=R, L=0.300, omega=0.62 * 2.0 * math.pi, phi=0.5, delta0=0.1 * R, D=1.0e-6)

    @property
    def beta(self) -> float:
        r"""Partition ratio :math:`\beta = \delta_0/(2\phi R - \delta_0)` (Eq. ``beta``, exact form)."""
        return self.delta0 / (2.0 * self.phi * self.R - self.delta0)

    @property
    def k(self) -> float:
        r"""Exchange rate [1/s], :math:`k = (\omega/\pi)\,\phi\,(\delta_0/R)^{-1}` (Eq. ``k`` as published)."""
        return self.omega / math.pi * self.phi * self.R / self.delta0

    @property
    def k_flux_balance(self) -> float:
        r"""Exchange rate [1/s] from redoing the paper's flux balance: :math:`2k`.

        The filled area over the half period is :math:`A/(\pi/\omega) = \omega\phi R^2`,
        not :math:`\tfrac12\omega\phi R^2`, so equating it to
        :math:`\tfrac12\pi\delta_0 R k` gives twice Eq. ``k``. Not used by default.
        """
        return 2.0 * self.k

    @property
    def Da(self) -> float:
        r"""Damköhler-like number :math:`\mathrm{Da} = D/(kL^2)` with :math:`k` from Eq. ``k``."""
        return self.D / (self.k * self.L**2)

    @property
    def Da_as_quoted(self) -> float:
        r""":math:`\pi\delta_0 D/(\omega R L^2)`, the expression the paper prints beside Da.

        It equals ``phi * Da``: the printed expression drops the fill fraction.
        """
        return math.pi * self.delta0 * self.D / (self.omega * self.R * self.L**2)

    @property
    def D_F(self) -> float:
        r"""Dimensionless Fickian-limit diffusivity :math:`D_F = \beta/(1+\beta)`."""
        return self.beta / (1.0 + self.beta)

    @property
    def D_effective(self) -> float:
        """Dimensional long-time (Fickian-limit) diffusivity ``D * D_F`` [m²/s]."""
        return self.D * self.D_F

    @property
    def diffusion_time(self) -> float:
        """Axial diffusion time ``L**2 / D`` [s]: the unit of dimensionless time T."""
        return self.L**2 / self.D

    @property
    def exchange_time(self) -> float:
        """Flowing-layer/bed exchange time ``1/k`` [s]."""
        return 1.0 / self.k

    @property
    def relaxation_time(self) -> float:
        """Memory (relaxation) time of the Jeffreys kernel ``1/(k(1+beta))`` [s]."""
        return 1.0 / (self.k * (1.0 + self.beta))

    @property
    def rotation_period(self) -> float:
        """Time of one revolution ``2 pi / omega`` [s]."""
        return 2.0 * math.pi / self.omega

    def to_dimensionless_time(self, t):
        """``T = t D / L**2`` (the time of Eq. ``cd_single_eq_nd1``)."""
        return t / self.diffusion_time

    def to_dimensional_time(self, T):
        """``t = T L**2 / D`` [s]."""
        return T * self.diffusion_time

    def summary(self) -> dict[str, float]:
        """Name → value of the derived numbers, in the order a report lists them."""
        return {
            "beta": self.beta,
            "k [1/s]": self.k,
            "Da": self.Da,
            "D_F": self.D_F,
            "D_effective [m^2/s]": self.D_effective,
            "L^2/D [s]": self.diffusion_time,
            "1/k [s]": self.exchange_time,
            "1/(k(1+beta)) [s]": self.relaxation_time,
            "2pi/omega [s]": self.rotation_period,
            "k_flux_balance [1/s]": self.k_flux_balance,
            "Da_as_quoted": self.Da_as_quoted,
        }
