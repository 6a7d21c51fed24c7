r"""``"time_change"``: a local flux with a time-dependent diffusivity, solved as the heat equation
in its own clock.

For :math:`q = -D(t)\,\partial_z c` with no-flux walls at fixed :math:`\pm L`, the clock
:math:`\theta(t) = \int_0^t D(s)\,ds` (the kernel's :attr:`~memdiff.kernels.MemoryKernel.time_change`)
gives :math:`\partial c/\partial\theta = \partial^2 c/\partial z^2` exactly: in the continuum, and on
memdiff's grid, where the semi-discrete solution is :math:`c(t) = e^{\theta(t) A} c_0` with A the
finite-volume Neumann Laplacian. The scheme runs the ``"exponential"`` scheme on the unit-diffusivity
Fickian problem at the step times :math:`\theta(t_n)` (variable-step BDF2, its first step as geometric
backward-Euler sub-steps; a step of θ of twice the mean or more is cut into mean steps) and
hands it its state: checkpoints and :func:`memdiff.resume` work as for any scheme, bit for bit.
"""

from __future__ import annotations

import numpy as np

from ..kernels import Fickian
from ..timegrid import TimeGrid
from .base import Scheme, time_changed
from .exponential import ExponentialScheme

__all__ = ["MAX_STEP_RATIO", "TimeChangeScheme"]

#: the problem in the clock theta: unit diffusivity, no memory
_HEAT = Fickian(1.0)
#: a step of the clock of at least this many mean steps theta(T)/N is cut into mean steps (:meth:`TimeChangeScheme.heat_grid`)
MAX_STEP_RATIO = 2.0


class TimeChangeScheme(Scheme):
    r"""The heat equation in the clock :math:`\theta(t)` of a time-changed kernel, by the
    ``"exponential"`` scheme at the step times :math:`\theta_n = \theta(t_n)`.

    Second order in the steps of θ: the error is :math:`O(\max_n \Delta\theta_n^2)` for smooth data.
    The steps of the clock can be far from those of t: for :math:`\theta = K t^\alpha`
    (:class:`~memdiff.kernels.GaussianAnomalous`) with α < 1 on uniform t the first is
    :math:`K\Delta t^\alpha`, and the error would fall only like :math:`\Delta t^{2\alpha}` (measured
    order 0.85-0.95 at α = 1/2). So a step of θ of :data:`MAX_STEP_RATIO` or more times the mean step
    :math:`\theta(T)/N` is cut into mean steps (:meth:`heat_grid`; at most 2N steps in all): the run is
    second order in 1/N for any clock on any time grid. The heat run's state at step n of t is its
    state at the end of the n-th step of θ, so saves, checkpoints and :func:`memdiff.resume` see
    the steps of t.

    A source is refused: in the clock θ it would enter as :math:`s/D(t)`, which the kernel's
    contract does not give (its inverse clock is unknown) and which is singular at t = 0.
    """

    name = "time_change"
    order = ExponentialScheme.order
    graded = True
    runs_time_change = True

    @classmethod
    def supports(cls, kernel) -> bool:
        return time_changed(kernel)

    @classmethod
    def clock(cls, kernel, time_grid: TimeGrid) -> np.ndarray:
        r"""The step times :math:`\theta(t_n)`, shape (n_steps + 1,), checked: of the shape of
        ``time_grid.t``, finite, :math:`\theta(0) = 0` and strictly increasing (``ValueError`` naming
        the kernel and the first step that is not)."""
        t = time_grid.t
        with np.errstate(all="ignore"):  # an overflow is reported below as a non-finite clock
            theta = np.array(kernel.time_change(t.copy()), dtype=float)
        what = f"kernel {kernel!r} under scheme {cls.name!r}: its time_change theta(t)"
        if theta.shape != t.shape:
            raise ValueError(f"{what} must return an array shaped like t {t.shape}, got {theta.shape}")
        bad = ~np.isfinite(theta)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise ValueError(f"{what} must be finite, got {float(theta[i])!r} at t = {t[i]:.6g} (step {i}); rescale time "
                             "or the kernel's parameters")
        if theta[0] != 0.0:
            raise ValueError(f"{what} must be 0 at t = 0, got {float(theta[0])!r}")
        flat = np.diff(theta) <= 0
        if np.any(flat):
            i = int(np.argmax(flat)) + 1
            raise ValueError(f"{what} must increase strictly over the step times, but theta(t_{i}) = {float(theta[i])!r} "
                             f"<= theta(t_{i - 1}) = {float(theta[i - 1])!r} (t_{i} = {t[i]:.6g}): the clock does not resolve "
                             "that step (it rounds away or underflows); use larger steps near t = 0 or rescale time")
        return theta

    @classmethod
    def heat_grid(cls, kernel, time_grid: TimeGrid) -> tuple[TimeGrid, np.ndarray]:
        r"""``(grid, index)``: the step times in θ on which the heat equation runs, and, shape
        (n_steps + 1,), the index into them of each :math:`\theta(t_n)` (``grid.t[index] == clock``).

        With :math:`s = \theta(T)/N` the mean step of the clock, a step
        :math:`\Delta\theta_n \ge` :data:`MAX_STEP_RATIO` :math:`s` is cut into
        :math:`m_n = \lfloor\Delta\theta_n/s\rfloor` parts: :math:`m_n - 1` of exactly s, the last
        one in [s, 2s). Every step of the heat run is then shorter than 2s, a cut makes no step
        grow on its neighbour by more than a factor 2 or the clock's own ratio (the variable-step
        BDF2 is stable up to 1 + √2 and takes backward Euler beyond 2), there are at most 2N
        steps, and the parts, the first step's included, scale exactly with 1/N: equal parts of
        each long step, :math:`\Delta\theta_n/\lceil\Delta\theta_n/h\rceil`, vary erratically in
        (h/2, h] with N, and so did the error (measured orders 1.6-2.1 from one N to the next)."""
        theta = cls.clock(kernel, time_grid)
        steps = np.diff(theta)
        s = theta[-1] / steps.size
        with np.errstate(invalid="ignore"):  # MAX_STEP_RATIO = inf: nothing is split
            parts = np.where(steps >= MAX_STEP_RATIO * s, np.floor(steps / s), 1.0).astype(np.int64)
        index = np.concatenate([[0], np.cumsum(parts)])
        if index[-1] == steps.size:
            return TimeGrid(theta), index
        k = np.arange(1, index[-1] + 1) - np.repeat(index[:-1], parts)  # 1 .. m_n within step n
        inner = np.concatenate([[0.0], np.repeat(theta[:-1], parts) + s * k])
        inner[index] = theta  # each step's end is the clock's own time: its last part takes the remainder
        return TimeGrid(inner), index

    @classmethod
    def state_shapes(cls, kernel, n_cells, time_grid, **options):
        return ExponentialScheme.state_shapes(_HEAT, n_cells, cls.heat_grid(kernel, time_grid)[0])

    def __init__(self, kernel, grid, time_grid, c, *, source=None, backend=None, **options):
        super().__init__(kernel, grid, time_grid, c, source=source, backend=backend, **options)
        if source is not None:
            raise ValueError(f"source: scheme {self.name!r} takes no source (kernel {kernel!r}): in the clock theta it "
                             "would enter as s/D(t), singular at t = 0 and unknown without the inverse clock; "
                             f"got {source!r}")
        #: the step times in theta on which the heat equation runs, and the index of each theta(t_n) in them
        self.clock_grid, self.clock_index = self.heat_grid(kernel, time_grid)
        try:
            self._heat = ExponentialScheme(_HEAT, grid, self.clock_grid, c, backend=backend)
        except ValueError as exc:
            raise ValueError(f"kernel {kernel!r} under scheme {self.name!r}, run as the heat equation in theta up to "
                             f"theta(t_final) = {self.clock_grid.t_final:.6g}: {exc}") from None
        # one dict: the heat run advances the arrays the integrator saves and a checkpoint stores
        self.state = self._heat.state

    def advance(self, n0, n1):
        index = self.clock_index
        status = self._heat.advance(int(index[n0]), int(index[n1]))
        if status == self.loops.OK:
            return status
        # the heat run's first non-finite step lies inside step n of t, the first whose end is at or after it
        return int(np.searchsorted(index, status, side="left"))

    def dump_state(self):
        return self._heat.dump_state()
