"""``"gl"``: Grünwald-Letnikov for the power law on uniform steps (first order)."""

from __future__ import annotations

from ..quadrature import GrunwaldLetnikov
from ._direct import DirectScheme


class GLScheme(DirectScheme):
    """Grünwald-Letnikov weights (:class:`memdiff.quadrature.GrunwaldLetnikov`) with a direct
    history: O(n) work per face and step. Uniform step times only."""

    name = "gl"
    order = GrunwaldLetnikov.order

    @classmethod
    def supports(cls, kernel) -> bool:
        return GrunwaldLetnikov.supports(kernel)

    def make_plan(self, dt, n_steps):
        return GrunwaldLetnikov.plan(self.kernel, dt, n_steps)
