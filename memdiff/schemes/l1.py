"""``"l1"``: the L1 scheme for the power law, with its full history, on uniform or graded steps."""

from __future__ import annotations

import math

import numpy as np

from .. import integrator
from ..quadrature import L1
from ._checks import check_direct_cost, check_implicit
from ._direct import DirectScheme
from .base import Scheme


class L1Scheme(Scheme):
    r"""L1 in flux form (:class:`memdiff.quadrature.L1`): order 2-α for solutions smooth in time,
    first order at fixed t on non-smooth data, which a graded grid restores.

    On uniform steps the history is a direct sum with the inverted L1 weights (state ``G``,
    ``delta``); on any other step times each face keeps its flux history and the weights
    :math:`a_{nk}` are formed per step (state ``g_prev``, ``Fh``). Both are O(n) per face and step.
    """

    name = "l1"
    order = L1.order
    graded = True

    @classmethod
    def supports(cls, kernel) -> bool:
        return L1.supports(kernel)

    @classmethod
    def state_shapes(cls, kernel, n_cells, time_grid, **options):
        if time_grid.is_uniform:
            return _UniformL1.state_shapes(kernel, n_cells, time_grid)
        return {"c": (n_cells,), "g_prev": (n_cells - 1,), "Fh": (time_grid.n_steps + 1, n_cells - 1)}

    def __init__(self, kernel, grid, time_grid, c, *, source=None, backend=None, **options):
        super().__init__(kernel, grid, time_grid, c, source=source, backend=backend, **options)
        if time_grid.is_uniform:
            self._uniform = _UniformL1(kernel, grid, time_grid, c, source=source, backend=backend)
            self.state = self._uniform.state
            return
        self._uniform = None
        check_direct_cost(kernel, self.name, time_grid.n_steps, grid.n_cells)
        rl = kernel.riemann_liouville
        self._alpha, self._D_alpha = rl.alpha, rl.D_alpha
        self._t = time_grid.t.copy()  # writable: one numba signature
        check_implicit(f"{kernel!r} under scheme {self.name!r}",
                       rl.D_alpha * math.gamma(2.0 - rl.alpha) * float(np.diff(self._t).max()) ** rl.alpha, grid, True)
        self.state.update(g_prev=np.diff(c) / grid.dz, Fh=np.zeros((self._t.size, grid.n_cells - 1)))
        self._empty = np.zeros((0, grid.n_cells))

    def advance(self, n0, n1):
        if self._uniform is not None:
            return self._uniform.advance(n0, n1)
        st, t = self.state, self._t
        src = self._empty if self.source is None else integrator.source_integrals(self.source, self.grid, t, n0, n1)
        return self.loops.run_l1_graded(st["c"], st["g_prev"], st["Fh"], n0, n1, self.grid.dz, t, self._alpha,
                                        self._D_alpha, src)


class _UniformL1(DirectScheme):
    """L1 on uniform steps: the direct sum of :meth:`memdiff.quadrature.L1.plan`'s weights."""

    name = "l1"

    @classmethod
    def supports(cls, kernel) -> bool:
        return L1.supports(kernel)

    def make_plan(self, dt, n_steps):
        return L1.plan(self.kernel, dt, n_steps, backend=self.loops)
