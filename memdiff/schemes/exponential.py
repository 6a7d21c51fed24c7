"""``"exponential"``: variable-step BDF2 in the flux with the exact recursive history of an
exponential-sum kernel (Fickian, Jeffreys, user sums), or of a sum fitted to a kernel known by
its Laplace transform (the renewal kernels)."""

from __future__ import annotations

import warnings

import numpy as np

from .. import _validate, integrator
from .._stack import caller_stacklevel
from ..quadrature import Exponential, exponential_phi
from ._checks import check_implicit, check_weights
from .base import Scheme
from .product import ProductScheme


class ExponentialScheme(Scheme):
    r"""BDF2 in the flux (second order, L-stable) on any step times, with the history
    :math:`q = -[D_\text{loc} g + \sum_i w_i H_i]`, :math:`H_i' = g - a_i H_i`, integrated exactly
    for g piecewise linear in time (:func:`~memdiff.quadrature.exponential_phi`): O(M) work
    and memory per face and step.

    Step 1 is replaced by geometric backward-Euler sub-steps (:func:`memdiff.integrator.start_substeps`)
    that resolve the initial layer of stiff modes; BDF2 then lags the whole first step.
    Crank-Nicolson would also be second order, but it multiplies stiff modes by about -1 every
    step: on non-smooth data with dt >> dz²/D or dt >> 1/k it leaves ringing that never dies.

    A kernel with a Laplace transform and no exact sum, not ``laplace_delayed`` (the renewal
    kernels with completely monotone bed laws), runs with the sum of
    :func:`memdiff.quadrature.fit_exponential_sum` on the lags [smallest step, t_final]: the
    scheme then differs from the exact kernel's by the fit's error, at most ``tol`` in
    :math:`\max_t t|\Delta K|/D_s` (the flux by ``tol`` times a logarithm of the lag range).

    Options: ``tol`` in (0, 1), the fit's tolerance (default 1e-8); refused for a kernel with an
    exact sum, which has none.
    """

    name = "exponential"
    order = Exponential.order
    graded = True
    options = ("tol",)
    default_tol = Exponential.default_tol

    @classmethod
    def supports(cls, kernel) -> bool:
        return Exponential.supports(kernel)

    @classmethod
    def plan(cls, kernel, time_grid, tol=None):
        """The run's exponential sum: the kernel's own, or the one fitted on [smallest step, t_final]
        to ``tol`` (cached, so the solver and a checkpoint reader get the same one)."""
        return Exponential.plan(kernel, float(time_grid.steps.min()), time_grid.n_steps, tol=tol,
                                t_final=time_grid.t_final)

    @classmethod
    def state_shapes(cls, kernel, n_cells, time_grid, tol=None, **options):
        modes = cls.plan(kernel, time_grid, tol).n_modes
        return {"c": (n_cells,), "g_prev": (n_cells - 1,), "H": (modes, n_cells - 1), "delta": (n_cells,)}

    def __init__(self, kernel, grid, time_grid, c, *, source=None, backend=None, tol=None, **options):
        super().__init__(kernel, grid, time_grid, c, source=source, backend=backend, **options)
        if tol is not None and kernel.exponential_sum() is not None:
            raise ValueError(f"tol applies to scheme 'soe' only, and to 'exponential' where it fits a sum: kernel {kernel!r} "
                             "has an exact exponential sum, which takes no tolerance")
        self.tol = self.default_tol if tol is None else _validate.in_interval("tol", tol, 0.0, 1.0)
        self._fitted = False  # make_plan says whether the sum is a fit (a registered rule's plan is not)
        t = time_grid.t.copy()  # writable: numba types read-only arrays differently (one signature per loop)
        steps = np.diff(t)
        plan = self.make_plan(float(steps.min()), time_grid.n_steps)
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
        """The exponential sum of the kernel, exact or fitted (:meth:`memdiff.quadrature.Exponential.plan`)."""
        self._fitted = self.kernel.exponential_sum() is None
        return Exponential.plan(self.kernel, dt, n_steps, tol=self.tol, t_final=self.time_grid.t_final)

    @property
    def settings(self) -> dict:
        return {"tol": self.tol} if self._fitted else {}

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


class NaturalExponentialScheme(ExponentialScheme):
    """What :func:`memdiff.schemes.select` gives with ``scheme=None`` for a kernel whose sum is
    fitted: the ``"exponential"`` scheme when a sum meets ``tol`` on the run's lags, else, with a
    RuntimeWarning that says why, a ``"product"`` run (uniform steps only; its O(N²) history is
    checked like any product run's). Which one ran is ``Solution.scheme``."""

    def __new__(cls, kernel, grid, time_grid, c, *, source=None, backend=None, tol=None, **options):
        if tol is not None:
            _validate.in_interval("tol", tol, 0.0, 1.0)  # a bad tol is an error, not a reason to fall back
        try:
            cls.plan(kernel, time_grid, tol)  # cached: __init__ gets the same sum
        except ValueError as exc:
            reason = " ".join(str(exc).split())
            if not time_grid.is_uniform:
                raise ValueError(f"scheme=None: {reason}; and 'product' runs on uniform time grids only, got a "
                                 "non-uniform one") from None
            warnings.warn(f"scheme=None runs 'product' (O(N^2) direct history), not 'exponential': {reason}",
                          RuntimeWarning, stacklevel=caller_stacklevel())
            return ProductScheme(kernel, grid, time_grid, c, source=source, backend=backend, **options)
        return super().__new__(cls)
