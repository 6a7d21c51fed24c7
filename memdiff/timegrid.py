"""Time grids: uniform, or graded towards t = 0 for solutions with a weak singularity there."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _validate

__all__ = ["TimeGrid"]


@dataclass(frozen=True)
class TimeGrid:
    r"""Step times :math:`0 = t_0 < t_1 < \dots < t_N = T`.

    Build one with :meth:`uniform` or :meth:`graded`, or pass any increasing array
    starting at 0.

    Attributes
    ----------
    t : ndarray, shape (n_steps + 1,)
    """

    t: np.ndarray
    grading: float = field(default=1.0, compare=False)

    def __post_init__(self) -> None:
        t = _validate.real_array("t", self.t, ndim=(1,)).copy()
        if t.size < 2 or t[0] != 0.0:
            raise ValueError(f"t must start at 0 and have at least 2 times, got {t[:3]!r}")
        if np.any(np.diff(t) <= 0):
            raise ValueError("t must be strictly increasing")
        t.setflags(write=False)
        object.__setattr__(self, "t", t)

    @classmethod
    def uniform(cls, t_final, n_steps) -> "TimeGrid":
        """``n_steps`` equal steps up to ``t_final``."""
        t_final = _validate.positive("t_final", t_final)
        n_steps = _validate.positive_int("n_steps", n_steps)
        t = t_final * np.arange(n_steps + 1) / n_steps
        t[-1] = t_final
        return cls(t)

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
        t = t_final * (np.arange(n_steps + 1) / n_steps) ** r
        t[-1] = t_final
        return cls(t, grading=r)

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
        tau = self.steps
        return bool(np.all(np.abs(tau - tau.mean()) <= 1e-12 * tau.mean()))
