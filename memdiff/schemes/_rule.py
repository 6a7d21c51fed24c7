"""Schemes made from convolution rules registered with :func:`memdiff.quadrature.register`."""

from __future__ import annotations

from ..quadrature import ConvolutionRule, DirectPlan, ExponentialPlan
from ._direct import DirectScheme
from .exponential import ExponentialScheme


def scheme_of_rule(rule: type[ConvolutionRule]) -> type:
    """A :class:`~memdiff.schemes.Scheme` that steps ``rule``'s plan.

    A rule whose plan is a :class:`~memdiff.quadrature.DirectPlan` (weights of one step size)
    runs on uniform step times only; one whose plan is an
    :class:`~memdiff.quadrature.ExponentialPlan` runs on any step times when the rule says so
    with ``graded = True``. Which kind a rule gives is known only from its plan, so a rule
    without ``graded = True`` is uniform-only."""
    graded = bool(getattr(rule, "graded", False))

    class RuleScheme(DirectScheme):
        __doc__ = f"The scheme of the convolution rule {rule.__qualname__} (registered through memdiff.quadrature)."
        name = rule.name
        order = getattr(rule, "order", "?")

        @classmethod
        def supports(cls, kernel) -> bool:
            return bool(rule.supports(kernel))

        @classmethod
        def state_shapes(cls, kernel, n_cells, time_grid, **options):
            raise ValueError(f"scheme {rule.name!r} (a rule registered through memdiff.quadrature) cannot be restored "
                             "from a checkpoint: its state is known only after its plan is built")

        def __new__(cls, kernel, grid, time_grid, c, **kwargs):
            plan = rule.plan(kernel, float(time_grid.steps[0]), time_grid.n_steps)
            if isinstance(plan, ExponentialPlan):
                return _ExponentialRule(plan, kernel, grid, time_grid, c, name=rule.name, **kwargs)
            if not isinstance(plan, DirectPlan):
                raise TypeError(f"scheme {rule.name!r}: plan() must return a DirectPlan or an ExponentialPlan, "
                                f"got {type(plan).__name__}")
            if not time_grid.is_uniform:
                raise ValueError(f"time_grid: scheme {rule.name!r} gives a DirectPlan, whose weights are those of one "
                                 "step size, so it runs on uniform time grids only; got a non-uniform one")
            obj = super().__new__(cls)
            obj._plan = plan
            return obj

        def make_plan(self, dt, n_steps):
            return self._plan

    RuleScheme.graded = graded
    RuleScheme.__name__ = RuleScheme.__qualname__ = f"{rule.__name__}Scheme"
    return RuleScheme


class _ExponentialRule(ExponentialScheme):
    """The exponential scheme on an exponential plan that a registered rule built."""

    def __init__(self, plan, kernel, grid, time_grid, c, *, name, **kwargs):
        self.name = name
        self._given_plan = plan
        super().__init__(kernel, grid, time_grid, c, **kwargs)

    def make_plan(self, dt, n_steps):
        return self._given_plan
