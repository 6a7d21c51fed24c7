"""Time grids: uniform, or graded towards t = 0 for solutions with a weak singularity there."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from . import _validate

__all__ = ["BUILD_COPIES", "MAX_STEPS", "MEMORY_LIMIT_VARIABLE", "MEMORY_SHARE", "TimeGrid", "check_memory",
           "format_bytes", "memory_limit"]

#: the most steps a run may have (its step times alone take 8 bytes each), if memory allows
#: (:func:`memory_limit`)
MAX_STEPS = 10**9
#: copies of its step times that :meth:`TimeGrid.uniform` and :meth:`TimeGrid.graded` hold at once
#: while a grid is built and checked (measured with tracemalloc: 2.0; it was 4.0)
BUILD_COPIES = 2

#: the environment variable that sets :func:`memory_limit`, in bytes
MEMORY_LIMIT_VARIABLE = "MEMDIFF_MEMORY_LIMIT"
#: without it, the limit is this share of the machine's physical memory
MEMORY_SHARE = 0.5
_CHUNK = 1 << 16  # step times checked at once (512 KiB)


def memory_limit() -> float:
    """The most bytes memdiff plans to hold at once: ``$MEMDIFF_MEMORY_LIMIT`` (bytes) if set and
    not empty, else :data:`MEMORY_SHARE` (half) of the physical memory (``os.sysconf``; no limit
    where that is unknown).

    Time grids and runs estimated above it are refused before anything is allocated
    (:func:`check_memory`): an oversized request fails at once, with its estimate, instead of
    being ended by the OOM killer or failing late with ``MemoryError``."""
    text = os.environ.get(MEMORY_LIMIT_VARIABLE, "").strip()
    if text:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{MEMORY_LIMIT_VARIABLE} must be a finite number of bytes > 0, got {text!r}")
        return value
    try:
        return MEMORY_SHARE * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # not a POSIX system: no limit
        return math.inf


def format_bytes(n: float) -> str:
    """``n`` bytes in binary units to three significant digits, e.g. ``'14.9 GiB'``."""
    for unit, size in (("PiB", 2**50), ("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.3g} bytes"


def check_memory(what: str, nbytes: float, advice, *, detail: str = "") -> None:
    """Refuse ``what`` (a text naming the argument(s), e.g. ``"n_steps = 10: building the time
    grid"``) with a ``ValueError`` when it needs ``nbytes`` above :func:`memory_limit`.

    The message reads "<what> needs <size> (<detail>), above the memory limit of <limit> (<where
    the limit comes from>); <advice>"; ``advice``, the way out, may be a callable of the limit."""
    limit = memory_limit()
    if not nbytes > limit:
        return
    if os.environ.get(MEMORY_LIMIT_VARIABLE, "").strip():
        origin = f"{MEMORY_LIMIT_VARIABLE} = {limit:.3g} bytes"
    else:
        origin = (f"{MEMORY_SHARE:.0%} of the {format_bytes(limit / MEMORY_SHARE)} of physical memory; "
                  f"set {MEMORY_LIMIT_VARIABLE} in bytes to change it")
    advice = advice(limit) if callable(advice) else advice
    raise ValueError(f"{what} needs {format_bytes(nbytes)}{f' ({detail})' if detail else ''}, above the memory limit "
                     f"of {format_bytes(limit)} ({origin}); {advice}")


def _check_build(n_steps: int) -> None:
    """Refuse a uniform or graded grid whose construction does not fit (before it allocates)."""
    per_step = BUILD_COPIES * 8.0
    check_memory(f"n_steps = {n_steps}: building the time grid", per_step * (n_steps + 1),
                 lambda limit: f"use at most {max(int(limit // per_step) - 1, 0)} steps",
                 detail=f"8 bytes a step time, {BUILD_COPIES} copies while it is checked")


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
        if not _increasing(t):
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
            worst = _largest_deviation(t, t[-1] / (t.size - 1))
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
        _check_build(n_steps)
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
        _check_build(n_steps)
        if r == 1.0:
            return cls(_equal_steps(t_final, n_steps), grading=1.0, equal_steps=True)
        # t_final * (arange(N + 1) / N) ** r, in place: the same roundings, one array
        t = np.arange(n_steps + 1, dtype=float)
        t /= n_steps
        t **= r
        t *= t_final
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
    """``t_final * arange(N + 1) / N`` (last time exactly ``t_final``), computed in place: the same
    roundings, one array."""
    t = np.arange(n_steps + 1, dtype=float)
    t *= t_final
    t /= n_steps
    t[-1] = t_final
    return t


def _increasing(t: np.ndarray) -> bool:
    """``all(diff(t) > 0)``, a chunk at a time (no second array of N steps)."""
    return all(bool(np.all(np.diff(t[lo:lo + _CHUNK + 1]) > 0)) for lo in range(0, t.size - 1, _CHUNK))


def _largest_deviation(t: np.ndarray, step: float) -> float:
    """``max |diff(t) - step|``, a chunk at a time."""
    return max(float(np.abs(np.diff(t[lo:lo + _CHUNK + 1]) - step).max()) for lo in range(0, t.size - 1, _CHUNK))


def _built_uniform(t: np.ndarray) -> bool:
    """Whether ``t`` is, bit for bit, one of the usual constructions of equal steps."""
    n, T = t.size - 1, float(t[-1])
    j = np.arange(n + 1)
    for candidate in (T * j / n, T * (j / n), np.linspace(0.0, T, n + 1)):
        candidate[-1] = T
        if np.array_equal(candidate, t):
            return True
    return False
