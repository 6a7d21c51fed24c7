"""Physical parameters of a partially filled rotating tumbler, and the
dimensionless numbers of the memory-diffusion models built on them.

All quantities are SI. The formulas are those of the paper (Christov & Stone);
equation labels are given in the docstrings. Where the paper's own reasoning
gives a different number than the printed formula (Eq. (9) (``k``), and the
expression it quotes for Da), the printed formula is the one implemented and the
alternative is exposed under a separate, labelled name; see
``docs/paper-notes.md``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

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

        \beta = \frac{\delta_0}{2\phi R - \delta_0}\quad(\text{Eq. (8)}),\qquad
        k = \frac{\omega}{\pi}\,\phi\left(\frac{\delta_0}{R}\right)^{-1}\quad(\text{Eq. (9)}),

    :math:`\mathrm{Da} = D/(kL^2)`, the long-time diffusivity :math:`D_F = D\beta/(1+\beta)`
    [m²/s] and its ratio to D, ``D_F_ratio`` :math:`= \beta/(1+\beta)`.

    A drum known by its rates rather than its geometry is built with :meth:`from_rates`;
    its geometric fields are then None.

    Examples
    --------
    >>> p = TumblerParameters.khan_morris_2005()
    >>> round(p.beta, 6)
    0.111111
    """

    R: float | None
    L: float
    omega: float | None
    phi: float | None
    delta0: float | None
    D: float
    #: k [1/s] and beta given directly (:meth:`from_rates`) instead of through the geometry
    _k: float | None = field(default=None, repr=False)
    _beta: float | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        geometry = ("R", "omega", "phi", "delta0")
        if self._k is not None or self._beta is not None:
            given = [name for name in geometry if getattr(self, name) is not None]
            if given:
                raise ValueError(f"{given[0]}: a tumbler given by its rates (from_rates) has no geometry, got {given[0]}="
                                 f"{getattr(self, given[0])!r}")
            for name in ("L", "D", "_k", "_beta"):
                object.__setattr__(self, name, _validate.positive(name.lstrip("_"), getattr(self, name)))
            self._check_derived()
            return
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
        self._check_derived()

    def _check_derived(self) -> None:
        """Every number of :meth:`summary` must be a finite normal double (in [2.2e-308, 1.8e308]):
        ``R = 1e308, L = 1e-308`` gave a subnormal beta, k = inf and Da = nan, ``L = 1e200`` and
        ``1e-200`` an OverflowError and a ZeroDivisionError. A ValueError names the inputs that
        number comes from, their values, the number and its formula."""
        for key, value in self.summary(checked=False).items():
            name = key.split(" [")[0]
            formula, inputs = _DERIVED[name]
            if isinstance(value, float) and sys.float_info.min <= value <= sys.float_info.max:
                continue
            if isinstance(value, float):
                got = f"{value:.4g}"
            else:
                got = f"{formula} {'overflows' if value is OverflowError else 'divides by zero'}"
            names = [n for n in ("R", "L", "omega", "phi", "delta0", "D", "k", "beta") if n in self._inputs(inputs)]
            given = ", ".join(f"{n} = {getattr(self, n if n not in ('k', 'beta') else '_' + n):g}" for n in names)
            raise ValueError(f"the inputs {given} give {key} = {got}{'' if got.startswith(formula) else f' ({formula})'}, "
                             f"not a finite number in [2.2e-308, 1.8e+308] (a normal double); rescale the units")

    def _inputs(self, inputs: tuple[str, ...]) -> set[str]:
        """``inputs`` with k and beta replaced by the geometry they come from (a geometric drum)."""
        out = set(inputs)
        if self.from_geometry:
            if "beta" in out:
                out |= {"delta0", "phi", "R"}
            if "k" in out:
                out |= {"omega", "phi", "R", "delta0"}
            out -= {"k", "beta"}
        return out

    @classmethod
    def from_rates(cls, D, k, beta, L) -> "TumblerParameters":
        """A tumbler known by its rates, not its geometry.

        Parameters
        ----------
        D : float
            Axial diffusivity in the flowing layer [m²/s], > 0.
        k : float
            Exchange rate flowing layer → bed [1/s], > 0.
        beta : float
            Partition ratio (flowing/bed grains in equilibrium), > 0.
        L : float
            Axial half-length [m], > 0.

        The derived numbers (``Da``, ``D_F``, the time scales, :meth:`jeffreys`) are those of the
        geometric constructor; the geometric fields (``R``, ``omega``, ``phi``, ``delta0``) are
        None and the numbers that need them (``rotation_period``, ``k_flux_balance``,
        ``Da_as_quoted``) raise ``ValueError``.

        Examples
        --------
        >>> p = TumblerParameters.from_rates(D=1e-6, k=200.0, beta=1/9, L=0.3)
        >>> round(p.relaxation_time * 1e3, 3)   # 1/(k(1+beta)) in ms
        4.5
        """
        return cls(R=None, L=L, omega=None, phi=None, delta0=None, D=D, _k=k, _beta=beta)

    @property
    def from_geometry(self) -> bool:
        """True when built from the drum's geometry, False when from its rates (:meth:`from_rates`)."""
        return self._k is None

    def _geometry(self, what: str) -> None:
        if not self.from_geometry:
            raise ValueError(f"{what} needs the drum's geometry (R, omega, phi, delta0); this tumbler was given by its "
                             "rates (TumblerParameters.from_rates)")

    def __repr__(self) -> str:
        if self.from_geometry:
            return (f"TumblerParameters(R={self.R!r}, L={self.L!r}, omega={self.omega!r}, phi={self.phi!r}, "
                    f"delta0={self.delta0!r}, D={self.D!r})")
        return f"TumblerParameters.from_rates(D={self.D!r}, k={self._k!r}, beta={self._beta!r}, L={self.L!r})"

    def jeffreys(self):
        """The Jeffreys kernel of this drum in SI units: ``kernels.Jeffreys(D, k, beta)`` (m²/s, 1/s).

        With it, :func:`memdiff.analysis.apparent_exponent` and :func:`memdiff.analysis.msd_kernel`
        take times in seconds and ``L`` in metres.
        """
        from .kernels import Jeffreys

        return Jeffreys(D=self.D, k=self.k, beta=self.beta)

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
        r"""Partition ratio :math:`\beta = \delta_0/(2\phi R - \delta_0)` (Eq. (8) (``beta``), exact form)."""
        if not self.from_geometry:
            return self._beta
        return self.delta0 / (2.0 * self.phi * self.R - self.delta0)

    @property
    def k(self) -> float:
        r"""Exchange rate [1/s], :math:`k = (\omega/\pi)\,\phi\,(\delta_0/R)^{-1}` (Eq. (9) (``k``) as published)."""
        if not self.from_geometry:
            return self._k
        return self.omega / math.pi * self.phi * self.R / self.delta0

    @property
    def k_flux_balance(self) -> float:
        r"""Exchange rate [1/s] from redoing the paper's flux balance: :math:`2k`.

        The filled area over the half period is :math:`A/(\pi/\omega) = \omega\phi R^2`,
        not :math:`\tfrac12\omega\phi R^2`, so equating it to
        :math:`\tfrac12\pi\delta_0 R k` gives twice Eq. (9) (``k``). Not used by default.
        """
        return 2.0 * self.k

    @property
    def Da(self) -> float:
        r"""Damköhler-like number :math:`\mathrm{Da} = D/(kL^2)` with :math:`k` from Eq. (9) (``k``)."""
        return self.D / (self.k * self.L**2)

    @property
    def Da_as_quoted(self) -> float:
        r""":math:`\pi\delta_0 D/(\omega R L^2)`, the expression the paper prints beside Da.

        It equals ``phi * Da``: the printed expression drops the fill fraction.
        """
        self._geometry("Da_as_quoted")
        return math.pi * self.delta0 * self.D / (self.omega * self.R * self.L**2)

    @property
    def D_F(self) -> float:
        r"""Long-time (Fickian-limit) diffusivity :math:`D_F = D\beta/(1+\beta)` [m²/s]: the MSD of
        all tagged grains is :math:`2D_F t`."""
        return self.D * self.D_F_ratio

    @property
    def D_F_ratio(self) -> float:
        r"""The dimensionless ratio :math:`D_F/D = \beta/(1+\beta)`: the long-time diffusivity in
        the units of Eq. ``cd_single_eq_nd1`` (D = 1)."""
        return self.beta / (1.0 + self.beta)

    @property
    def D_effective(self) -> float:
        """The same as :attr:`D_F` [m²/s] (an older name)."""
        return self.D_F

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
        self._geometry("rotation_period")
        return 2.0 * math.pi / self.omega

    def to_dimensionless_time(self, t):
        """``T = t D / L**2`` (the time of Eq. (10) (``cd_single_eq_nd1``))."""
        return t / self.diffusion_time

    def to_dimensional_time(self, T):
        """``t = T L**2 / D`` [s]."""
        return T * self.diffusion_time

    def summary(self, *, checked: bool = True) -> dict[str, float]:
        """Name with its unit → value of the derived numbers, in the order a report lists them
        (``[-]`` marks a dimensionless number). A tumbler given by its rates lists only those
        that do not need the geometry. (``checked=False``, for the construction's own check: a
        number that overflows or divides by zero is given as that exception class.)"""
        names = {
            "beta [-]": "beta",
            "k [1/s]": "k",
            "Da [-]": "Da",
            "D_F [m^2/s]": "D_F",
            "D_F/D [-]": "D_F_ratio",
            "L^2/D [s]": "diffusion_time",
            "1/k [s]": "exchange_time",
            "1/(k(1+beta)) [s]": "relaxation_time",
        }
        if self.from_geometry:
            names.update({
                "2pi/omega [s]": "rotation_period",
                "k_flux_balance [1/s]": "k_flux_balance",
                "Da_as_quoted [-]": "Da_as_quoted",
            })
        if checked:
            return {key: getattr(self, attr) for key, attr in names.items()}
        out = {}
        for key, attr in names.items():
            try:
                out[key] = float(getattr(self, attr))
            except (OverflowError, ZeroDivisionError) as exc:
                out[key] = type(exc)
        return out


#: each derived number of :meth:`TumblerParameters.summary`: its formula and the inputs it uses
_DERIVED = {
    "beta": ("delta0/(2 phi R - delta0)", ("beta",)),
    "k": ("omega/pi phi R/delta0", ("k",)),
    "Da": ("D/(k L^2)", ("D", "k", "L")),
    "D_F": ("D beta/(1+beta)", ("D", "beta")),
    "D_F/D": ("beta/(1+beta)", ("beta",)),
    "L^2/D": ("L^2/D", ("L", "D")),
    "1/k": ("1/k", ("k",)),
    "1/(k(1+beta))": ("1/(k(1+beta))", ("k", "beta")),
    "2pi/omega": ("2 pi/omega", ("omega",)),
    "k_flux_balance": ("2k", ("k",)),
    "Da_as_quoted": ("pi delta0 D/(omega R L^2)", ("delta0", "D", "omega", "R", "L")),
}
