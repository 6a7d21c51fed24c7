r"""Monte Carlo of tagged grains on the tumbler, exact in time.

Three microscopic models whose densities are the continuum models of memdiff:

* :func:`two_state` -- each grain is mobile (Brownian, diffusivity D) or frozen, and
  switches mobile -> frozen at rate k and back at rate kβ: the two-species model of
  Eq. (1) (``react_diff``), whose mobile/frozen densities are c_d/c_nd.
* :func:`renewal` -- the mobile-immobile renewal model (``DESIGN.md`` §6): exponential (or any)
  flowing-layer stays alternating with bed stays drawn from a :mod:`memdiff.residence` law, whose
  mobile concentration obeys the memory-flux equation with :class:`memdiff.kernels.MobileImmobile`.
* :func:`ctrw` -- a continuous-time random walk with Mittag-Leffler waiting times and
  Gaussian jumps, whose density converges (as the time scale τ -> 0) to the
  time-fractional model Eq. (25) (``tfrac_de``).

and two Gaussian processes with :math:`\langle (x-x_0)^2\rangle = 2Kt^\alpha` on the free line and
non-Gaussian parameter :math:`\alpha_2 = 0`, anomalous truths that no memory-flux model describes
(for testing whether a fitted model is adequate):

* :func:`fbm` -- fractional Brownian motion, stationary correlated increments (Davies-Harte on
  equally spaced times, a Cholesky factor otherwise);
* :func:`sbm` -- scaled Brownian motion, Brownian motion on the clock :math:`Kt^\alpha`:
  independent increments.

The two have the same one-time density at every t (the heat kernel at :math:`\theta = Kt^\alpha`)
and differ in their two-time statistics. Both are exact in distribution at any output times.

No time step: switching and renewal times are drawn exactly, and the displacement
between two output times is one Gaussian with the summed variance. Each grain keeps
an unfolded coordinate y (free motion on the line); the reported position is

.. math::

    u = (y + L) \bmod 4L,\qquad u \leftarrow 4L - u \text{ if } u > 2L,\qquad x = u - L,

which maps free Brownian motion onto reflected Brownian motion on [-L, L] (method of
images) and a walk with symmetric jumps onto the mirror-reflecting walk, so the walls
conserve grains by construction. ``L = math.inf`` is the free line.

The loops are compiled (:mod:`memdiff._numba`; ``backend="numpy"`` runs their twins in :mod:`memdiff._loops`) and
hold nothing but the outputs, so 10^6 grains need only ``n_t * n_particles`` values. :func:`fbm` and
:func:`sbm` are NumPy, in blocks of grains: the outputs plus a bounded work array.

The package: :mod:`.sample` (:class:`ParticleSample`), :mod:`.memory_flux` (:func:`two_state`,
:func:`renewal`, :func:`ctrw`), :mod:`.gaussian` (:func:`fbm`, :func:`sbm`), ``_costs`` (the work
budgets, re-exported here, and the checks made before a loop starts; the samplers read the budgets
there) and ``_common`` (the common arguments, the fold, the read-only result).
"""

from ._costs import (  # noqa: F401  (the budgets, part of the API; not in __all__, as before)
    CHOLESKY_FLOPS,
    CTRW_CHUNK_EVENTS,
    CTRW_MAX_EVENTS,
    CTRW_RATE,
    CTRW_WARN_EVENTS,
    DAVIES_HARTE_RATE,
    EXPECTED_JUMPS,
    FBM_MAX_CHOLESKY_TIMES,
    GAUSSIAN_BLOCK_VALUES,
    GAUSSIAN_MAX_SECONDS,
    GAUSSIAN_MAX_VALUES,
    GAUSSIAN_WARN_SECONDS,
    MAX_SPREAD_PER_INTERVAL,
    RENEWAL_BLOCK_PAIRS,
    RENEWAL_MAX_SECONDS,
    RENEWAL_PASS_SECONDS,
    RENEWAL_RATE,
    RENEWAL_WARN_SECONDS,
    SBM_RATE,
    TWO_STATE_CHUNK_EVENTS,
    TWO_STATE_MAX_EVENTS,
    TWO_STATE_RATE,
    TWO_STATE_WARN_EVENTS,
)
from .gaussian import fbm, sbm
from .memory_flux import RENEWAL_STARTS, ctrw, renewal, two_state  # noqa: F401  (RENEWAL_STARTS)
from .sample import SPECIES, ParticleSample  # noqa: F401  (SPECIES)

__all__ = ["ParticleSample", "ctrw", "fbm", "renewal", "sbm", "two_state"]
