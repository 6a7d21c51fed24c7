"""``"soe"``: fast L1, the L1 scheme with its history kernel replaced by a sum of exponentials."""

from __future__ import annotations

import math

import numpy as np

from .. import integrator
from ..quadrature import SumOfExponentialsL1
from ._checks import check_implicit, check_soe_alpha
from .base import Scheme


class SOEScheme(Scheme):
    r"""Fast L1 (:class:`memdiff.quadrature.SumOfExponentialsL1`): the L1 history on [min step, T]
    by a sum of M exponentials to relative tolerance ``tol`` (default 1e-10), so O(M) work and
    memory per face and step on uniform and graded steps. Agrees with ``"l1"`` to ``tol``.

    Options: ``tol`` in (0, 1).
    """

    name = "soe"
    order = SumOfExponentialsL1.order
    graded = True
    options = ("tol",)
    default_tol = SumOfExponentialsL1.default_tol

    @classmethod
    def supports(cls, kernel) -> bool:
        return SumOfExponentialsL1.supports(kernel)

    @classmethod
    def plan(cls, kernel, time_grid, tol=None):
        """The SOE plan of the run (the same for the solver and a checkpoint reader)."""
        return SumOfExponentialsL1.plan(kernel, float(time_grid.steps.min()), time_grid.n_steps, tol=tol,
                                        t_final=time_grid.t_final)

    @classmethod
    def state_shapes(cls, kernel, n_cells, time_grid, tol=None, **options):
        terms = cls.plan(kernel, time_grid, tol).soe.n_terms
        return {"c": (n_cells,), "g_prev": (n_cells - 1,), "U": (terms, n_cells - 1)}

    def __init__(self, kernel, grid, time_grid, c, *, source=None, backend=None, tol=None, **options):
        super().__init__(kernel, grid, time_grid, c, source=source, backend=backend, **options)
        check_soe_alpha(kernel, "soe")
        self.tol = self.default_tol if tol is None else tol
        plan = self.plan(kernel, time_grid, self.tol)
        self._alpha, self._D_alpha = plan.alpha, plan.D_alpha
        self._t = time_grid.t.copy()  # writable: one numba signature
        # equal steps: one step size for the loop (differences of t vary in their last bits)
        self._h = float(time_grid.t_final / time_grid.n_steps) if time_grid.is_uniform else 0.0
        check_implicit(f"with D_alpha={plan.D_alpha!r}, alpha={plan.alpha!r} under scheme 'soe'",
                       math.gamma(2.0 - plan.alpha) * plan.D_alpha * float(np.diff(self._t).max()) ** plan.alpha, grid, True)
        self._weights, self._rates = plan.soe.weights.copy(), plan.soe.rates.copy()  # writable: one numba signature
        self.state.update(g_prev=np.diff(c) / grid.dz, U=np.zeros((plan.soe.n_terms, grid.n_cells - 1)))
        self._empty = np.zeros((0, grid.n_cells))

    @property
    def settings(self) -> dict:
        return {"tol": self.tol}

    def advance(self, n0, n1):
        st, t = self.state, self._t
        src = self._empty if self.source is None else integrator.source_integrals(self.source, self.grid, t, n0, n1)
        return self.loops.run_soe(st["c"], st["g_prev"], st["U"], n0, n1, self.grid.dz, t, self._h, self._alpha, self._D_alpha,
                                  self._weights, self._rates, src)
