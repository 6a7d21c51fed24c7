"""What the samplers of :mod:`memdiff.particles` share: the checks of their common arguments
(t, L, x0, mobile0, seed), the fold onto [-L, L] and the read-only :class:`ParticleSample` they return."""

from __future__ import annotations

import math
import numbers
import types

import numpy as np

from .. import _validate
from .sample import ParticleSample

# -- argument checks ----------------------------------------------------------------


def output_times(t) -> np.ndarray:
    return np.atleast_1d(_validate.nonnegative_times("t", t, increasing="weakly")).copy()


def half_length(L) -> float:
    if isinstance(L, numbers.Real) and not isinstance(L, bool) and L == math.inf:
        return math.inf
    return _validate.positive("L", L)


def initial_positions(x0, n: int, L: float) -> np.ndarray:
    x0 = _validate.real_array("x0", x0, ndim=(0, 1))
    if x0.ndim == 1 and x0.shape != (n,):
        raise ValueError(f"x0 must be a scalar or have shape ({n},), got shape {x0.shape}")
    if np.any(np.abs(x0) > L):
        bad = float(x0[np.abs(x0) > L].ravel()[0]) if x0.ndim else float(x0)
        raise ValueError(f"x0 must lie in [-L, L] = [{-L:g}, {L:g}], got {bad!r} in it")
    return np.array(np.broadcast_to(x0, (n,)), dtype=float)


def initial_states(mobile0, n: int) -> np.ndarray:
    arr = np.asarray(mobile0)
    if arr.dtype != np.bool_:
        raise TypeError(f"mobile0 must be None, a bool or a bool array, got dtype {arr.dtype}")
    if arr.ndim not in (0, 1) or (arr.ndim == 1 and arr.shape != (n,)):
        raise ValueError(f"mobile0 must be a bool or have shape ({n},), got shape {arr.shape}")
    return np.array(np.broadcast_to(arr, (n,)))


def generator(seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        return np.random.default_rng()
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise TypeError(f"seed must be None, an integer >= 0 or a numpy.random.Generator, got {seed!r}")
    if seed < 0:
        raise ValueError(f"seed must be None, an integer >= 0 or a numpy.random.Generator, got {seed!r}")
    return np.random.default_rng(int(seed))


def fold(y: np.ndarray, L: float) -> tuple[np.ndarray, np.ndarray]:
    """The fold of the compiled loops for an array: the positions in [-L, L], and y reduced modulo
    4L into [-L, 3L) for the next step. A y already in [-L, 3L) is kept bit for bit, so a grain
    that stays in the bed keeps its position exactly."""
    reduced = np.where((-L <= y) & (y < 3.0 * L), y, np.mod(y + L, 4.0 * L) - L)
    return np.where(reduced > L, 2.0 * L - reduced, reduced), reduced


def make_sample(model, t, x, x0, mobile, L, params, seed) -> ParticleSample:
    for a in (t, x, x0, mobile):
        if a is not None:
            a.setflags(write=False)
    return ParticleSample(model=model, t=t, x=x, x0=x0, mobile=mobile, L=L,
                          params=types.MappingProxyType(params), seed=seed)
