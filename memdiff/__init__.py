"""memdiff: memory-integral diffusion on a finite tumbler.

Fickian, Jeffreys-type (exponential memory) and fractional (power-law memory)
axial diffusion of grains in a rotating drum, after Christov & Stone.
"""

from . import analysis, exact, fit, kernels, particles, quadrature
from ._checkpoint import resume
from ._stepping import NonFiniteStateError, SolveInterrupted
from ._version import __version__
from .exact import mittag_leffler
from .grid import Grid
from .io import load
from .params import TumblerParameters
from .solution import Solution, TwoSpeciesSolution
from .solver import solve
from .sweep import SolveSpec, sweep
from .timegrid import TimeGrid
from .two_species import solve_two_species

__all__ = [
    "Grid",
    "NonFiniteStateError",
    "SolveInterrupted",
    "SolveSpec",
    "Solution",
    "TimeGrid",
    "TumblerParameters",
    "TwoSpeciesSolution",
    "__version__",
    "analysis",
    "exact",
    "fit",
    "kernels",
    "load",
    "mittag_leffler",
    "particles",
    "quadrature",
    "resume",
    "solve",
    "solve_two_species",
    "sweep",
]
