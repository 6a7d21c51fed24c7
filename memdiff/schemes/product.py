"""``"product"``: product-trapezoid history for any kernel integrable at 0, BDF2 on uniform steps."""

from __future__ import annotations

from ..quadrature import ProductTrapezoid
from ._direct import DirectScheme


class ProductScheme(DirectScheme):
    """Product-trapezoid weights (:class:`memdiff.quadrature.ProductTrapezoid`): BDF2 after one
    backward-Euler step, O(n) history per face and step. Uniform step times only."""

    name = "product"
    order = ProductTrapezoid.order

    @classmethod
    def supports(cls, kernel) -> bool:
        return ProductTrapezoid.supports(kernel)

    def make_plan(self, dt, n_steps):
        return ProductTrapezoid.plan(self.kernel, dt, n_steps)
