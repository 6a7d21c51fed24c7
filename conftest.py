"""Loaded by pytest for everything under this checkout: the tests and the doctests of the
``memdiff`` package (``testpaths`` and ``--doctest-modules`` in pyproject.toml). It lives here,
not in the package, so that it does not ship in the wheel."""

import os

# before anything imports matplotlib: figures are drawn off-screen, no window opens (the doctest
# collection of memdiff/ imports every module, memdiff.figures.* included)
os.environ.setdefault("MPLBACKEND", "agg")
