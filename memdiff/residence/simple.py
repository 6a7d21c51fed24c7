"""Bed laws in closed form: :class:`Exponential`, :class:`Gamma`, :class:`Deterministic` and the
empirical law of measured times, :class:`Empirical`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import ClassVar

import numpy as np

from .. import _validate
from ._complex import h_exp, log1p, pow1p_minus1_over
from .base import ResidenceLaw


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
        return -self.scale * pow1p_minus1_over(s * self.scale, -self.shape)

    def _laplace_pdf(self, s):
        return np.exp(-self.shape * log1p(s * self.scale))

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
        return self.tau * h_exp(s, self.tau)[0]

    def _laplace_pdf(self, s):
        return h_exp(s, self.tau)[1]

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
            h, e = h_exp(s[i:i + step, None], self._times_)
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
