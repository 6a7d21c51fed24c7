r"""What a time discretisation of the memory flux is: the :class:`Scheme` contract.

Every scheme advances the finite-volume field of :mod:`memdiff.solver` over chunks of steps,

.. math:: (I - W_0 L)\,\delta^n = \ell\,\delta^{n-1} + \nabla\!\cdot(H^n + W_0 g^{n-1}) + S^n,

:math:`\delta^n = c^n - c^{n-1}`, :math:`g` the face gradients, :math:`W_0` the implicit weight and
:math:`H^n` the history of its convolution rule. A scheme class declares what it can run
(:meth:`Scheme.supports`, :attr:`Scheme.graded`, :attr:`Scheme.options`) and the shapes of its
state (:meth:`Scheme.state_shapes`, so that a checkpoint is checked before any array is
allocated); an instance owns its weights and its state (:attr:`Scheme.state`, every array the
run needs to continue, serialised by :meth:`Scheme.dump_state` / :meth:`Scheme.load_state`) and
advances it (:meth:`Scheme.advance`). The time loop around it (saves, sources by chunk,
progress, Ctrl-C, checkpoints) is :mod:`memdiff.integrator`'s; the weights themselves are the
pure functions of :mod:`memdiff.quadrature`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from .. import _backend

__all__ = ["Scheme", "refusal", "time_changed"]


def time_changed(kernel) -> bool:
    """Whether ``kernel`` offers a :attr:`~memdiff.kernels.MemoryKernel.time_change` (a kernel class
    written before the attribute existed, not subclassing MemoryKernel, counts as without)."""
    return getattr(kernel, "time_change", None) is not None


def refusal(scheme: str, kernel) -> str:
    """Why scheme ``scheme``, a convolution scheme, does not run the time-changed ``kernel``."""
    return (f"scheme {scheme!r} does not support kernel {type(kernel).__name__} ({kernel!r}): its flux is local with "
            "a time-dependent diffusivity, not a convolution (kernel.time_change is set), and only scheme "
            "'time_change' runs it, as the heat equation in the clock theta(t)")


class Scheme(ABC):
    """A time discretisation of the memory flux. Subclass, then :func:`memdiff.schemes.register`.

    Parameters
    ----------
    kernel : MemoryKernel
        One that :meth:`supports` accepts.
    grid : Grid
    time_grid : TimeGrid
        Uniform, or graded when :attr:`graded` is True.
    c : ndarray, shape (n_cells,)
        The field at ``time_grid.t[0]``; the scheme keeps it (as ``state["c"]``) and advances it in place.
    source : callable or None
        ``s(t, z)`` (see :func:`memdiff.solve`); the scheme decides how it enters a step.
    backend : "numba", "numpy" or None
        Which implementation of the compiled loops runs (:mod:`memdiff._backend`).
    **options
        The scheme's own keyword options, named in :attr:`options` (e.g. ``tol`` of ``soe``).
    """

    #: registry name (``solve(..., scheme=name)``)
    name: ClassVar[str]
    #: observed order in Δt for smooth-in-time solutions (documentation; tests measure it)
    order: ClassVar[str] = "?"
    #: runs on non-uniform step times (a graded :class:`~memdiff.TimeGrid`)
    graded: ClassVar[bool] = False
    #: keyword options :func:`memdiff.solve` passes through, e.g. ``("tol",)``; None values are omitted
    options: ClassVar[tuple[str, ...]] = ()
    #: runs kernels with a :attr:`~memdiff.kernels.MemoryKernel.time_change` (a local flux with a
    #: time-dependent diffusivity, no convolution); every scheme without it refuses them (:meth:`accepts`)
    runs_time_change: ClassVar[bool] = False

    @classmethod
    @abstractmethod
    def supports(cls, kernel) -> bool:
        """Whether this scheme can apply ``kernel``."""

    @classmethod
    def accepts(cls, kernel) -> bool:
        """Whether this scheme may run ``kernel``: :meth:`supports` it, and the kernel has no
        :attr:`~memdiff.kernels.MemoryKernel.time_change` unless the scheme :attr:`runs_time_change`.

        The registry (:func:`memdiff.schemes.available`, :func:`~memdiff.schemes.select`) and
        :func:`memdiff.solver.build_scheme` ask this, never :meth:`supports` alone: a time-changed
        kernel is no convolution, and a convolution scheme would read its zero memory and
        meaningless local part as a kernel of its own (every scheme registered by a user included)."""
        if time_changed(kernel) and not cls.runs_time_change:
            return False
        return bool(cls.supports(kernel))

    @classmethod
    @abstractmethod
    def state_shapes(cls, kernel, n_cells: int, time_grid, **options) -> dict[str, tuple[int, ...]]:
        """The shape of every array of :attr:`state` for this run, ``"c"`` first, derived from the
        run's description alone (a checkpoint reader allocates nothing before checking them)."""

    def __init__(self, kernel, grid, time_grid, c, *, source=None, backend=None, **options):
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            allowed = ", ".join(self.options) if self.options else "none"
            raise TypeError(f"scheme {self.name!r} takes no option(s) {', '.join(unknown)} (its options: {allowed})")
        if time_changed(kernel) and not self.runs_time_change:
            raise ValueError(refusal(self.name, kernel))
        self.kernel = kernel
        self.grid = grid
        self.time_grid = time_grid
        self.source = source
        self.loops = _backend.get(backend)
        self.state: dict[str, np.ndarray] = {"c": c}

    @abstractmethod
    def advance(self, n0: int, n1: int) -> int:
        """Advance the state from step ``n0`` to step ``n1`` (absolute indices into ``time_grid.t``).

        Returns the loops' status: ``OK`` (-1), or the index of the first step whose state was
        not finite. Chunking never changes the result: ``advance(0, 5); advance(5, 9)`` equals
        ``advance(0, 9)`` bit for bit."""

    @property
    def settings(self) -> dict:
        """The options as they ran (defaults filled in), recorded with the solution and checkpoints."""
        return {}

    def dump_state(self) -> dict[str, np.ndarray]:
        """Every array the run needs to continue, by name (the arrays themselves, not copies)."""
        return dict(self.state)

    def load_state(self, arrays: dict) -> None:
        """Overwrite the state with ``arrays`` (as from :meth:`dump_state`); names and shapes must match."""
        missing = sorted(set(self.state) - set(arrays))
        extra = sorted(set(arrays) - set(self.state))
        if missing or extra:
            raise ValueError(f"scheme {self.name!r}: state arrays {sorted(self.state)} expected, "
                             f"got {sorted(arrays)} (missing {missing}, unexpected {extra})")
        for key, target in self.state.items():
            value = np.asarray(arrays[key], dtype=float)
            if value.shape != target.shape:
                raise ValueError(f"scheme {self.name!r}: state array {key!r} must have shape {target.shape}, "
                                 f"got {value.shape}")
            np.copyto(target, value)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} for {self.kernel!r}, {self.time_grid.n_steps} steps>"
