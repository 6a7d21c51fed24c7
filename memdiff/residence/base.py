"""The contract of a bed residence-time law (:class:`ResidenceLaw`), its argument handling, and
the check of the flowing-layer stays (:func:`layer_stay`)."""

from __future__ import annotations

import math
import numbers
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from .. import _validate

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


def shaped(values: np.ndarray, shape: tuple) -> np.ndarray:
    """``values`` (flat) in ``shape``; a numpy scalar for shape ()."""
    return values.reshape(shape)[()]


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
        return shaped(self._survival(arr.ravel()), arr.shape)

    def cdf(self, t):
        r""":math:`P(T \le t) = 1 - \Phi(t)`."""
        return 1.0 - self.survival(t)

    def pdf(self, t):
        r"""Density :math:`\psi(t)` of the absolutely continuous part (0 for a purely atomic law)."""
        arr = _times(t)
        return shaped(self._pdf(arr.ravel()), arr.shape)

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
        return shaped(out, z.shape)

    def laplace_pdf(self, s):
        r""":math:`\hat\psi(s) = E[e^{-sT}] = 1 - s\hat\Phi(s)` (formed without the subtraction)."""
        z = _laplace_points(s)
        flat = z.ravel()
        out = np.ones(flat.shape, dtype=complex)
        nz = flat != 0
        if np.any(nz):
            out[nz] = self._laplace_pdf(flat[nz])
        return shaped(out, z.shape)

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
