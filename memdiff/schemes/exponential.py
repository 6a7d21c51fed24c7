"""``"exponential"``: variable-step BDF2 in the flux with the exact recursive history of an
exponential-sum kernel (Fickian, Jeffreys, mobile-immobile sums, user sums)."""

from __future__ import annotations

import numpy as np

from .. import integrator
from ..quadrature import Exponential, exponential_phi
from ._checks import check_implicit, check_weights
from .base import Scheme


class ExponentialScheme(Scheme):
    r"""BDF2 in the flux (second order, L-stable) on any step times, with the history
    :math:`q = -[D_\text{loc} g + \sum_i w_i H_i]`, :math:`H_i' = g - a_i H_i`, integrated exactly
    for g piecewise linear in time (:func:`~memdiff.quadrature.exponential_phi`): O(M) work
    and memory per face and step.

    Step 1 is replaced by geometric backward-Euler sub-steps (:func:`memdiff.integrator.start_substeps`)
    that resolve the initial layer of stiff modes; BDF2 then lags the whole first step.
    Crank-Nicolson would also be second order, but it multiplies stiff modes by about -1 every
    step: on non-smooth data with dt >> dz²/D or dt >> 1/k it leaves ringing that never dies.
    """

    name = "exponential"
    order = Exponential.order
    graded = True

    @classmethod
    def supports(cls, kernel) -> bool:
        return Exponential.supports(kernel)

    @classmethod
    def state_shapes(cls, kernel, n_cells, time_grid, **options):
        modes = kernel.exponential_sum().weights.size
        return {"c": (n_cells,), "g_prev": (n_cells - 1,), "H": (modes, n_cells - 1), "delta": (n_cells,)}

    def __init__(self, kernel, grid, time_grid, c, *, source=None, backend=None, **options):
        super().__init__(kernel, grid, time_grid, c, source=source, backend=backend, **options)
        t = time_grid.t.copy()  # writable: numba types read-only arrays differently (one signature per loop)
        steps = np.diff(t)
        plan = self.make_plan(float(steps[0]), time_grid.n_steps)
        what = f"{kernel!r} under scheme {self.name!r}"
        # the implicit weight / w = local + sum_m w_m phi0_m(tau) is monotone in tau: check both ends
        for tau in (float(steps.min()), float(steps.max())):
            phi0, _ = exponential_phi(plan.rates, tau)
            check_weights(what, (plan.weights, plan.rates, phi0), plan.local + float(plan.weights @ phi0))
        check_implicit(what, tau * (plan.local + float(plan.weights @ phi0)), grid, False)
        dz = grid.dz
        stiffness = plan.local * (2.0 / dz) ** 2 + plan.stiffest_rate
        # Beyond 2^62/dt the start takes its maximum of 60 sub-steps whatever the stiffness: the cap
        # changes nothing but keeps dt/h1 finite (k(1+beta) up to 1.8e308, where 0.25/stiffness is subnormal)
        stiffness = min(stiffness, 2.0**62 / float(t[1]))
        self._subs = integrator.start_substeps(float(t[1]), stiffness, t.size - 1)
        self._t_start = np.concatenate([[0.0], np.cumsum(self._subs[:-1]), [t[1]]])
        self._t = t
        # equal steps: the loop takes this one step size, not differences of t that vary in the last
        # bits (which made it refactor its matrix at every second step of a uniform grid)
        self._h = float(time_grid.t_final / time_grid.n_steps) if time_grid.is_uniform else 0.0
        self._args = (plan.local, plan.weights, plan.rates)
        self.state.update(g_prev=np.diff(c) / dz, H=np.zeros((plan.n_modes, grid.n_cells - 1)), delta=np.zeros(grid.n_cells))
        self._empty = np.zeros((0, grid.n_cells))

    def make_plan(self, dt, n_steps):
        """The exponential sum of the kernel (:meth:`memdiff.quadrature.Exponential.plan`)."""
        return Exponential.plan(self.kernel, dt, n_steps)

    def _source(self, times):
        return self._empty if self.source is None else integrator.source_values(self.source, self.grid, times)

    def advance(self, n0, n1):
        loops, st, dz, t = self.loops, self.state, self.grid.dz, self._t
        c, g_prev, H, delta = st["c"], st["g_prev"], st["H"], st["delta"]
        if n0 == 0:
            c_start = c.copy()
            subs = len(self._subs)
            status = loops.run_exponential(c, g_prev, H, delta, 0, subs, dz, self._t_start, 0.0, subs, *self._args,
                                           self._source(self._t_start[1:]))
            if status != loops.OK:
                return 1
            # BDF2 then lags the whole first step: measured second order this way, first
            # order when the variable-step formula runs through the last sub-step instead
            delta[:] = c - c_start
            n0 = 1
        if n1 <= n0:
            return loops.OK
        return loops.run_exponential(c, g_prev, H, delta, n0, n1, dz, t, self._h, 1, *self._args,
                                     self._source(t[n0 + 1:n1 + 1]))
