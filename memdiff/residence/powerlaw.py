"""Power-law bed laws: :class:`MittagLeffler` (infinite mean) and :class:`TemperedPowerLaw`, with the
exponential-mixture envelope (``_Mixture``) behind the latter's exact samplers and survival rule."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np

from .. import _validate
from ._complex import gauss, log, log1p, pow1p_minus1_over
from .base import ResidenceLaw


# -- Mittag-Leffler and its tempered form -----------------------------------------------


def _mittag_leffler(z, alpha, beta=1.0):
    # memdiff.exact imports the kernels, which import this module: imported when first needed
    from ..exact._mittag_leffler import mittag_leffler

    return mittag_leffler(z, alpha, beta)


def _check_order(gamma) -> float:
    return _validate.in_interval("gamma", gamma, 0.0, 1.0)


@dataclass(frozen=True)
class MittagLeffler(ResidenceLaw):
    r"""Mittag-Leffler stays (fractal mobile–immobile model, Schumer et al. 2003): infinite mean.

    .. math::

        \Phi(t) = E_\gamma(-(t/\tau)^\gamma),\qquad
        \psi(t) = \frac{t^{\gamma-1}}{\tau^\gamma}E_{\gamma,\gamma}(-(t/\tau)^\gamma),\qquad
        \hat\Phi(s) = \frac{s^{\gamma-1}}{s^\gamma + \tau^{-\gamma}}
                    = \frac{\tau}{z + z^{1-\gamma}},\quad z = s\tau,\qquad
        \hat\psi(s) = \frac{1}{1 + z^\gamma}.

    No equilibrium exists (the grains age): :meth:`sample_residual` and :meth:`laplace_residual`
    raise; start all grains mobile. Draws (Kozubowski; Fulger, Scalas & Germano 2008, as
    :func:`memdiff.particles.ctrw`):
    :math:`T = -\tau\ln U\,(\sin\gamma\pi(1-V)/\sin\gamma\pi V)^{1/\gamma}`, U, V uniform on (0, 1].

    Parameters
    ----------
    gamma : float
        Order, in (0, 1).
    tau : float
        Time scale > 0.
    """

    completely_monotone: ClassVar[bool] = True

    gamma: float
    tau: float

    def __post_init__(self):
        object.__setattr__(self, "gamma", _check_order(self.gamma))
        object.__setattr__(self, "tau", _validate.positive("tau", self.tau))

    @property
    def mean(self) -> float:
        return math.inf

    def _survival(self, t):
        return np.clip(_mittag_leffler(-((t / self.tau) ** self.gamma), self.gamma), 0.0, 1.0)

    def _pdf(self, t):
        g = self.gamma
        with np.errstate(divide="ignore"):
            lead = t ** (g - 1.0) / self.tau**g
        return lead * _mittag_leffler(-((t / self.tau) ** g), g, g)

    def _laplace_survival(self, s):
        z = s * self.tau
        return self.tau / (z + np.exp((1.0 - self.gamma) * log(z)))

    def _laplace_pdf(self, s):
        return 1.0 / (1.0 + np.exp(self.gamma * log(s * self.tau)))

    def _sample(self, n, rng):
        u = 1.0 - rng.random(n)
        v = 1.0 - rng.random(n)
        g_pi = self.gamma * math.pi
        return -self.tau * np.log(u) * (np.sin(g_pi * (1.0 - v)) / np.sin(g_pi * v)) ** (1.0 / self.gamma)


@dataclass(frozen=True)
class TemperedPowerLaw(ResidenceLaw):
    r"""The Mittag-Leffler density tempered by :math:`e^{-\lambda t}`, λ = 1/cutoff: power-law
    (fractional) memory below the cutoff, a finite mean.

    .. math::

        \psi(t) = \frac{e^{-\lambda t}\psi_\text{ML}(t)}{\hat\psi_\text{ML}(\lambda)},\quad
        \hat\psi_\text{ML}(s) = \frac{1}{1 + (\tau s)^\gamma},\qquad
        \hat\psi(s) = \frac{\hat\psi_\text{ML}(s + \lambda)}{\hat\psi_\text{ML}(\lambda)}
                    = \frac{1 + x}{1 + x(1 + z)^\gamma},\quad x = (\tau\lambda)^\gamma,\ z = s/\lambda,

    .. math::

        \hat\Phi(s) = \frac{1 - \hat\psi(s)}{s}
                    = \frac{x}{\lambda}\,\frac{((1+z)^\gamma - 1)/z}{1 + x(1+z)^\gamma},\qquad
        \bar\tau = \hat\Phi(0) = \frac{\gamma x}{\lambda(1 + x)}
                 = \frac{\gamma\tau^\gamma\lambda^{\gamma-1}}{1 + (\tau\lambda)^\gamma}

    (cut along s < -λ).

    **Mixture of exponentials.** :math:`\Phi_\text{ML}(t) = E_R[e^{-Rt}]` with
    :math:`\rho = \tau R` of density :math:`\frac{\sin\gamma\pi}{\pi}\rho^{\gamma-1}/D(\rho^\gamma)`,
    :math:`D(u) = u^2 + 2u\cos\gamma\pi + 1`. Writing R = λy, every part of the law is a mixture
    over y > 0 of exponentials of rate λ(1 + y), with the weights

    .. math::

        f_k(y) = \frac{y^\gamma}{(1+y)^k\,D(xy^\gamma)},\qquad
        \int_0^\infty f_1 = \frac{\pi}{x(1+x)\sin\gamma\pi},\quad
        \int_0^\infty f_2 = \frac{\gamma\pi}{(1+x)^2\sin\gamma\pi}:

    :math:`\Phi(t) = \int f_1(y)e^{-\lambda(1+y)t}dy/\!\int f_1` (k = 1: the law; T = E/(λ(1+y)),
    E exponential) and :math:`\Phi(t)/\bar\tau = \int f_2(y)\,\lambda(1+y)e^{-\lambda(1+y)t}dy/\!\int f_2`
    (k = 2: the residual law; the length-biased draw is :math:`G_2/(\lambda(1+y))`, :math:`G_2` a
    Gamma(2) variate, times U).

    **Samplers** (exact): y is drawn from :math:`f_k` by rejection from a piecewise envelope on
    about 900 pieces of y (a geometric grid in y and in :math:`u = xy^\gamma`, refined around the
    peak of 1/D at :math:`u = -\cos\gamma\pi` when γ > 1/2): on each piece the proposal is
    :math:`\propto y^p` (p = γ below y = 1, γ − k above, −γ − k on the last, infinite piece,
    drawn by its closed-form inverse CDF) and the bound is the product of the maxima of
    :math:`f_k/y^p`'s two monotone or unimodal factors there. The acceptance rate,
    :math:`\int f_k/\!\int\text{envelope}`, is known in closed form (``acceptance``) and is above
    0.8 over γ in [0.05, 0.99] and cutoff/τ in [1e-6, 1e8] (tests). Equivalent to drawing R from the
    Mittag-Leffler mixture and accepting it with probability R/(R+λ) (k = 1), without that
    scheme's acceptance rate 1/(1 + x), which vanishes for cutoffs short against τ.

    **Survival in time** is the k = 1 mixture integral, by a fixed Gauss–Legendre rule (8 nodes
    per envelope piece, in the variable :math:`y^{p+1}` that absorbs the proposal): about
    7000 nodes; against :math:`\int_t^\infty\psi` by adaptive quadrature the relative error is
    1e-16 to 1e-13 (measured for γ from 0.05 to 0.99, t from 1e-6 τ to 200 cutoffs; 1e-11 at
    γ = 0.99 and t = 10 cutoffs, where the reference quadrature reports trouble), and the rule's
    sum at t = 0 is 1 to 3e-15 (tests). The density uses :func:`memdiff.exact.mittag_leffler`.

    Parameters
    ----------
    gamma : float
        Order, in (0, 1).
    tau : float
        Mittag-Leffler time scale > 0.
    cutoff : float
        Tempering time 1/λ > 0.
    """

    completely_monotone: ClassVar[bool] = True

    gamma: float
    tau: float
    cutoff: float

    def __post_init__(self):
        object.__setattr__(self, "gamma", _check_order(self.gamma))
        object.__setattr__(self, "tau", _validate.positive("tau", self.tau))
        object.__setattr__(self, "cutoff", _validate.positive("cutoff", self.cutoff))
        x = (self.tau / self.cutoff) ** self.gamma
        if not 1e-250 < x < 1e250:
            raise ValueError(f"(tau/cutoff)^gamma must be in [1e-250, 1e250], got {x!r} for tau={self.tau!r}, "
                             f"cutoff={self.cutoff!r}, gamma={self.gamma!r}")

    @property
    def rate(self) -> float:
        """λ = 1/cutoff."""
        return 1.0 / self.cutoff

    @property
    def _x(self) -> float:
        return (self.tau / self.cutoff) ** self.gamma

    @property
    def mean(self) -> float:
        x = self._x
        return self.gamma * x * self.cutoff / (1.0 + x)

    @property
    def acceptance(self) -> tuple[float, float]:
        """Acceptance rates of the rejection samplers of the law and of the residual law."""
        return self._mixture(1).acceptance, self._mixture(2).acceptance

    def _mixture(self, k: int) -> "_Mixture":
        return self._mixtures[k - 1]

    @cached_property
    def _mixtures(self) -> tuple["_Mixture", "_Mixture"]:
        return _Mixture(self.gamma, self._x, 1), _Mixture(self.gamma, self._x, 2)

    def _survival(self, t):
        nodes, weights = self._mixture(1).rule
        out = np.empty(t.shape)
        lam = self.rate
        step = max(1, 2**21 // nodes.size)
        for i in range(0, t.size, step):
            lt = lam * t[i:i + step]
            arg = np.outer(lt, nodes)
            # below e^-700 the terms do not count, and exp is slow on subnormals
            terms = np.exp(-arg, where=arg < 700.0, out=np.zeros(arg.shape))
            out[i:i + step] = terms @ weights * np.exp(-lt)
        return np.clip(out, 0.0, 1.0)

    def _pdf(self, t):
        g, x = self.gamma, self._x
        with np.errstate(divide="ignore"):
            lead = t ** (g - 1.0) / self.tau**g
        return (1.0 + x) * np.exp(-t / self.cutoff) * lead * _mittag_leffler(-((t / self.tau) ** g), g, g)

    def _laplace_survival(self, s):
        x, g = self._x, self.gamma
        z = s * self.cutoff
        return x * self.cutoff * pow1p_minus1_over(z, g) / (1.0 + x * np.exp(g * log1p(z)))

    def _laplace_pdf(self, s):
        x, g = self._x, self.gamma
        return (1.0 + x) / (1.0 + x * np.exp(g * log1p(s * self.cutoff)))

    def _sample(self, n, rng):
        y = self._mixture(1).draw(n, rng)
        return rng.standard_exponential(n) / (self.rate * (1.0 + y))

    def _sample_length_biased(self, n, rng):
        y = self._mixture(2).draw(n, rng)
        return rng.standard_gamma(2.0, n) / (self.rate * (1.0 + y))


class _Mixture:
    r"""The weight :math:`f_k(y) = y^\gamma/((1+y)^k D(xy^\gamma))` on y > 0 (see
    :class:`TemperedPowerLaw`): a piecewise power-law envelope, a rejection sampler from it and,
    for k = 1, a quadrature rule for :math:`\int f_1(y)e^{-\lambda t(1+y)}dy/\!\int f_1`."""

    N_RULE = 8

    def __init__(self, gamma: float, x: float, k: int):
        self.gamma, self.x, self.k = gamma, x, k
        self.c, self.sn = math.cos(gamma * math.pi), math.sin(gamma * math.pi)
        lx = math.log(x)
        grid = np.arange(-40.0, 40.0 + 1e-9, 0.2)
        points = [grid, (grid - lx) / gamma, [0.0]]
        if self.c < 0:  # the peak of 1/D at u* = -c, width sin(gamma pi)
            u = -self.c + self.sn * np.arange(-40, 41) / 4.0
            points.append((np.log(u[u > 0]) - lx) / gamma)
        edges = np.unique(np.concatenate(points))
        edges = edges[(edges > -700.0) & (edges < 700.0)]
        if lx + gamma * edges[-1] < 2.0:
            raise ValueError(f"TemperedPowerLaw: (tau/cutoff)^gamma = {x!r} is too small for gamma = {gamma!r}; "
                             "the sampler's envelope cannot reach the law's tail")
        self.lo = np.concatenate([[-np.inf], edges])  # log y at the pieces' ends
        self.hi = np.concatenate([edges, [np.inf]])
        last = np.zeros(self.lo.size, dtype=bool)
        last[-1] = True
        self.p = np.where(self.hi <= 0.0, gamma, gamma - k)
        self.p[last] = -gamma - k
        self.log_bound = self._log_bound(last)
        self.log_mass = self._log_mass()
        log_w = self.log_bound + self.log_mass
        top = log_w.max()
        w = np.exp(log_w - top)
        self.prob = w / w.sum()
        log_total = top + math.log(w.sum())
        log_z = (math.log(math.pi / (x * (1.0 + x) * self.sn)) if k == 1
                 else math.log(gamma * math.pi / self.sn) - 2.0 * math.log1p(x))
        self.log_norm = log_z
        self.acceptance = math.exp(log_z - log_total)

    # the pieces' bounds and masses
    def _log_D(self, log_u: np.ndarray) -> np.ndarray:
        with np.errstate(over="ignore", divide="ignore"):
            u = np.exp(np.minimum(log_u, 3.0))
            small = np.log((u + self.c) ** 2 + self.sn**2)
            v = np.exp(-np.maximum(log_u, 3.0))
            big = 2.0 * log_u + np.log1p(v * (2.0 * self.c + v))
        return np.where(log_u <= 3.0, small, big)

    def _log_bound(self, last: np.ndarray) -> np.ndarray:
        lx, g, k = math.log(self.x), self.gamma, self.k
        with np.errstate(over="ignore", divide="ignore"):
            lu_lo, lu_hi = lx + g * self.lo, lx + g * self.hi
            u_star = -self.c
            lu_star = math.log(u_star) if u_star > 0 else -np.inf
            lu_min = np.clip(lu_star, lu_lo, lu_hi)  # D is smallest at u* (or at the piece's nearer end)
            log_d_min = self._log_D(lu_min)
            below = -k * np.log1p(np.exp(self.lo)) - log_d_min  # 1/((1+y)^k D) on y < 1
            above = -k * np.log1p(np.exp(-self.hi)) - log_d_min  # (y/(1+y))^k / D on y >= 1
        out = np.where(self.hi <= 0.0, below, above)
        # last piece: y^(2 gamma)/D = u^2/(x^2 D) <= 1/(x^2 kappa^2), kappa^2 = inf_{u >= u_M} D/u^2
        v_m = math.exp(-(lx + g * self.lo[-1]))
        cands = [1.0, 1.0 + 2.0 * self.c * v_m + v_m**2]
        v_star = min(max(-self.c, 0.0), v_m)
        cands.append(1.0 + 2.0 * self.c * v_star + v_star**2)
        out[last] = -2.0 * lx - math.log(min(cands))
        return out

    def _log_mass(self) -> np.ndarray:
        """log of the integral of y^p over each piece."""
        e = self.p + 1.0
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            width = self.hi - self.lo
            pos = e * self.hi + np.log(-np.expm1(-e * width)) - np.log(e)
            neg = e * self.lo + np.log(-np.expm1(e * width)) - np.log(-e)
        return np.where(e > 0, pos, neg)

    def _log_ratio(self, log_y: np.ndarray, i: np.ndarray) -> np.ndarray:
        """log of f_k(y)/(y^p M) on piece i (<= 0 where the envelope holds)."""
        g = self.gamma
        log_f = g * log_y - self.k * np.logaddexp(0.0, log_y) - self._log_D(math.log(self.x) + g * log_y)
        return log_f - self.p[i] * log_y - self.log_bound[i]

    def _inverse(self, i: np.ndarray, v: np.ndarray) -> np.ndarray:
        """log y at the probability v of the y^p proposal on piece i."""
        e, lo, hi = self.p[i] + 1.0, self.lo[i], self.hi[i]
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            width = hi - lo
            pos = hi + np.log(np.exp(-e * width) - v * np.expm1(-e * width)) / e
            neg = lo + np.log1p(v * np.expm1(e * width)) / e
        return np.where(e > 0, pos, neg)

    def draw(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n exact draws of y from f_k."""
        out = np.empty(n)
        done = 0
        while done < n:
            m = int((n - done) / self.acceptance * 1.05) + 16
            i = rng.choice(self.prob.size, size=m, p=self.prob)
            log_y = self._inverse(i, rng.random(m))
            ok = np.log(rng.random(m)) <= self._log_ratio(log_y, i)
            got = np.exp(log_y[ok])[: n - done]
            out[done:done + got.size] = got
            done += got.size
        return out

    @cached_property
    def rule(self) -> tuple[np.ndarray, np.ndarray]:
        """Nodes y_j and weights w_j with sum_j w_j F(y_j) = int f_k F dy / int f_k."""
        xg, wg = gauss(self.N_RULE)
        e = self.p + 1.0
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            # w = y^e runs over [w_lo, w_hi] (e > 0) or [w_hi, w_lo] (e < 0); f_k dy = g(y) dw/|e|
            wlo, whi = np.exp(e * self.lo), np.exp(e * self.hi)
            a, b = np.minimum(wlo, whi), np.maximum(wlo, whi)
            w = a[:, None] + (b - a)[:, None] * xg
            log_y = np.log(w) / e[:, None]
            idx = np.broadcast_to(np.arange(e.size)[:, None], w.shape)
            log_g = self._log_ratio(log_y, idx) + self.log_bound[idx]
            weights = (b - a)[:, None] * wg * np.exp(log_g - self.log_norm) / np.abs(e)[:, None]
        keep = np.isfinite(weights) & (weights > 1e-300) & (np.abs(log_y) < 700.0)
        return np.exp(log_y[keep]), weights[keep]
