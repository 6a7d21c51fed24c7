"""Time grids: uniform, or graded towards t = 0 for solutions with a weak singularity there."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _validate

__all__ = ["MAX_STEPS", "TimeGrid"]

#: the most steps a run may have (its step times alone take 8 bytes each)
MAX_STEPS = 10**9


@dataclass(frozen=True, eq=False)
class TimeGrid:
    r"""Step times :math:`0 = t_0 < t_1 < \dots < t_N = T`.

    Build one with :meth:`uniform` or :meth:`graded`, or pass any increasing array
    starting at 0.

    Attributes
    ----------
    t : ndarray, shape (n_steps + 1,)
    is_uniform : bool
        (also the constructor's ``equal_steps``, default: decided from ``t`` as below)
        True for a grid *built* uniform: by :meth:`uniform`, by :meth:`graded` with r = 1, or an
        array equal bit for bit to one of the usual constructions of equal steps
        (``T * arange(N + 1) / N``, ``T * (arange(N + 1) / N)``, ``linspace(0, T, N + 1)``), as a
        grid read back from a file is. Uniformity is decided by construction, not by comparing
        step sizes to a tolerance: rounding in t_j grows with N, so any fixed tolerance classes
        long uniform grids as non-uniform (it did from about 9000 steps).

    Two grids are equal when their step times are equal bit for bit (``==``; hashable alike).
    """

    t: np.ndarray
    grading: float = field(default=1.0, compare=False)
    equal_steps: bool | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        t = _validate.real_array("t", self.t, ndim=(1,)).copy()
        if t.size < 2 or t[0] != 0.0:
            raise ValueError(f"t must start at 0 and have at least 2 times, got {t[:3]!r}")
        if np.any(np.diff(t) <= 0):
            raise ValueError("t must be strictly increasing")
        t.setflags(write=False)
        object.__setattr__(self, "t", t)
        if self.equal_steps is None:
            object.__setattr__(self, "equal_steps", _built_uniform(t))
        elif not isinstance(self.equal_steps, (bool, np.bool_)):
            raise TypeError(f"equal_steps must be a bool or None, got {self.equal_steps!r}")
        else:
            object.__setattr__(self, "equal_steps", bool(self.equal_steps))
            # a claim of equal steps must hold to the rounding of the times themselves (a few ulps of T)
            worst = float(np.abs(np.diff(t) - t[-1] / (t.size - 1)).max())
            if self.equal_steps and worst > 8.0 * np.finfo(float).eps * t[-1]:
                raise ValueError(f"equal_steps: the steps of t differ from t_final/n_steps by up to {worst:.3g}, "
                                 "more than rounding; pass equal_steps=None to decide from t")

    def __eq__(self, other) -> bool:
        if not isinstance(other, TimeGrid):
            return NotImplemented
        return bool(np.array_equal(self.t, other.t))

    def __hash__(self) -> int:
        return hash(self.t.tobytes())

    @classmethod
    def uniform(cls, t_final, n_steps) -> "TimeGrid":
        """``n_steps`` equal steps up to ``t_final``."""
        t_final = _validate.positive("t_final", t_final)
        n_steps = _validate.positive_int("n_steps", n_steps)
        return cls(_equal_steps(t_final, n_steps), equal_steps=True)

    @classmethod
    def graded(cls, t_final, n_steps, grading) -> "TimeGrid":
        r""":math:`t_j = T\,(j/N)^r` with ``grading`` r >= 1 (r = 1 is uniform).

        For a solution that behaves like :math:`t^\alpha` near 0 (the fractional model:
        :math:`E_\alpha(-\lambda t^\alpha) \approx 1 - \lambda t^\alpha/\Gamma(1+\alpha)`), the
        L1 scheme recovers its order 2-α with r = (2-α)/α (Stynes, O'Riordan & Gracia 2017).
        """
        t_final = _validate.positive("t_final", t_final)
        n_steps = _validate.positive_int("n_steps", n_steps)
        r = _validate.real_scalar("grading", grading)
        if not r >= 1.0:
            raise ValueError(f"grading must be a finite number >= 1, got {grading!r}")
        if r == 1.0:
            return cls(_equal_steps(t_final, n_steps), grading=1.0, equal_steps=True)
        t = t_final * (np.arange(n_steps + 1) / n_steps) ** r
        t[-1] = t_final
        return cls(t, grading=r, equal_steps=False)

    @property
    def t_final(self) -> float:
        return float(self.t[-1])

    @property
    def n_steps(self) -> int:
        return self.t.size - 1

    @property
    def steps(self) -> np.ndarray:
        """Step sizes, shape (n_steps,)."""
        return np.diff(self.t)

    @property
    def is_uniform(self) -> bool:
        """True for a grid built with equal steps (see the class docstring)."""
        return self.equal_steps


def _equal_steps(t_final: float, n_steps: int) -> np.ndarray:
    t = t_final * np.arange(n_steps + 1) / n_steps
    t[-1] = t_final
    return t


def _built_uniform(t: np.ndarray) -> bool:
    """Whether ``t`` is, bit for bit, one of the usual constructions of equal steps."""
    n, T = t.size - 1, float(t[-1])
    j = np.arange(n + 1)
    for candidate in (T * j / n, T * (j / n), np.linspace(0.0, T, n + 1)):
        candidate[-1] = T
        if np.array_equal(candidate, t):
            return True
    return False
