"""Stepping a direct-sum history (:class:`~memdiff.quadrature.DirectPlan`) on uniform steps: the
common room of ``gl``, uniform ``l1``, ``product`` and rules registered through
:func:`memdiff.quadrature.register`."""

from __future__ import annotations

import numpy as np

from .. import integrator
from ..quadrature import DirectPlan
from ._checks import check_direct_cost, check_implicit, check_weights
from .base import Scheme


class DirectScheme(Scheme):
    r"""``(I - W0 L) delta^n = lag delta^{n-1} + div(H^n + W0 g^{n-1}) + S^n`` with the direct-sum
    history :math:`H^n = \sum_{j=1}^{n-1} W_j g^{n-j} + s_n g^0` of the plan's weights.

    S^n is the step integral of the source for one-step plans (GL, L1); for a plan with a
    ``start`` (the BDF2 product rule) it is ``2 dt/3 s(t_n)``, after a backward-Euler start
    with ``dt s(t_1)``. Subclasses give :meth:`make_plan`. Uniform step times only: the plan's
    weights are those of one step size.
    """

    graded = False

    @classmethod
    def state_shapes(cls, kernel, n_cells, time_grid, **options):
        return {"c": (n_cells,), "G": (time_grid.n_steps + 1, n_cells - 1), "delta": (n_cells,)}

    def make_plan(self, dt: float, n_steps: int) -> DirectPlan:
        """The plan's weights for ``n_steps`` steps of size ``dt``."""
        raise NotImplementedError

    def __init__(self, kernel, grid, time_grid, c, *, source=None, backend=None, **options):
        super().__init__(kernel, grid, time_grid, c, source=source, backend=backend, **options)
        n_steps = time_grid.n_steps
        check_direct_cost(kernel, self.name, n_steps, grid.n_cells)
        dt = float(time_grid.steps[0])
        plan = self.make_plan(dt, n_steps)
        if not isinstance(plan, DirectPlan):
            raise TypeError(f"scheme {self.name!r}: its plan must be a DirectPlan, got {type(plan).__name__}")
        self._t = dt * np.arange(n_steps + 1)  # the weights' own step times (bit-equal to a uniform grid's)
        G = np.zeros((n_steps + 1, grid.n_cells - 1))
        G[0] = np.diff(c) / grid.dz
        self.state.update(G=G, delta=np.zeros(grid.n_cells))
        self._empty = np.zeros((0, grid.n_cells))
        what = f"{kernel!r} under scheme {self.name!r}"
        if plan.start is None:
            self._main, self._first = self._stepper(plan, what, self._integrals), None
        else:
            self._main = self._stepper(plan, what, self._values(2.0 * dt / 3.0))
            self._first = self._stepper(plan.start, what, self._values(dt))

    def _integrals(self, n0, n1):
        return integrator.source_integrals(self.source, self.grid, self._t, n0, n1)

    def _values(self, weight):
        return lambda n0, n1: weight * integrator.source_values(self.source, self.grid, self._t[n0 + 1:n1 + 1])

    def _stepper(self, p: DirectPlan, what, source_rule):
        loops, grid, st = self.loops, self.grid, self.state
        off = float(p.W[0])
        check_weights(what, (p.W, p.s), off)
        check_implicit(what, off, grid, True)
        cp, inv = loops.tridiag_factor(off, grid.n_cells, grid.dz)
        W, s = np.array(p.W, dtype=float), np.array(p.s, dtype=float)

        def run(n0, n1):
            src = self._empty if self.source is None else source_rule(n0, n1)
            return loops.run_direct(st["c"], st["G"], st["delta"], n0, n1, grid.dz, off, p.lag, cp, inv, W, s, src)

        return run

    def advance(self, n0, n1):
        if n0 == 0 and self._first is not None:
            status = self._first(0, 1)
            if status != self.loops.OK:
                return status
            n0 = 1
        return self._main(n0, n1) if n1 > n0 else self.loops.OK
