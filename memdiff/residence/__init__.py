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

import math
import numbers
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import ClassVar

import numpy as np

from .. import _validate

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


# -- complex-safe elementary functions ------------------------------------------------


def _complex(re, im) -> np.ndarray:
    """re + i im built by parts (``1j * inf`` would give nan + inf j; signed zeros are kept)."""
    out = np.empty(np.shape(re), dtype=complex)
    out.real = re
    out.imag = im
    return out


def _expm1(z: np.ndarray) -> np.ndarray:
    r""":math:`e^z - 1` for complex z, accurate relative to :math:`|e^z - 1|` near z = 0:
    :math:`\operatorname{Re} = \operatorname{expm1}(x)\cos y - 2\sin^2(y/2)`, :math:`\operatorname{Im} = e^x\sin y`."""
    x, y = z.real, z.imag
    with np.errstate(over="ignore", invalid="ignore"):
        re = np.expm1(x) * np.cos(y) - 2.0 * np.sin(0.5 * y) ** 2
        im = np.where(y == 0.0, y, np.exp(x) * np.sin(y))
    return _complex(re, im)


def _log1p(z: np.ndarray) -> np.ndarray:
    r"""Principal :math:`\log(1 + z)` for complex z (cut z < -1), accurate near z = 0:
    :math:`\tfrac12\operatorname{log1p}(x(2+x) + y^2) + i\,\operatorname{atan2}(y, 1 + x)`."""
    x, y = z.real, z.imag
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.abs(z) < 0.5
        re = np.where(small, 0.5 * np.log1p(x * (2.0 + x) + y * y), np.log(np.hypot(1.0 + x, y)))
    return _complex(re, np.arctan2(y, 1.0 + x))


def _log(z: np.ndarray) -> np.ndarray:
    """Principal complex logarithm (signed zeros of the imaginary part pick the side of the cut)."""
    return _complex(np.log(np.abs(z)), np.arctan2(z.imag, z.real))


def _one_minus_exp_over(z: np.ndarray, e: np.ndarray | None = None) -> np.ndarray:
    r""":math:`h(z) = (1 - e^{-z})/z` (complex z), h(0) = 1: a series for :math:`|z| < 10^{-4}`,
    :math:`-\operatorname{expm1}(-z)/z` otherwise (no cancellation anywhere). ``e``, when given, is
    :math:`e^{-z}` already computed (the Gauss sums need both: one exponential per node, not two)."""
    with np.errstate(over="ignore", invalid="ignore"):
        if e is None:
            e = np.exp(-z)
        # 1 - e^{-z} directly where it does not cancel (|e^{-z} - 1| >= 1/2: most points of a Gauss
        # sum at large |s|), the careful expm1 form only where it would: the same accuracy, half the cost
        d = 1.0 - e
        near = ~(np.abs(d) >= 0.5)
        if np.any(near):
            d[near] = -_expm1(-z[near])
            small = np.abs(z) < 1e-4
            out = d / np.where(small, 1.0, z)
            zs = z[small]
            out[small] = 1.0 - zs / 2.0 * (1.0 - zs / 3.0 * (1.0 - zs / 4.0 * (1.0 - zs / 5.0)))
            return out
        return d / z


def _gauss_pair(s: np.ndarray, T: np.ndarray, w: np.ndarray):
    r"""The Gauss sums :math:`\sum_j w_j (1 - e^{-sT_j})/s` and :math:`\sum_j w_j e^{-sT_j}` for each s,
    with one exponential per (s, node)."""
    z = np.outer(s, T)
    with np.errstate(over="ignore", invalid="ignore"):
        e = np.exp(-z)
        return (_one_minus_exp_over(z, e) * T) @ w, e @ w


def _pow1p_minus1_over(z: np.ndarray, a: float) -> np.ndarray:
    r""":math:`((1 + z)^a - 1)/z` (principal power), its limit a at z = 0, by
    :math:`\operatorname{expm1}(a\operatorname{log1p} z)/z`; a series where :math:`|az|` and
    :math:`|z|` are below :math:`10^{-4}`."""
    out = np.empty(z.shape, dtype=complex)
    small = np.abs(z) * max(1.0, abs(a)) < 1e-4
    zs = z[small]
    acc = np.zeros(zs.shape, dtype=complex)
    coef = [a]  # binomial(a, j), j = 1..5
    for j in range(2, 6):
        coef.append(coef[-1] * (a - j + 1) / j)
    for cj in coef[::-1]:
        acc = acc * zs + cj
    out[small] = acc
    zb = z[~small]
    with np.errstate(over="ignore", invalid="ignore"):
        out[~small] = _expm1(a * _log1p(zb)) / zb
    return out


def _split(x):
    c = 134217729.0 * x  # Veltkamp: 2^27 + 1
    hi = c - (c - x)
    return hi, x - hi


def _two_product(a, b):
    """(p, e) with p = fl(ab) and p + e = ab exactly (Dekker), e = 0 where it overflows."""
    p = a * b
    with np.errstate(over="ignore", invalid="ignore"):
        ah, al = _split(a)
        bh, bl = _split(b)
        e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return p, np.where(np.isfinite(e), e, 0.0)


def _h_exp(s: np.ndarray, tau) -> tuple[np.ndarray, np.ndarray]:
    r"""(h(sτ), :math:`e^{-s\tau}`) for complex s and real τ >= 0 (broadcast), with the product sτ
    carried to twice the working precision (Dekker), so that the phase of :math:`e^{-s\tau}` is
    right for the given doubles even where :math:`|s\tau|` is 1e12: with sτ = z + δ exactly,
    :math:`e^{-s\tau} = e^{-z}(1 + \operatorname{expm1}(-\delta))` and
    :math:`h(s\tau) = h(z) - e^{-z}\operatorname{expm1}(-\delta)/z` (to a relative :math:`|\delta/z|`)."""
    re, re_lo = _two_product(s.real, tau)
    im, im_lo = _two_product(s.imag, tau)
    z, dz = _complex(re, im), _complex(re_lo, im_lo)
    shape = z.shape
    h = _one_minus_exp_over(z.ravel()).reshape(shape)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        e = np.exp(-z)
        d = _expm1(-dz)
        fix = np.where((dz == 0) | (np.abs(z) < 1e-4), 0.0, -e * d / z)
        e = np.where(dz == 0, e, e + e * d)
    return h + fix, e


# -- argument handling --------------------------------------------------------------


def _times(t) -> np.ndarray:
    return _validate.nonnegative_array("t", t)


def _laplace_points(s) -> np.ndarray:
    arr = np.asarray(s)
    if arr.dtype.kind not in "biufc":
        raise TypeError(f"s must be an array of real or complex numbers, got {s!r}")
    arr = arr.astype(complex)
    if arr.size == 0:
        raise ValueError(f"s must not be empty, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if np.any(bad):
        raise ValueError(f"s must contain only finite values, got {complex(arr[bad].ravel()[0])!r} in it")
    return arr


def _generator(rng) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng()
    if isinstance(rng, bool) or not isinstance(rng, numbers.Integral) or rng < 0:
        raise TypeError(f"rng must be None, an integer seed >= 0 or a numpy.random.Generator, got {rng!r}")
    return np.random.default_rng(int(rng))


def _count(n) -> int:
    return _validate.positive_int("n", n, minimum=0)


def _shaped(values: np.ndarray, shape: tuple) -> np.ndarray:
    """``values`` (flat) in ``shape``; a numpy scalar for shape ()."""
    return values.reshape(shape)[()]


@lru_cache(maxsize=16)
def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [0, 1], read-only: computed once per n (``leggauss`` was
    a fifth of the drum law's transforms, called for every subdivision)."""
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


# -- the contract -------------------------------------------------------------------


class ResidenceLaw(ABC):
    r"""The law of a bed residence time T >= 0.

    Public methods check their arguments and hand flat arrays to the ``_``-methods that each law
    defines (survival, density, transforms, samplers), then give the result the input's shape (a
    numpy scalar for a scalar). A law defines ``mean`` (a field or a property; ``math.inf`` for
    infinite-mean laws), :meth:`_survival`, :meth:`_pdf`, :meth:`_laplace_survival`,
    :meth:`_laplace_pdf`, :meth:`_sample` and, for a finite mean, :meth:`_sample_length_biased`
    (a draw from the length-biased law :math:`t\,dP(t)/\bar\tau`).

    Attributes
    ----------
    mean : float
        :math:`\bar\tau = E[T] = \int_0^\infty\Phi`; ``math.inf`` when infinite.
    delayed : bool
        True when the law has atoms or bounded support: :math:`\hat\Phi` holds
        :math:`e^{-s\tau}` and grows in the left half-plane.
    completely_monotone : bool
        True when :math:`\Phi` is a mixture of decaying exponentials (Exponential,
        Mittag-Leffler, tempered, Gamma of shape <= 1). Then every pole of the renewal
        transforms (and of :math:`1/(s + \mu\hat K)`) lies on the negative real axis, where
        the contour inversion of :mod:`memdiff.exact` is valid, and the kernel's regular part
        is an exponential sum with real rates; other laws take the Bromwich line.
    """

    delayed: ClassVar[bool] = False
    completely_monotone: ClassVar[bool] = False
    mean: float

    @property
    def contour_safe(self) -> bool:
        """Whether transforms built on this law may be inverted on a contour (completely monotone
        and not delayed: every pole on the negative real axis); otherwise the Bromwich line. The one
        place this choice is made for kernels, renewal modes and renewal moments."""
        return bool(self.completely_monotone) and not self.delayed

    # -- what each law defines --
    @abstractmethod
    def _survival(self, t: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _pdf(self, t: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _laplace_survival(self, s: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _laplace_pdf(self, s: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _sample(self, n: int, rng: np.random.Generator) -> np.ndarray: ...

    def _sample_length_biased(self, n: int, rng: np.random.Generator) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    # -- the public side --
    @property
    def atoms(self) -> tuple[np.ndarray, np.ndarray]:
        """``(times, masses)``: the atoms of the law (two empty arrays for a continuous law)."""
        return np.empty(0), np.empty(0)

    def survival(self, t):
        r""":math:`\Phi(t) = P(T > t)` at times ``t >= 0`` (any shape)."""
        arr = _times(t)
        return _shaped(self._survival(arr.ravel()), arr.shape)

    def cdf(self, t):
        r""":math:`P(T \le t) = 1 - \Phi(t)`."""
        return 1.0 - self.survival(t)

    def pdf(self, t):
        r"""Density :math:`\psi(t)` of the absolutely continuous part (0 for a purely atomic law)."""
        arr = _times(t)
        return _shaped(self._pdf(arr.ravel()), arr.shape)

    def laplace_survival(self, s):
        r""":math:`\hat\Phi(s) = \int_0^\infty e^{-st}\Phi(t)\,dt` at complex ``s`` (any shape), the
        analytic continuation to the cut plane; :math:`\hat\Phi(0) = \bar\tau`."""
        z = _laplace_points(s)
        flat = z.ravel()
        out = np.empty(flat.shape, dtype=complex)
        zero = flat == 0
        out[zero] = self.mean
        if not np.all(zero):
            out[~zero] = self._laplace_survival(flat[~zero])
        return _shaped(out, z.shape)

    def laplace_pdf(self, s):
        r""":math:`\hat\psi(s) = E[e^{-sT}] = 1 - s\hat\Phi(s)` (formed without the subtraction)."""
        z = _laplace_points(s)
        flat = z.ravel()
        out = np.ones(flat.shape, dtype=complex)
        nz = flat != 0
        if np.any(nz):
            out[nz] = self._laplace_pdf(flat[nz])
        return _shaped(out, z.shape)

    def laplace_residual(self, s):
        r""":math:`\hat\Phi(s)/\bar\tau`: the transform of the forward-recurrence density
        :math:`\Phi(t)/\bar\tau` (finite-mean laws only)."""
        mean = self._finite_mean()
        return self.laplace_survival(s) / mean

    def sample(self, n, rng=None) -> np.ndarray:
        """``n`` exact independent draws, shape (n,). ``rng``: a numpy Generator, an int seed or None."""
        n = _count(n)
        return self._sample(n, _generator(rng))

    def sample_residual(self, n, rng=None) -> np.ndarray:
        r"""``n`` exact draws of the equilibrium residual time (density :math:`\Phi(t)/\bar\tau`),
        to start grains in the bed at equilibrium: :math:`U\,T_\text{lb}` with U uniform on (0, 1)
        and :math:`T_\text{lb}` from the length-biased law :math:`t\,\psi(t)/\bar\tau`."""
        self._finite_mean()
        n = _count(n)
        gen = _generator(rng)
        biased = self._sample_length_biased(n, gen)
        return gen.random(n) * biased

    def _finite_mean(self) -> float:
        if not math.isfinite(self.mean):
            raise ValueError(f"{self!r} has an infinite mean: no equilibrium (forward-recurrence) law exists; "
                             "start all grains mobile instead")
        return self.mean


# -- exponential, Gamma, Deterministic ------------------------------------------------


@dataclass(frozen=True)
class Exponential(ResidenceLaw):
    r"""Exponential stays: :math:`\Phi = e^{-t/m}`, :math:`\hat\Phi = m/(1 + sm)`,
    :math:`\hat\psi = 1/(1 + sm)`; memoryless, so the residual law is the law itself.

    Parameters
    ----------
    mean : float
        m > 0.
    """

    completely_monotone: ClassVar[bool] = True

    mean: float

    def __post_init__(self):
        object.__setattr__(self, "mean", _validate.positive("mean", self.mean))

    def _survival(self, t):
        return np.exp(-t / self.mean)

    def _pdf(self, t):
        return np.exp(-t / self.mean) / self.mean

    def _laplace_survival(self, s):
        return self.mean / (1.0 + s * self.mean)

    def _laplace_pdf(self, s):
        return 1.0 / (1.0 + s * self.mean)

    def _sample(self, n, rng):
        return rng.exponential(self.mean, n)

    def _sample_length_biased(self, n, rng):
        return rng.gamma(2.0, self.mean, n)


@dataclass(frozen=True)
class Gamma(ResidenceLaw):
    r"""Gamma law of shape k and mean m (scale θ = m/k).

    .. math::

        \hat\psi(s) = (1 + s\theta)^{-k},\qquad
        \hat\Phi(s) = \frac{1 - (1+s\theta)^{-k}}{s}
                    = -\theta\,\frac{\operatorname{expm1}(-k\operatorname{log1p}(s\theta))}{s\theta},

    branch point at s = -1/θ (principal branch: cut along s < -1/θ). The length-biased law is
    Gamma(k + 1, θ).

    Parameters
    ----------
    shape : float
        k > 0 (k = 1 is the exponential).
    mean : float
        m > 0.
    """

    @property
    def completely_monotone(self) -> bool:  # a mixture of exponentials exactly when shape <= 1
        return float(self.shape) <= 1.0

    shape: float
    mean: float

    def __post_init__(self):
        object.__setattr__(self, "shape", _validate.positive("shape", self.shape))
        object.__setattr__(self, "mean", _validate.positive("mean", self.mean))

    @property
    def scale(self) -> float:
        """θ = mean/shape."""
        return self.mean / self.shape

    def _survival(self, t):
        from scipy import special  # imported when needed: `memdiff kernels` stays light
        return special.gammaincc(self.shape, t / self.scale)

    def _pdf(self, t):
        from scipy import special  # imported when needed: `memdiff kernels` stays light
        k, x = self.shape, t / self.scale
        with np.errstate(divide="ignore"):
            return np.exp(special.xlogy(k - 1.0, x) - x - special.gammaln(k)) / self.scale

    def _laplace_survival(self, s):
        return -self.scale * _pow1p_minus1_over(s * self.scale, -self.shape)

    def _laplace_pdf(self, s):
        return np.exp(-self.shape * _log1p(s * self.scale))

    def _sample(self, n, rng):
        return rng.gamma(self.shape, self.scale, n)

    def _sample_length_biased(self, n, rng):
        return rng.gamma(self.shape + 1.0, self.scale, n)


@dataclass(frozen=True)
class Deterministic(ResidenceLaw):
    r"""Every stay lasts τ: an atom of mass 1 at τ.

    :math:`\Phi = 1` for t < τ, 0 for t >= τ; :math:`\hat\Phi = (1 - e^{-s\tau})/s`,
    :math:`\hat\psi = e^{-s\tau}`; the residual law is uniform on (0, τ).

    Parameters
    ----------
    tau : float
        τ > 0.
    """

    tau: float
    delayed: ClassVar[bool] = True

    def __post_init__(self):
        object.__setattr__(self, "tau", _validate.positive("tau", self.tau))

    @property
    def mean(self) -> float:
        return self.tau

    @property
    def atoms(self):
        return np.array([self.tau]), np.array([1.0])

    def _survival(self, t):
        return (t < self.tau).astype(float)

    def _pdf(self, t):
        return np.zeros(t.shape)

    def _laplace_survival(self, s):
        return self.tau * _h_exp(s, self.tau)[0]

    def _laplace_pdf(self, s):
        return _h_exp(s, self.tau)[1]

    def _sample(self, n, rng):
        return np.full(n, self.tau)

    def _sample_length_biased(self, n, rng):
        return np.full(n, self.tau)


@dataclass(frozen=True, eq=False)
class Empirical(ResidenceLaw):
    r"""The empirical law of measured residence times :math:`\tau_1..\tau_n` (particle tracking,
    DEM): atoms :math:`m_j` = (multiplicity)/n at the distinct values.

    .. math::

        \bar\tau = \frac1n\sum_i\tau_i,\qquad
        \hat\Phi(s) = \sum_j m_j\,\frac{1 - e^{-s\tau_j}}{s},\qquad
        \hat\psi(s) = \sum_j m_j e^{-s\tau_j};

    :meth:`sample` resamples; the residual law picks :math:`\tau_j` with probability
    :math:`m_j\tau_j/\bar\tau` and multiplies it by U uniform on (0, 1).

    Parameters
    ----------
    samples : 1-D array_like
        Finite times >= 0, not all 0 (a 0 is an atom at t = 0, so :math:`\Phi(0) < 1`).
    """

    samples: np.ndarray
    delayed: ClassVar[bool] = True
    _times_: np.ndarray = field(init=False, repr=False)
    _masses: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        arr = _validate.real_array("samples", self.samples, ndim=(1,))
        if np.any(arr < 0):
            raise ValueError(f"samples must be >= 0 (times), got {float(arr[arr < 0][0])!r} in it")
        if not np.any(arr > 0):
            raise ValueError("samples must not all be 0: the law needs a positive mean")
        arr = np.sort(arr)
        arr.flags.writeable = False
        times, counts = np.unique(arr, return_counts=True)
        times.flags.writeable = False
        masses = counts / arr.size
        masses.flags.writeable = False
        object.__setattr__(self, "samples", arr)
        object.__setattr__(self, "_times_", times)
        object.__setattr__(self, "_masses", masses)

    def __repr__(self) -> str:
        a = self.samples
        return f"Empirical(samples=<{a.size} values in [{a[0]:g}, {a[-1]:g}]>, mean={self.mean:g})"

    def __eq__(self, other):
        if not isinstance(other, Empirical):
            return NotImplemented
        return np.array_equal(self.samples, other.samples)

    def __hash__(self):
        return hash(self.samples.tobytes())

    @cached_property
    def mean(self) -> float:
        return math.fsum(self.samples) / self.samples.size

    @property
    def atoms(self):
        return self._times_, self._masses

    def _survival(self, t):
        n = self.samples.size
        return (n - np.searchsorted(self.samples, t, side="right")) / n

    def _pdf(self, t):
        return np.zeros(t.shape)

    def _transforms(self, s, which: int):
        out = np.empty(s.shape, dtype=complex)
        step = max(1, 2**20 // self._times_.size)
        for i in range(0, s.size, step):
            h, e = _h_exp(s[i:i + step, None], self._times_)
            out[i:i + step] = (h * self._times_ if which == 0 else e) @ self._masses
        return out

    def _laplace_survival(self, s):
        return self._transforms(s, 0)

    def _laplace_pdf(self, s):
        return self._transforms(s, 1)

    def _sample(self, n, rng):
        return self.samples[rng.integers(0, self.samples.size, n)]

    def _sample_length_biased(self, n, rng):
        p = self._masses * self._times_
        return rng.choice(self._times_, size=n, p=p / p.sum())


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
        return self.tau / (z + np.exp((1.0 - self.gamma) * _log(z)))

    def _laplace_pdf(self, s):
        return 1.0 / (1.0 + np.exp(self.gamma * _log(s * self.tau)))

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
        return x * self.cutoff * _pow1p_minus1_over(z, g) / (1.0 + x * np.exp(g * _log1p(z)))

    def _laplace_pdf(self, s):
        x, g = self._x, self.gamma
        return (1.0 + x) / (1.0 + x * np.exp(g * _log1p(s * self.cutoff)))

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
        xg, wg = _gauss(self.N_RULE)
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
        return _shaped(self._T(self._theta_of_r(arr.ravel())), arr.shape)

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
        xg, wg = _gauss(self.N_PANEL)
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
            phi[base], psi[base] = _gauss_pair(s[base], T, w)
        rest = np.flatnonzero(~base)
        if rest.size:
            # the points that share a subdivision share its rule: one matrix product per rule
            # (along a Bromwich line |s| grows slowly, so thousands of points need a few dozen rules)
            rows, which = np.unique(splits[rest], axis=0, return_inverse=True)
            for j, row in enumerate(rows):
                idx = rest[np.ravel(which) == j]
                th, w = self._rule(row)
                phi[idx], psi[idx] = _gauss_pair(s[idx], self._T(th), w)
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
        log_s = _log(s)
        for T0, kind, sigma, coef in self._critical:
            k = np.arange(coef.size)
            if kind == "end":
                inv = np.exp(-_log(sigma * s))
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


def layer_stay(k, flowing) -> tuple[float, float]:
    """``(k, mean)`` of the flowing-layer stays, checked: Exp(k) when ``flowing`` is None, else the
    finite-mean law ``flowing``, with ``k`` None or equal to 1/flowing.mean (its stays replace Exp(k)).
    The one check of the renewal grains (:func:`memdiff.particles.renewal`) and their reference
    (:func:`memdiff.exact.renewal_modes`)."""
    if flowing is None:
        if k is None:
            raise ValueError("k must be a finite number > 0 (the rate of leaving the flowing layer) when flowing is None, "
                             "got None")
        k = _validate.positive("k", k)
        return k, 1.0 / k
    if not isinstance(flowing, ResidenceLaw):
        raise TypeError(f"flowing must be None or a memdiff.residence.ResidenceLaw, got {flowing!r}")
    mean_f = float(flowing.mean)
    if not (math.isfinite(mean_f) and mean_f > 0):
        raise ValueError(f"flowing must have a finite mean > 0 (a flowing-layer transit is short), got {flowing!r} "
                         f"with mean {mean_f!r}")
    if k is not None and not math.isclose(_validate.positive("k", k), 1.0 / mean_f, rel_tol=1e-12):
        raise ValueError(f"k must be None or 1/flowing.mean = {1.0 / mean_f!r} with a flowing law (its stays "
                         f"replace Exp(k)), got {k!r}")
    return 1.0 / mean_f, mean_f
