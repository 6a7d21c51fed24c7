"""What a convolution rule hands the solver: a *plan*, i.e. weights on the step grid.

With :math:`g^n` the face gradients at step n and
:math:`Q^n = \\int_{t_{n-1}}^{t_n} q\\,dt` the flux integrated over step n, every rule gives

.. math:: Q^n = -\\big(W_0\\,g^n + H^n\\big),

:math:`W_0` the implicit (local) weight that enters the tridiagonal matrix and
:math:`H^n` the history, a function of :math:`g^0 .. g^{n-1}`. Two kinds of history:

- :class:`ExponentialPlan` — a sum of exponentials, advanced recursively: O(M) per face and step;
- :class:`DirectPlan` — :math:`H^n = \\sum_{j=1}^{n-1} W_j g^{n-j} + s_n g^0`: O(n) per face and step.

A rule knows nothing about space; the solver knows nothing about kernels.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..kernels import MemoryKernel

__all__ = ["ConvolutionRule", "ExponentialPlan", "DirectPlan", "exponential_phi"]


def exponential_phi(rates: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Exact weights of a piecewise-linear g against :math:`e^{-a(t_n-s)}` over one step:

    .. math::

        \int_{t_{n-1}}^{t_n} e^{-a(t_n-s)} g(s)\,ds = \varphi_1 g^{n-1} + \varphi_0 g^n,\quad
        \varphi_0 = \Delta t\,\frac{u-1+e^{-u}}{u^2},\quad
        \varphi_1 = \Delta t\,\frac{1-(1+u)e^{-u}}{u^2},\quad u = a\Delta t,

    with Taylor series for small u (no cancellation). Beyond u = 700, where
    :math:`e^{-u} < 10^{-304}`, they are :math:`\varphi_0 = (1-1/u)/a` and
    :math:`\varphi_1 = (1/u)/a`, formed from the rate: finite and exact for any u, inf
    included (the exchange limit a dt → ∞, where :math:`\varphi_0 \to 1/a`).
    """
    rates = np.asarray(rates, dtype=float)
    with np.errstate(over="ignore"):  # u = inf is the limit, handled below
        u = rates * dt
    small = u < 0.1
    large = u > 700.0
    us = np.where(small, u, 0.0)
    ul = np.where(small | large, 1.0, u)
    # sum_k (-u)^k/(k+2)!  and  sum_k (-1)^k (k+1) u^k/(k+2)!, 12 terms: error < 0.1^12/14!
    phi0_s = np.zeros_like(u)
    phi1_s = np.zeros_like(u)
    fact = 2.0
    for k in range(12):
        term = (-us) ** k / fact
        phi0_s += term
        phi1_s += (k + 1) * term
        fact *= k + 3
    e = np.exp(-ul)
    phi0_l = (ul - 1.0 + e) / ul**2
    phi1_l = (1.0 - (1.0 + ul) * e) / ul**2
    mid0 = dt * np.where(small, phi0_s, phi0_l)
    mid1 = dt * np.where(small, phi1_s, phi1_l)
    if not np.any(large):
        return mid0, mid1
    inv_u = 1.0 / np.where(large, u, 1.0)
    a = np.where(large, rates, 1.0)
    return np.where(large, (1.0 - inv_u) / a, mid0), np.where(large, inv_u / a, mid1)


@dataclass(frozen=True)
class ExponentialPlan:
    r"""An exact exponential-sum history: :math:`q = -[D_\text{loc} g + \sum_i w_i H_i]`,
    :math:`H_i' = g - a_i H_i`, with g piecewise linear in time and integrated exactly
    against each exponential, for any step size (:func:`exponential_phi` gives the weights;
    the compiled loop recomputes them whenever the step changes). The solver combines it
    with an L-stable second-order time integrator (variable-step BDF2 in the flux).
    """

    dt: float
    local: float
    weights: np.ndarray
    rates: np.ndarray

    @property
    def n_modes(self) -> int:
        return self.weights.size

    @property
    def stiffest_rate(self) -> float:
        """The largest memory rate :math:`a_i` (0 without memory)."""
        return float(np.max(self.rates)) if self.n_modes else 0.0


@dataclass(frozen=True)
class DirectPlan:
    r"""Direct-sum history :math:`H^n = \sum_{j=1}^{n-1} W_j g^{n-j} + s_n g^0`.

    ``W`` and ``s`` have length ``n_steps + 1``; ``W[0]`` is the implicit weight, ``s[0]``
    unused. The step is :math:`\delta^n = \ell\,\delta^{n-1} - \nabla\cdot Q^n` with
    ``lag`` ℓ (0 for GL and L1, 1/3 for the BDF2 product rule); ``start``, if set, is the
    plan of step 1 (its ``W[0]`` and ``s[1]``), e.g. a backward-Euler step before BDF2.
    """

    dt: float
    W: np.ndarray
    s: np.ndarray
    lag: float = 0.0
    start: "DirectPlan | None" = None

    @property
    def implicit_weight(self) -> float:
        return float(self.W[0])


class ConvolutionRule(ABC):
    """A way of applying a kernel on the step grid. Subclass, then register in
    :mod:`memdiff.quadrature`."""

    name: ClassVar[str]
    #: observed order in Δt for smooth-in-time solutions (documentation; tests measure it)
    order: ClassVar[str]

    @classmethod
    @abstractmethod
    def supports(cls, kernel: MemoryKernel) -> bool:
        """Whether this rule can apply ``kernel``."""

    @classmethod
    @abstractmethod
    def plan(cls, kernel: MemoryKernel, dt: float, n_steps: int) -> ExponentialPlan | DirectPlan:
        """Weights for ``n_steps`` steps of size ``dt``."""
