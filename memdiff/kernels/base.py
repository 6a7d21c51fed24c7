"""The memory-kernel contract.

A kernel K(t) enters the flux as

.. math:: q(z,t) = -\\int_0^t K(t-t')\\,\\partial_z c(z,t')\\,dt'.

memdiff splits every kernel into a *local* part :math:`2D_\\text{loc}\\delta(t)`
(half of the delta falls inside [0, t], giving :math:`-D_\\text{loc}\\partial_z c`)
and a *regular* part :math:`K_\\text{reg}(t)`, t > 0. A kernel may also offer

- an exponential sum :math:`K_\\text{reg}(t) = \\sum_i w_i e^{-a_i t}` (exact,
  O(1)-memory history: the ``"exponential"`` rule), or
- a Riemann-Liouville form :math:`q = -D_\\alpha\\,{}_0\\mathcal D_t^{1-\\alpha}\\partial_z c`
  (the ``"gl"`` and ``"l1"`` rules), or
- a Laplace transform :math:`\\hat K(s)` (:meth:`~MemoryKernel.laplace`: the Laplace-exact
  references of :mod:`memdiff.exact`, and ``"exponential"`` with a fitted sum when the memory
  is completely monotone, :func:`memdiff.quadrature.fitted.fittable`).

Any kernel whose regular part is integrable at 0 runs through ``"product"``.

A kernel that is no convolution at all but a *local flux with a time-dependent diffusivity*,
:math:`q = -D(t)\\,\\partial_z c`, offers instead a :attr:`~MemoryKernel.time_change`
:math:`\\theta(t) = \\int_0^t D`, in whose clock the problem is the heat equation
:math:`\\partial c/\\partial\\theta = \\partial^2 c/\\partial z^2` (exact: the walls do not move).
That unlocks the ``"time_change"`` scheme and only it: every convolution scheme refuses such a
kernel (:meth:`memdiff.schemes.Scheme.accepts`), whatever its other methods say.

A kernel knows nothing about grids or time steps.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

__all__ = ["MemoryKernel", "ExponentialSum", "RiemannLiouville"]


@dataclass(frozen=True)
class ExponentialSum:
    """:math:`\\sum_i w_i e^{-a_i t}` with ``weights`` w_i and ``rates`` a_i >= 0."""

    weights: np.ndarray
    rates: np.ndarray

    def __post_init__(self) -> None:
        w = np.atleast_1d(np.asarray(self.weights, dtype=float))
        a = np.atleast_1d(np.asarray(self.rates, dtype=float))
        if w.ndim != 1 or w.shape != a.shape:
            raise ValueError(f"weights and rates must be 1-D of equal length, got shapes {w.shape} and {a.shape}")
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(a))):
            raise ValueError("weights and rates of an exponential sum must be finite")
        if np.any(a < 0):
            raise ValueError(f"rates of an exponential sum must be >= 0, got {a[a < 0][0]!r}")
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "rates", a)

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.exp(-np.multiply.outer(t, self.rates)) @ self.weights


@dataclass(frozen=True)
class RiemannLiouville:
    """The flux :math:`q = -D_\\alpha\\,{}_0\\mathcal D_t^{1-\\alpha}\\partial_z c` (0 < alpha < 1)."""

    D_alpha: float
    alpha: float


class MemoryKernel(ABC):
    """Base class of memory kernels. Subclass it, then :func:`memdiff.kernels.register` it.

    Subclasses are usually frozen dataclasses whose fields are the kernel's
    parameters; :attr:`params` returns them. They implement :meth:`regular`
    and, where it applies, override :attr:`local_diffusivity`,
    :meth:`exponential_sum`, :attr:`riemann_liouville`, :attr:`integrable`, :meth:`laplace`,
    or :attr:`time_change` (see the module docstring for what each unlocks).
    """

    #: registry name
    name: ClassVar[str] = ""
    #: allowed open interval (lo, hi) of each parameter, for fitting (:mod:`memdiff.fit`);
    #: a parameter not listed is unbounded
    parameter_bounds: ClassVar[dict[str, tuple[float, float]]] = {}

    @property
    def local_diffusivity(self) -> float:
        """:math:`D_\\text{loc}` of the local part :math:`2D_\\text{loc}\\delta(t)` (default 0)."""
        return 0.0

    @abstractmethod
    def regular(self, t) -> np.ndarray:
        """The regular part :math:`K_\\text{reg}(t)` for t > 0 (vectorised)."""

    def __call__(self, t) -> np.ndarray:
        return self.regular(t)

    def exponential_sum(self) -> ExponentialSum | None:
        """The exact exponential-sum form of the regular part, if there is one."""
        return None

    def laplace(self, s) -> np.ndarray:
        r"""The Laplace transform :math:`\hat K(s) = \int_0^\infty e^{-st} K(t)\,dt`, local part
        included (:math:`2D_\text{loc}\delta` gives :math:`D_\text{loc}`, half of the delta falling
        inside [0, t]), for complex ``s``: in the right half-plane, and continued analytically into
        the plane cut along the negative real axis where the numerical inversions of
        :mod:`memdiff.exact` evaluate it. Optional: a kernel without it raises NotImplementedError,
        and the Laplace-exact references (:func:`memdiff.exact.laplace_modes`) refuse it."""
        raise NotImplementedError(f"{type(self).__name__} has no Laplace transform (MemoryKernel.laplace is optional)")

    @property
    def has_laplace(self) -> bool:
        """Whether :meth:`laplace` is implemented (overridden from :class:`MemoryKernel`)."""
        return type(self).laplace is not MemoryKernel.laplace

    @property
    def riemann_liouville(self) -> RiemannLiouville | None:
        """The Riemann-Liouville form of the flux, if the kernel is a pure power law."""
        return None

    @property
    def time_change(self) -> Callable[[np.ndarray], np.ndarray] | None:
        r"""For a kernel whose flux is local with a time-dependent diffusivity, :math:`q = -D(t)\,\partial_z c`:
        the clock :math:`\theta(t) = \int_0^t D(s)\,ds`, a vectorised callable (array of times t >= 0 →
        array of the same shape) with :math:`\theta(0) = 0`, strictly increasing and finite, such that the
        problem is :math:`\partial c/\partial\theta = \partial^2 c/\partial z^2`. None (the default) for a
        convolution kernel. A kernel with one runs under scheme ``"time_change"`` only; its
        :attr:`local_diffusivity`, :meth:`regular` and :meth:`exponential_sum` do not describe its flux."""
        return None

    @property
    def integrable(self) -> bool:
        """Whether the regular part is integrable at t = 0 (needed by ``"product"``)."""
        return True

    @property
    def params(self) -> dict[str, float]:
        """The kernel's parameters, name → value."""
        if dataclasses.is_dataclass(self):
            return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}({args})"
