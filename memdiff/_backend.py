"""Which implementation of the loops runs: the compiled one (:mod:`memdiff._numba`) or its
pure-NumPy twin (:mod:`memdiff._loops`, same signatures and results, for tests and debugging).

Every caller of a loop takes the backend as an argument (``backend="numba"`` by default), so
there is no global switch to forget to reset.
"""

from __future__ import annotations

import importlib

#: backend name -> module holding the loops
BACKENDS = {"numba": "memdiff._numba", "numpy": "memdiff._loops"}


def get(backend=None):
    """The loop module for ``backend`` ("numba", "numpy", None for "numba", or one of the two modules)."""
    if backend is None:
        backend = "numba"
    if isinstance(backend, str):
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(map(repr, BACKENDS))}, got {backend!r}")
        return importlib.import_module(BACKENDS[backend])
    if getattr(backend, "__name__", None) in BACKENDS.values():
        return backend
    raise TypeError(f"backend must be 'numba', 'numpy' or None, got {backend!r}")
