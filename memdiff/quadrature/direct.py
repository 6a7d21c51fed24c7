"""Direct-sum rules: Grünwald-Letnikov and L1 for the power law, product trapezoid for any
integrable kernel. History cost O(n) per face and step; the numba loop is the reference."""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy import integrate

from .. import _backend
from .._stack import caller_stacklevel
from ..kernels import MemoryKernel
from .base import ConvolutionRule, DirectPlan, exponential_phi

__all__ = ["GrunwaldLetnikov", "L1", "ProductTrapezoid", "gl_weights", "l1_weights"]

def gl_weights(order: float, n: int) -> np.ndarray:
    r"""Grünwald-Letnikov weights :math:`\omega_j = (1 - (\gamma+1)/j)\,\omega_{j-1}`, :math:`\omega_0 = 1`,
    j = 0 .. n: the coefficients of :math:`(1-\zeta)^\gamma`."""
    j = np.arange(1, n + 1, dtype=float)
    return np.concatenate([[1.0], np.cumprod(1.0 - (order + 1.0) / j)])


def l1_weights(alpha: float, n: int) -> np.ndarray:
    r"""L1 weights :math:`b_j = (j+1)^{1-\alpha} - j^{1-\alpha}`, j = 0 .. n (positive, decreasing)."""
    j = np.arange(n + 1, dtype=float)
    return (j + 1.0) ** (1.0 - alpha) - j ** (1.0 - alpha)


class _RiemannLiouvilleRule(ConvolutionRule):
    @classmethod
    def supports(cls, kernel: MemoryKernel) -> bool:
        return kernel.riemann_liouville is not None


class GrunwaldLetnikov(_RiemannLiouvilleRule):
    r"""Grünwald-Letnikov for :math:`q = -D_\alpha\,{}_0\mathcal D^{\gamma}_t g`, γ = 1-α, first order.

    GL is applied to :math:`g - g(0)`; the RL derivative of :math:`g(0)H(t)`,
    :math:`g(0)t^{-\gamma}/\Gamma(1-\gamma)`, is integrated exactly over each step.
    Plain GL on g would carry an O(Δt^α) error from the start-up singularity.

    .. math::

        Q^n = -D_\alpha\Delta t^\alpha\sum_{j=0}^{n}\omega_j\,(g^{n-j}-g^0)
              - D_\alpha g^0\,\frac{t_n^\alpha - t_{n-1}^\alpha}{\Gamma(1+\alpha)}.
    """

    name = "gl"
    order = "1"
    #: below this α, :meth:`plan` warns (RuntimeWarning) and suggests ``l1`` or ``soe``
    small_alpha = 0.1

    @classmethod
    def plan(cls, kernel: MemoryKernel, dt: float, n_steps: int) -> DirectPlan:
        """Weights for ``n_steps`` steps of size ``dt``.

        Warns (:class:`RuntimeWarning`) for α < :attr:`small_alpha`. GL stays first
        order there (measured 1.02-1.11 at α = 0.02-0.1, tests/test_extremes.py), but
        its error constant grows as α → 0 while L1's shrinks (L1 is exact at α = 0):
        at equal steps GL's error was 6-7× L1's on cos(πz) data and 11-14× on the band
        at α = 0.03-0.05, 3-4× and 6-8× at α = 0.1, and about 1× or less from α ≈ 0.3 up.
        """
        rl = kernel.riemann_liouville
        a = rl.alpha
        if a < cls.small_alpha:
            warnings.warn(
                f"scheme 'gl' with alpha={a:g} < {cls.small_alpha:g}: Grünwald-Letnikov stays first "
                "order, but as alpha -> 0 its error constant grows while L1's vanishes; measured at "
                "alpha = 0.05, its error is 6-11x that of 'l1' at the same dt, at early and final "
                "times alike. Use scheme='l1', or 'soe' on a graded "
                "memdiff.TimeGrid.graded(...), at the same cost or less.",
                RuntimeWarning,
                stacklevel=caller_stacklevel(),
            )
        scale = rl.D_alpha * dt**a
        omega = gl_weights(1.0 - a, n_steps)
        n = np.arange(n_steps + 1, dtype=float)
        s = np.zeros(n_steps + 1)
        partial = np.cumsum(omega)  # partial[m] = sum_{j<=m} omega_j
        s[1:] = scale * ((n[1:] ** a - (n[1:] - 1.0) ** a) / math.gamma(1.0 + a) - partial[:-1])
        return DirectPlan(dt=dt, W=scale * omega, s=s)


class L1(_RiemannLiouvilleRule):
    r"""The L1 scheme for the equivalent Caputo form :math:`{}^C\!D^\alpha_t c = D_\alpha\partial_z^2 c`,

    .. math:: \frac{\Delta t^{-\alpha}}{\Gamma(2-\alpha)}\sum_{j=0}^{n-1} b_j\,(c^{n-j}-c^{n-j-1})
              = D_\alpha\,\partial_z^2 c^n,

    recast in flux form by inverting the convolution: :math:`W(\zeta) = \Gamma(2-\alpha)\Delta t^\alpha
    D_\alpha / b(\zeta)`. The history is then :math:`\sum_{j\ge1} W_j g^{n-j}` (no g^0 term,
    :math:`W_j \le 0`). Order 2-α for solutions smooth in time; first order at fixed t for
    the usual non-smooth data (a t^α singularity at 0).
    """

    name = "l1"
    order = "2-alpha (smooth in time); 1 (non-smooth data, fixed t)"

    @classmethod
    def plan(cls, kernel: MemoryKernel, dt: float, n_steps: int, *, backend=None) -> DirectPlan:
        """``backend`` runs the O(n²) series inversion (compiled by default, see :mod:`memdiff._backend`)."""
        rl = kernel.riemann_liouville
        b = l1_weights(rl.alpha, n_steps)
        W = math.gamma(2.0 - rl.alpha) * dt**rl.alpha * rl.D_alpha * _backend.get(backend).reciprocal_series(b)
        return DirectPlan(dt=dt, W=W, s=np.zeros(n_steps + 1))


class ProductTrapezoid(ConvolutionRule):
    r"""Product-trapezoid quadrature for any kernel with an integrable regular part.

    g is piecewise linear in time; each hat function is integrated exactly against
    K (Gauss-Legendre per step, adaptive quadrature on the first step where K may
    be weakly singular): :math:`q^n = -[D_\text{loc} g^n + \sum_{j=0}^{n} \kappa_j g^{n-j}]`.
    Time stepping is BDF2 (L-stable, second order) after one backward-Euler step:
    :math:`\delta^n = \tfrac13\delta^{n-1} - \tfrac23\Delta t\,\nabla\cdot q^n`. O(N²) work.

    On non-smooth data with stiff modes (dt >> dz²/D) the single backward-Euler
    start leaves a first-order error in the part of those modes that the memory
    keeps; it decays on the memory's slow time scale. The ``"exponential"`` rule
    resolves that start with geometric sub-steps; use it when the kernel has an
    exponential sum.
    """

    name = "product"
    order = "2"
    _GAUSS_POINTS = 10

    @classmethod
    def supports(cls, kernel: MemoryKernel) -> bool:
        return kernel.integrable

    @classmethod
    def hat_integrals(cls, kernel: MemoryKernel, dt: float, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
        r"""``(kappa, kappa_end)``: :math:`\kappa_j = \int K\,\phi_j` for the hat :math:`\phi_j` at lag j
        (half hat at j = 0) and :math:`\kappa^{end}_n = \int_{t_{n-1}}^{t_n} K(\tau)(\tau-t_{n-1})/\Delta t\,d\tau`.

        For a kernel with an exponential sum they are exact: each exponential against a hat is
        :func:`~memdiff.quadrature.exponential_phi` times :math:`e^{-a j\Delta t}`. Quadrature
        would miss a memory much shorter than the step (Jeffreys with k·dt >> 1, whose spike
        at 0 holds the whole memory; measured: k >= 1e8 lost it, a 34% error on cos data).
        """
        es = kernel.exponential_sum()
        if es is not None and es.weights.size:
            phi0, phi1 = exponential_phi(es.rates, dt)
            with np.errstate(under="ignore", over="ignore"):  # a lag times a rate beyond the double range: e^-inf = 0
                decay = np.exp(-np.multiply.outer(dt * np.arange(n_steps, dtype=float), es.rates))
            rising = decay @ (es.weights * phi1)
            falling = decay @ (es.weights * phi0)
            return cls._assemble(rising, falling, n_steps)
        x, w = leggauss(cls._GAUSS_POINTS)
        u = 0.5 * (x + 1.0)  # nodes on [0, 1]
        w = 0.5 * w
        j = np.arange(n_steps, dtype=float)[:, None]
        K = np.asarray(kernel.regular(dt * (j + u[None, :])), dtype=float)
        rising = dt * (K * u) @ w  # int over [j dt, (j+1) dt] of K (tau - j dt)/dt
        falling = dt * (K * (1.0 - u)) @ w
        f = lambda tau, lin: float(kernel.regular(np.array(tau))) * (tau / dt if lin else 1.0 - tau / dt)
        rising[0] = integrate.quad(f, 0.0, dt, args=(True,), epsabs=0.0, epsrel=1e-13, limit=200)[0]
        falling[0] = integrate.quad(f, 0.0, dt, args=(False,), epsabs=0.0, epsrel=1e-13, limit=200)[0]
        return cls._assemble(rising, falling, n_steps)

    @staticmethod
    def _assemble(rising, falling, n_steps):
        kappa = np.zeros(n_steps + 1)
        kappa[0] = falling[0]
        kappa[1:n_steps] = rising[:-1] + falling[1:]
        kappa[n_steps] = rising[-1] if n_steps > 0 else 0.0
        kappa_end = np.concatenate([[0.0], rising])
        return kappa, kappa_end

    @classmethod
    def plan(cls, kernel: MemoryKernel, dt: float, n_steps: int) -> DirectPlan:
        D = float(kernel.local_diffusivity)
        kappa, kappa_end = cls.hat_integrals(kernel, dt, n_steps)
        W = kappa.copy()
        W[0] += D
        w = 2.0 * dt / 3.0
        start = DirectPlan(dt=dt, W=dt * W[:2], s=dt * kappa_end[:2])
        return DirectPlan(dt=dt, W=w * W, s=w * kappa_end, lag=1.0 / 3.0, start=start)
