"""Checks a scheme makes before its first step: weights finite, the implicit coefficient in the range
where the solve keeps its digits, the work of a direct history affordable, the SOE buildable."""

from __future__ import annotations

import warnings

import numpy as np

from .._stack import caller_stacklevel
from ..quadrature.soe import SOE_MIN_ALPHA

__all__ = ["MAX_DIRECT_BYTES", "MAX_DIRECT_WORK", "MAX_HISTORY_ROUNDING", "MAX_IMPLICIT_COEFFICIENT", "SOE_MIN_ALPHA",
           "WARN_DIRECT_WORK", "check_direct_cost", "check_implicit", "check_soe_alpha",
           "check_weights", "faster_than_direct"]

def check_weights(what: str, arrays, implicit_weight: float) -> None:
    """``what`` reads "<kernel> under scheme '<name>'"."""
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise ValueError(f"kernel {what} gives non-finite weights")
    if not implicit_weight > 0:
        raise ValueError(
            f"kernel {what} gives a non-positive implicit weight {implicit_weight:g}: "
            "its local part must dominate the first step of memory"
        )


#: Largest implicit coefficient r = W0/dz² the exponential rule accepts. Its rounding stays at
#: round-off up to here (measured <= 5e-15 relative at 4 .. 1000 cells, r = 1e20; Fickian and
#: Jeffreys) and grows beyond it (1e-10 at r = 1e24, 1e-5 at 1e30): the flux g^{n-1} W0 on the
#: right-hand side is ~ r times the field.
MAX_IMPLICIT_COEFFICIENT = 1e20
#: History rules (gl, l1, product, soe) keep every past gradient, so their right-hand side
#: carries ~ r times the early field: their relative rounding error is about eps·r/n_cells
#: (measured 0.1 .. 2 times that at 4 .. 1000 cells, r = 1e4 .. 1e16). Refused above this.
MAX_HISTORY_ROUNDING = 1e-8


# SOE_MIN_ALPHA (memdiff.quadrature.soe): below it the SOE of t^(-alpha) needs ~1/alpha trapezoid
# nodes before compression (2.8 s to build at alpha = 1e-5, 34 s at 1e-6, 98 GiB at 1e-8). Refused
# below it, before building.


def check_soe_alpha(kernel, scheme) -> None:
    alpha = kernel.riemann_liouville.alpha
    if alpha < SOE_MIN_ALPHA:
        chosen = "scheme='soe'" if scheme is not None else "scheme=None (which picks 'soe' beyond 2500 steps)"
        raise ValueError(f"{chosen} needs alpha >= {SOE_MIN_ALPHA:g}, got alpha={alpha!r}: its sum of exponentials "
                         f"needs ~1/alpha nodes (measured: 34 s to build at alpha = 1e-6, 98 GiB at 1e-8); use "
                         "scheme='l1', which is accurate down to alpha = 1e-300 (L1 is exact as alpha -> 0)")


def check_implicit(what: str, off: float, grid, history: bool) -> None:
    """Refuse a step whose implicit coefficient r = ``off``/dz² rounds away the answer.

    ``off`` is the largest implicit weight W0 (flux weight times the step) of the run."""
    eps = float(np.finfo(float).eps)
    r = off / grid.dz**2
    if history:
        rounding = eps * r / grid.n_cells
        if not rounding <= MAX_HISTORY_ROUNDING:
            raise ValueError(
                f"kernel {what}: the implicit coefficient W0/dz² = {r:.3g} (W0 = {off:.3g}, dz = {grid.dz:.3g}, "
                f"n_cells = {grid.n_cells}) is too large for a history scheme: its relative rounding error is "
                f"about eps·r/n_cells = {rounding:.2g}, above {MAX_HISTORY_ROUNDING:g}; the supported range is "
                f"r <= {MAX_HISTORY_ROUNDING / eps * grid.n_cells:.3g} here. Use a smaller dt or diffusivity, "
                "or a coarser grid")
    elif not r <= MAX_IMPLICIT_COEFFICIENT:
        raise ValueError(
            f"kernel {what}: the implicit coefficient W0/dz² = {r:.3g} (W0 = {off:.3g}, dz = {grid.dz:.3g}) is "
            f"above {MAX_IMPLICIT_COEFFICIENT:g}, where the implicit solve starts to round away the answer "
            "(measured 1e-10 relative at 1e24, 1e-5 at 1e30); every non-uniform mode then decays by more than "
            f"{MAX_IMPLICIT_COEFFICIENT:g} within one step anyway. Use a smaller dt or diffusivity, or a coarser grid")


#: A direct history above this many multiply-adds is refused (about an hour at the measured
#: 2.7-3.9e8 per second of the compiled loop, 200 cells, 4000-8000 steps, 2-core machine) ...
MAX_DIRECT_WORK = 1e12
#: ... and above this one warns (about half a minute).
WARN_DIRECT_WORK = 1e10
#: A direct history whose stored gradients, (n_steps + 1)·(n_cells - 1) doubles, exceed this is refused.
MAX_DIRECT_BYTES = 4 * 2**30


def faster_than_direct(kernel) -> str:
    """What to run instead of a direct history for ``kernel`` (the advice of a refusal)."""
    if kernel.riemann_liouville is not None:
        return ("scheme='soe' gives the same L1 answer to its tol (default 1e-10) with O(N M) work and memory, "
                "M ~ 30-40 exponentials (scheme=None picks it beyond 2500 steps)")
    if kernel.exponential_sum() is not None:
        return "scheme='exponential' is exact for this kernel's exponential sum with O(N) work and O(1) memory per face"
    return "use fewer steps (a coarser dt)"


def check_direct_cost(kernel, scheme: str, n_steps: int, n_cells: int) -> None:
    r"""Refuse (``ValueError``) or warn (``RuntimeWarning``) before a direct history is built.

    A direct history keeps the face gradients of every step, :math:`8(N+1)(n_	ext{cells}-1)`
    bytes, and sums over all of them at every step, :math:`N^2(n_	ext{cells}-1)/2`
    multiply-adds (plus :math:`N^2/2` for the L1 weights): above :data:`MAX_DIRECT_WORK` or
    :data:`MAX_DIRECT_BYTES` it is refused, above :data:`WARN_DIRECT_WORK` it warns. Both name
    the estimate and the faster scheme for the kernel.
    """
    work = 0.5 * float(n_steps) ** 2 * n_cells
    memory = 8.0 * (n_steps + 1) * (n_cells - 1)
    faster = faster_than_direct(kernel)
    estimate = (f"scheme {scheme!r} with {n_steps} steps on {n_cells} cells keeps a direct history: about {work:.2g} "
                f"multiply-adds (~{work / 3e8:.2g} s at 3e8/s) and {memory / 2**30:.3g} GiB of stored gradients")
    if work > MAX_DIRECT_WORK or memory > MAX_DIRECT_BYTES:
        raise ValueError(f"{estimate}, above the limits {MAX_DIRECT_WORK:.0e} multiply-adds and "
                         f"{MAX_DIRECT_BYTES / 2**30:g} GiB; {faster}")
    if work > WARN_DIRECT_WORK:
        warnings.warn(f"{estimate}; {faster}", RuntimeWarning, stacklevel=caller_stacklevel())
