"""The drum's own bed law, :class:`TumblerBed`: the geometry of the free surface and the flowing
layer, the bed times of the streamlines, and the transforms by Gauss rules and asymptotic series
(power series helpers ``_ser_*``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import numpy as np

from .. import _validate
from ._complex import gauss, gauss_pair, log
from .base import ResidenceLaw, shaped


# -- the tumbler's own bed law ----------------------------------------------------------


def _surface_height(phi: float) -> float:
    r"""η = y_s/R of the chord that leaves the fraction φ of the disk's area below it:
    :math:`\pi\varphi = \eta\sqrt{1-\eta^2} + \arcsin\eta + \pi/2` (increasing in η)."""
    from scipy import optimize  # imported when needed: `memdiff kernels` stays light
    if phi == 0.5:
        return 0.0
    f = lambda eta: eta * math.sqrt((1.0 - eta) * (1.0 + eta)) + math.asin(eta) - math.pi * (phi - 0.5)
    eta = optimize.brentq(f, -1.0, 1.0, xtol=1e-17, rtol=4 * np.finfo(float).eps, maxiter=200)
    slope = 2.0 * math.sqrt((1.0 - eta) * (1.0 + eta))
    return eta - f(eta) / slope if slope > 0 else eta


# power series (coefficient arrays, lowest order first, all of one length n)
def _ser_mul(a, b):
    return np.convolve(a, b)[: a.size]


def _ser_div(a, b):
    q = np.zeros(a.size)
    for k in range(a.size):
        q[k] = (a[k] - np.dot(b[1:k + 1], q[k - 1::-1] if k else q[:0])) / b[0]
    return q


def _ser_sqrt(a):
    r = np.zeros(a.size)
    r[0] = math.sqrt(a[0])
    for k in range(1, a.size):
        r[k] = (a[k] - np.dot(r[1:k], r[k - 1:0:-1])) / (2.0 * r[0])
    return r


def _ser_compose(f, g):
    """f(g(h)) for g(0) = 0 (Horner)."""
    out = np.zeros(f.size)
    out[0] = f[-1]
    for fk in f[-2::-1]:
        out = _ser_mul(out, g)
        out[0] += fk
    return out


def _ser_revert(f):
    """H with f(H(τ)) = τ, for f(0) = 0, f'(0) != 0 (Lagrange: [τ^n]H = [h^(n-1)](h/f)^n / n)."""
    n = f.size
    one = np.zeros(n)
    one[0] = 1.0
    phi = _ser_div(one, np.append(f[1:], 0.0))
    out = np.zeros(n)
    power = phi.copy()
    out[1] = power[0]
    for m in range(2, n):
        power = _ser_mul(power, phi)
        out[m] = power[m - 1] / m
    return out


def _ser_deriv(f):
    return np.append(f[1:] * np.arange(1, f.size), 0.0)


@dataclass(frozen=True)
class TumblerBed(ResidenceLaw):
    r"""The bed residence time of a partially filled drum rotating rigidly at ω (``DESIGN.md`` §6).

    **Geometry.** Axis at the origin; the free surface is the chord y = y_s leaving the fraction
    φ of the disk below it (:math:`\pi\varphi = \eta\sqrt{1-\eta^2} + \arcsin\eta + \pi/2`,
    η = y_s/R; y_s = 0 for φ = 1/2), of half-length :math:`a = \sqrt{R^2 - y_s^2}`; the flowing
    layer is the lens between the chord and the lower half-ellipse
    :math:`y = y_s - \delta_0\sqrt{1 - x^2/a^2}`, i.e. the points
    :math:`P(\vartheta) = (a\sin\vartheta,\ y_s - \delta_0\cos\vartheta)`. A grain on the circle of
    radius r enters the bed where the circle leaves that boundary, at P(ϑ) with |P| = r, and
    re-enters the layer at the mirror point, so its bed time is (arc below the boundary)/ω:

    .. math::

        T = \frac{\pi + 2\operatorname{atan2}(y_s - \delta_0\cos\vartheta,\ a\sin\vartheta)}{\omega},\qquad
        r^2 = R^2 - \cos\vartheta\,\big((a^2 - \delta_0^2)\cos\vartheta + 2y_s\delta_0\big)

    (:math:`\pi + 2\arcsin(y^*/r)` with y* the crossing height; for φ = 1/2,
    :math:`y^{*2} = \delta_0^2(1 - r^2/R^2)/(1 - \delta_0^2/R^2)`). For a < δ₀ the circles could
    cross the boundary four times: refused. Every circle with
    :math:`r_\text{lo} = |y_s - \delta_0| < r < R` crosses it once on each side; below
    :math:`r_\text{lo}` the circles never carry grains from the layer into the bed: for
    :math:`y_s < \delta_0` they stay in the layer (and the air above it), for
    :math:`y_s > \delta_0` (φ > 1/2, thin layers) they form a core that never reaches the layer.
    For φ < 1/2 the lens pokes out of the drum near its ends (the ellipse meets the wall again at
    :math:`\cos\vartheta_R = -2y_s\delta_0/(a^2 - \delta_0^2)`); the bed is the disk below the
    ellipse, and the circles run up to ϑ_R.

    **The law.** Grains enter the bed on circles in [r, r + dr] at a rate ∝ ω r dr: T = T(r)
    with r of density ∝ r on :math:`[r_\text{lo}, R]`, i.e. ϑ of density
    :math:`w(\vartheta) = d r^2/d\vartheta/(R^2 - r_\text{lo}^2)`. Along ϑ,
    :math:`dT/d\vartheta = 2a(\delta_0 - y_s\cos\vartheta)/(\omega r^2)`: T increases with r
    unless :math:`y_s > \delta_0`, where it first decreases from 2π/ω (circles grazing the layer
    from below) to its minimum at :math:`\cos\vartheta_m = \delta_0/y_s`, then increases. Each
    monotone branch is inverted (bisection in ϑ) for :math:`\Phi(t)` and the density
    :math:`\psi = \sum w/|dT/d\vartheta|` (an inverse-square-root peak at the minimum in the
    core case). Draws are exact: :math:`r = \sqrt{r_\text{lo}^2 + U(R^2 - r_\text{lo}^2)}`,
    T = :meth:`bed_time` (r); the length-biased draw accepts r with probability
    :math:`T(r)/T_\max`. The mean is Little's law, :meth:`little_mean`.

    **Transforms.** :math:`\hat\Phi(s) = E[T\,h(sT)]`, :math:`h(z) = (1 - e^{-z})/z`, and
    :math:`\hat\psi = E[e^{-sT}]` by Gauss–Legendre in ϑ, where T and w are analytic (no
    square-root end behaviour), on panels graded geometrically towards ϑ = 0 from
    :math:`r_\text{lo}/a` (the distance of the nearest complex singularity, where r² = 0) and
    split at ϑ_m, 24 nodes each, subdivided so that each holds less than 25 radians of
    :math:`|s|\,T`. For large |s| the critical points' asymptotic series (Watson's lemma at
    ϑ = 0 and ϑ_R, Laplace's method at ϑ_m, 24 terms from exact power series of T and w, valid in
    the whole cut plane) replace the quadrature wherever their last terms are below 1e-16 of
    :math:`|1 - \hat\psi|` (from :math:`|s|T_\max` of a few hundred to a few thousand). Against
    adaptive quadrature over r of an independent bed time the relative error is 1e-16 to 3e-14
    for :math:`|s|T_\max` up to 3000 in both half-planes, and 5e-13 to 2e-11 at s = −10 + 400i,
    where :math:`\int|e^{-sT}|` exceeds the result 300 to 2000 times (tests). At large |s| the
    rounding of the bed times costs :math:`\epsilon|s|T` in the phase of :math:`e^{-sT}`: harmless
    for :math:`\hat\Phi \approx (1 - \hat\psi)/s` with :math:`|\hat\psi| = O(1/|s|)`, about
    :math:`\epsilon\sqrt{|s|}T` relative in the core case, whose minimum gives
    :math:`|\hat\psi| \sim |s|^{-1/2}`.

    Parameters
    ----------
    R : float
        Drum radius [m] > 0.
    omega : float
        Angular velocity [rad/s] > 0.
    phi : float
        Fill fraction in (0, 1).
    delta0 : float
        Maximal depth of the flowing layer [m]: 0 < delta0 < a (and < R + y_s when φ < 1/2).

    Examples
    --------
    >>> from memdiff.params import TumblerParameters
    >>> bed = TumblerBed.from_parameters(TumblerParameters.khan_morris_2005())
    >>> round(bed.mean, 4), round(bed.little_mean(), 4)
    (0.7331, 0.7331)
    """

    R: float
    omega: float
    phi: float
    delta0: float
    delayed: ClassVar[bool] = True
    _ys: float = field(init=False, repr=False, compare=False)
    _a: float = field(init=False, repr=False, compare=False)
    _rlo: float = field(init=False, repr=False, compare=False)
    _theta_R: float = field(init=False, repr=False, compare=False)
    _theta_m: float | None = field(init=False, repr=False, compare=False)

    N_PANEL: ClassVar[int] = 24
    #: radians of |s| T per panel of N_PANEL nodes
    PHASE_PER_PANEL: ClassVar[float] = 25.0
    N_TERMS: ClassVar[int] = 24
    MAX_NODES: ClassVar[int] = 2**21

    def __post_init__(self):
        R = _validate.positive("R", self.R)
        omega = _validate.positive("omega", self.omega)
        phi = _validate.in_interval("phi", self.phi, 0.0, 1.0)
        d0 = _validate.positive("delta0", self.delta0)
        for name, v in (("R", R), ("omega", omega), ("phi", phi), ("delta0", d0)):
            object.__setattr__(self, name, v)
        eta = _surface_height(phi)
        ys, a = eta * R, R * math.sqrt((1.0 - eta) * (1.0 + eta))
        if not d0 < a:
            raise ValueError(f"delta0 must be < a = sqrt(R^2 - y_s^2) = {a:g}, the half-length of the free surface at "
                             f"phi = {phi:g} (a layer deeper than half its length is not modelled), got {self.delta0!r}")
        if ys < 0 and not d0 < R + ys:
            raise ValueError(f"delta0 must be < R + y_s = {R + ys:g}, the depth of the bed under the free surface at "
                             f"phi = {phi:g}, got {self.delta0!r}")
        rlo = abs(ys - d0)
        if rlo < 1e-9 * R:
            raise ValueError(f"delta0 = {self.delta0!r} puts the layer's lowest point on the drum's axis (y_s = {ys:g}): the "
                             "bed times of the circles near the axis are singular; move delta0 by more than 1e-9 R")
        theta_R = math.pi / 2 if ys >= 0 else math.acos(-2.0 * ys * d0 / ((a - d0) * (a + d0)))
        theta_m = math.acos(d0 / ys) if ys > d0 else None
        for name, v in (("_ys", ys), ("_a", a), ("_rlo", rlo), ("_theta_R", theta_R), ("_theta_m", theta_m)):
            object.__setattr__(self, name, v)

    @classmethod
    def from_parameters(cls, params) -> "TumblerBed":
        """The bed law of a :class:`memdiff.params.TumblerParameters` drum given by its geometry."""
        # duck-typed: importing memdiff.params here would close the circle params -> kernels -> residence
        if not all(hasattr(params, n) for n in ("R", "omega", "phi", "delta0", "from_geometry")):
            raise TypeError(f"params must be a memdiff.params.TumblerParameters, got {params!r}")
        if not params.from_geometry:
            raise ValueError(f"TumblerBed.from_parameters needs the drum's geometry (R, omega, phi, delta0); {params!r} "
                             "was given by its rates (TumblerParameters.from_rates)")
        return cls(R=params.R, omega=params.omega, phi=params.phi, delta0=params.delta0)

    # -- geometry --
    @property
    def surface_height(self) -> float:
        """y_s [m]: the height of the free surface above the axis."""
        return self._ys

    @property
    def r_lo(self) -> float:
        """|y_s - δ₀| [m]: circles of smaller radius never carry grains from the layer into the bed."""
        return self._rlo

    @property
    def _norm(self) -> float:
        return (self.R - self._rlo) * (self.R + self._rlo)

    def _T(self, th):
        return (math.pi + 2.0 * np.arctan2(self._ys - self.delta0 * np.cos(th), self._a * np.sin(th))) / self.omega

    def _dT(self, th):
        a, ys, d0 = self._a, self._ys, self.delta0
        r2 = (a * np.sin(th)) ** 2 + (ys - d0 * np.cos(th)) ** 2
        return 2.0 * a * (d0 - ys * np.cos(th)) / (self.omega * r2)

    def _weight(self, th):
        a, ys, d0 = self._a, self._ys, self.delta0
        return 2.0 * np.sin(th) * ((a - d0) * (a + d0) * np.cos(th) + ys * d0) / self._norm

    def _F(self, th):
        """(r² − r_lo²)/(R² − r_lo²) at ϑ, accurate near ϑ = 0."""
        a, ys, d0 = self._a, self._ys, self.delta0
        c = np.cos(th)
        return ((a * np.sin(th)) ** 2 + 2.0 * d0 * np.sin(0.5 * th) ** 2 * (2.0 * ys - d0 * (1.0 + c))) / self._norm

    def _G(self, th):
        """(R² − r²)/(R² − r_lo²) at ϑ, accurate near ϑ_R."""
        a, ys, d0 = self._a, self._ys, self.delta0
        c = np.cos(th)
        return c * ((a - d0) * (a + d0) * c + 2.0 * ys * d0) / self._norm

    def _theta_of_r(self, r):
        a, ys, d0, R = self._a, self._ys, self.delta0, self.R
        A = (a - d0) * (a + d0)
        gap = (R - r) * (R + r)
        root = np.sqrt((ys * d0) ** 2 + A * gap)
        if ys >= 0:
            den = ys * d0 + root
            c = np.where(den > 0, gap / np.where(den > 0, den, 1.0), 0.0)  # r = R at φ = 1/2: c = 0
        else:
            c = (root - ys * d0) / A
        one_minus_c = (r - self._rlo) * (r + self._rlo) / (A * (1.0 + c) + 2.0 * ys * d0)
        return np.arctan2(np.sqrt(np.maximum(one_minus_c * (1.0 + c), 0.0)), c)

    def bed_time(self, r):
        r"""T(r) [s]: the bed time of the circle of radius r in :math:`[r_\text{lo}, R]`."""
        arr = _validate.real_array("r", r)
        if np.any((arr < self._rlo) | (arr > self.R)):
            bad = float(arr[(arr < self._rlo) | (arr > self.R)].ravel()[0])
            raise ValueError(f"r must be in [r_lo, R] = [{self._rlo:g}, {self.R:g}], got {bad!r} in it")
        return shaped(self._T(self._theta_of_r(arr.ravel())), arr.shape)

    def little_mean(self) -> float:
        r"""Little's law: (bed area swept by the circles :math:`r_\text{lo} < r < R`)/(flux into the
        bed :math:`\omega(R^2 - r_\text{lo}^2)/2`), the area in closed form: for :math:`y_s \ge 0`
        the circular segment below the chord, :math:`R^2(\pi/2 + \arcsin\eta) + y_s a`, minus the
        lens :math:`\pi a\delta_0/2`, minus the never-flowing core :math:`\pi r_\text{lo}^2` when
        :math:`y_s > \delta_0`; for :math:`y_s < 0`,
        :math:`2\int_0^{x_c}(y_s - \delta_0\sqrt{1 - x^2/a^2} + \sqrt{R^2 - x^2})\,dx`,
        :math:`x_c = a\sin\vartheta_R` (the lens reaches beyond the wall past x_c)."""
        R, a, ys, d0 = self.R, self._a, self._ys, self.delta0
        if ys >= 0:
            area = R * R * (math.pi / 2 + math.asin(ys / R)) + ys * a - math.pi * a * d0 / 2
            if ys > d0:
                area -= math.pi * self._rlo**2
        else:
            xi, c = math.sin(self._theta_R), math.cos(self._theta_R)
            xc, yc = a * xi, ys - d0 * c
            ellipse = 0.5 * a * (xi * c + self._theta_R)
            circle = 0.5 * (xc * abs(yc) + R * R * math.atan2(xc, abs(yc)))
            area = 2.0 * (ys * xc - d0 * ellipse + circle)
        return area / (0.5 * self.omega * self._norm)

    @cached_property
    def mean(self) -> float:
        return self.little_mean()

    # -- branches: (start, end, increasing) in ϑ
    @property
    def _branches(self):
        if self._theta_m is None:
            return [(0.0, self._theta_R, True)]
        return [(0.0, self._theta_m, False), (self._theta_m, self._theta_R, True)]

    @property
    def t_range(self) -> tuple[float, float]:
        """(smallest, largest) bed time [s]: the law's support."""
        ends = [self._T(np.array([b[0], b[1]])) for b in self._branches]
        return float(min(e.min() for e in ends)), float(max(e.max() for e in ends))

    def _invert(self, t, start, end, increasing):
        """ϑ in [start, end] with T(ϑ) = t on a monotone branch (the nearer end where t is outside
        the branch's range): Newton steps kept inside a shrinking bracket, bisection otherwise."""
        t_start, t_end = (float(v) for v in self._T(np.array([start, end])))
        t_lo, t_hi = min(t_start, t_end), max(t_start, t_end)
        out = np.where(t <= t_lo, start if increasing else end, end if increasing else start).astype(float)
        inside = (t > t_lo) & (t < t_hi)
        if not np.any(inside):
            return out
        tt = t[inside]
        lo, hi = np.full(tt.shape, start), np.full(tt.shape, end)
        x = lo + (hi - lo) * ((tt - t_start) / (t_end - t_start))
        for _ in range(100):
            f = self._T(x) - tt
            up = (f > 0) == increasing  # the root is below x
            hi, lo = np.where(up, x, hi), np.where(up, lo, x)
            with np.errstate(divide="ignore", invalid="ignore"):
                new = x - f / self._dT(x)
            new = np.where((new >= lo) & (new <= hi), new, 0.5 * (lo + hi))
            # T is known to a few ulps of 2π/ω: closer than that, Newton only cycles in the noise
            converged = (np.abs(f) <= 1e-15 / self.omega) | (np.abs(new - x) <= 2e-16 * np.abs(x))
            x = new
            if np.all(converged):
                break
        out[inside] = x
        return out

    def _survival(self, t):
        out = np.zeros(t.shape)
        for start, end, increasing in self._branches:
            th = self._invert(t, start, end, increasing)
            if increasing:
                g_end = 0.0 if end == self._theta_R else self._G(end)
                out += np.maximum(self._G(th) - g_end, 0.0)
            else:
                out += np.maximum(self._F(th) - self._F(start), 0.0)
        return np.minimum(out, 1.0)

    def _pdf(self, t):
        out = np.zeros(t.shape)
        for start, end, increasing in self._branches:
            t0, t1 = sorted(float(v) for v in self._T(np.array([start, end])))
            inside = (t > t0) & (t < t1)
            if np.any(inside):
                th = self._invert(t[inside], start, end, increasing)
                with np.errstate(divide="ignore"):
                    out[inside] += self._weight(th) / np.abs(self._dT(th))
        return out

    def _sample(self, n, rng):
        r = np.sqrt(self._rlo**2 + rng.random(n) * self._norm)
        return self._T(self._theta_of_r(np.clip(r, self._rlo, self.R)))  # rounding can step past R

    def _sample_length_biased(self, n, rng):
        t_max = self.t_range[1]
        out = np.empty(n)
        done = 0
        while done < n:
            m = int((n - done) * t_max / self.mean * 1.05) + 16
            t = self._sample(m, rng)
            got = t[rng.random(m) * t_max <= t][: n - done]
            out[done:done + got.size] = got
            done += got.size
        return out

    # -- Laplace transforms --
    @cached_property
    def _panels(self) -> np.ndarray:
        """Panel ends in ϑ: geometric towards 0 from r_lo/a, split at ϑ_m."""
        top = self._theta_R
        d = min(self._rlo / self._a, top / 4.0)
        ends = [0.0]
        v = d
        while v < top * 0.75:
            ends.append(v)
            v *= 2.0
        if self._theta_m is not None:
            ends.append(self._theta_m)
        ends.append(top)
        return np.unique(ends)

    def _rule(self, splits: np.ndarray):
        """Nodes ϑ and weights w(ϑ)dϑ with panel j cut into splits[j] equal parts."""
        xg, wg = gauss(self.N_PANEL)
        lo, hi = self._panels[:-1], self._panels[1:]
        parts = np.repeat(np.arange(lo.size), splits)
        k = np.concatenate([np.arange(m) for m in splits])
        width = (hi - lo)[parts] / splits[parts]
        a = lo[parts] + k * width
        th = (a[:, None] + width[:, None] * xg).ravel()
        w = (width[:, None] * wg).ravel() * self._weight(th)
        return th, w

    @cached_property
    def _base(self):
        th, w = self._rule(np.ones(self._panels.size - 1, dtype=int))
        return self._T(th), w

    @cached_property
    def _phase_rate(self) -> np.ndarray:
        """Per panel: (largest |dT/dϑ| on it) × (its width): the phase per unit |s|."""
        lo, hi = self._panels[:-1], self._panels[1:]
        probe = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 33)
        return np.abs(self._dT(probe)).max(axis=1) * (hi - lo)

    def _gauss_transforms(self, s):
        """(Φ̂, ψ̂) at s (flat) by the Gauss rule, subdivided per s as |s| requires."""
        phi, psi = np.empty(s.shape, dtype=complex), np.empty(s.shape, dtype=complex)
        splits = np.maximum(1, np.ceil(np.abs(s)[:, None] * self._phase_rate / self.PHASE_PER_PANEL)).astype(int)
        cap = self.MAX_NODES // self.N_PANEL
        total = splits.sum(axis=1)
        splits = np.where(total[:, None] > cap, np.maximum(1, splits * cap // total[:, None]), splits)
        base = np.all(splits == 1, axis=1)
        if np.any(base):
            T, w = self._base
            phi[base], psi[base] = gauss_pair(s[base], T, w)
        rest = np.flatnonzero(~base)
        if rest.size:
            # the points that share a subdivision share its rule: one matrix product per rule
            # (along a Bromwich line |s| grows slowly, so thousands of points need a few dozen rules)
            rows, which = np.unique(splits[rest], axis=0, return_inverse=True)
            for j, row in enumerate(rows):
                idx = rest[np.ravel(which) == j]
                th, w = self._rule(row)
                phi[idx], psi[idx] = gauss_pair(s[idx], self._T(th), w)
        return phi, psi

    def _taylor(self, th0: float, n: int):
        """Taylor coefficients (n) of T(ϑ₀ + h) and w(ϑ₀ + h) in h."""
        from scipy import special  # imported when needed: `memdiff kernels` stays light
        a, ys, d0 = self._a, self._ys, self.delta0
        k = np.arange(n)
        fact = special.factorial(k)
        cos_h = np.where(k % 2 == 0, (-1.0) ** (k // 2) / fact, 0.0)
        sin_h = np.where(k % 2 == 1, (-1.0) ** (k // 2) / fact, 0.0)
        C = math.cos(th0) * cos_h - math.sin(th0) * sin_h
        S = math.sin(th0) * cos_h + math.cos(th0) * sin_h
        one = np.zeros(n)
        one[0] = 1.0
        Y = ys * one - d0 * C
        r2 = a * a * _ser_mul(S, S) + _ser_mul(Y, Y)
        slope = _ser_div(2.0 * a * (d0 * one - ys * C) / self.omega, r2)
        T = np.concatenate([[float(self._T(th0))], slope[:-1] / np.arange(1, n)])
        w = 2.0 * _ser_mul(S, (a - d0) * (a + d0) * C + ys * d0 * one) / self._norm
        return T, w

    @cached_property
    def _critical(self):
        """[(T at the point, kind, σ, coefficients)]: the asymptotic series' data."""
        from scipy import special  # imported when needed: `memdiff kernels` stays light
        n = self.N_TERMS + 3
        out = []
        for th0, d in ((0.0, 1.0), (self._theta_R, -1.0)):
            T, w = self._taylor(th0, n)
            sign = d ** np.arange(n)
            P, W = T * sign, w * sign
            P[0] = 0.0
            sigma = math.copysign(1.0, P[1])
            H = _ser_revert(sigma * P)
            g = _ser_mul(_ser_compose(W, H), _ser_deriv(H))[: self.N_TERMS]
            out.append((T[0], "end", sigma, g * special.factorial(np.arange(self.N_TERMS))))
        if self._theta_m is not None:
            T, w = self._taylor(self._theta_m, n + 2)
            V = np.concatenate([[0.0], _ser_sqrt(T[2:])])
            H = _ser_revert(V)
            g = _ser_mul(_ser_compose(w[: V.size], H), _ser_deriv(H))
            j = np.arange(self.N_TERMS // 2)
            out.append((T[0], "saddle", 1.0, g[2 * j] * special.gamma(j + 0.5)))
        return out

    def _asymptotic_psi(self, s):
        """(ψ̂, error estimate) at s (flat) from the critical points' asymptotic series."""
        total = np.zeros(s.shape, dtype=complex)
        err = np.zeros(s.shape)
        log_s = log(s)
        for T0, kind, sigma, coef in self._critical:
            k = np.arange(coef.size)
            if kind == "end":
                inv = np.exp(-log(sigma * s))
                terms = coef * np.exp(np.outer(np.log(np.abs(inv)) + 1j * np.angle(inv), k + 1.0))
            else:
                terms = coef * np.exp(-np.outer(log_s, k + 0.5))
            with np.errstate(over="ignore", invalid="ignore"):
                scale = np.exp(-s * T0)
                total += scale * terms.sum(axis=1)
                err += np.abs(scale) * (np.abs(terms[:, -1]) + np.abs(terms[:, -2]))
        return total, err

    def _transforms(self, s):
        phi, psi = np.empty(s.shape, dtype=complex), np.empty(s.shape, dtype=complex)
        t_hi = self.t_range[1]
        asym = np.abs(s) * t_hi > 200.0
        if np.any(asym):
            E, err = self._asymptotic_psi(s[asym])
            with np.errstate(invalid="ignore"):
                good = err <= 1e-16 * np.abs(1.0 - E)
            idx = np.flatnonzero(asym)[good]
            psi[idx] = E[good]
            phi[idx] = (1.0 - E[good]) / s[idx]
            asym[np.flatnonzero(asym)[~good]] = False
        rest = ~asym
        if np.any(rest):
            phi[rest], psi[rest] = self._gauss_transforms(s[rest])
        return phi, psi

    def _laplace_survival(self, s):
        return self._transforms(s)[0]

    def _laplace_pdf(self, s):
        return self._transforms(s)[1]
