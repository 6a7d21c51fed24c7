"""memdiff: memory-integral diffusion on a finite tumbler.

Fickian, Jeffreys-type (exponential memory) and fractional (power-law memory)
axial diffusion of grains in a rotating drum, after Christov & Stone.
"""

# The public names are imported on first use (PEP 562): ``import memdiff`` alone costs
# numpy-free milliseconds, where importing everything pulls numba, scipy and xarray (2-3 s),
# which the command line's --help, --version, params and kernels do not need.
# ``from memdiff import solve``, ``memdiff.solve`` and ``dir(memdiff)`` work as before.

from __future__ import annotations

import importlib
import importlib.util
import sys
import types

from ._version import __version__

#: public name -> the submodule that defines it
_NAMES = {
    "Grid": "grid",
    "NonFiniteStateError": "errors",
    "SolveInterrupted": "errors",
    "SolveSpec": "sweep",
    "Solution": "solution",
    "TimeGrid": "timegrid",
    "TumblerParameters": "params",
    "TwoSpeciesSolution": "solution",
    "load": "io",
    "mittag_leffler": "exact",
    "resume": "solver",
    "solve": "solver",
    "solve_two_species": "two_species",
    "sweep": "sweep",
}
_SUBPACKAGES = ("analysis", "exact", "fit", "kernels", "particles", "quadrature", "schemes", "tracks")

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
    "schemes",
    "solve",
    "solve_two_species",
    "sweep",
    "tracks",
]


def __getattr__(name: str):
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
    elif name in _SUBPACKAGES or (not name.startswith("__") and importlib.util.find_spec(f"{__name__}.{name}") is not None):
        value = importlib.import_module(f".{name}", __name__)  # e.g. memdiff.io, memdiff.solver
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    """``memdiff.sweep`` is the function, as it was when everything was imported eagerly: the import
    system binds a submodule on its package once loaded (``from memdiff.sweep import SolveSpec``
    would otherwise turn ``memdiff.sweep`` into the module)."""

    def __setattr__(self, name, value):
        if isinstance(value, types.ModuleType) and _NAMES.get(name) == name and hasattr(value, name):
            value = getattr(value, name)
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
