"""memdiff: memory-integral diffusion on a finite tumbler.

Fickian, Jeffreys-type (exponential memory) and fractional (power-law memory)
axial diffusion of grains in a rotating drum, after Christov & Stone.
"""

from . import exact
from ._version import __version__
from .exact import mittag_leffler
from .params import TumblerParameters

__all__ = ["TumblerParameters", "__version__", "exact", "mittag_leffler"]
