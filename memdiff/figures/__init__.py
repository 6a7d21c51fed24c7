"""The paper's figures and the model comparisons, as importable modules.

One module per figure (:mod:`~memdiff.figures.fig2_published`, ``fig2_consistent``,
``fig3_kernels``, ``fig4_msd``, ``fig5_apparent_exponent``, ``fig6_residence_times``, and
``exact_comparison``), each with

- ``data(quick=False) -> dict``: the numbers drawn (``quick``: reduced resolution, seconds);
- ``plot(d, fig=None)``: the figure; without ``fig`` a new pyplot figure, so that in a notebook
  ``plot(data());`` shows inline (no backend is chosen on import; the ``;``, or assigning the
  result, keeps Jupyter from showing the returned figure a second time);
- ``main(argv=None) -> Path``: the script, ``--out DIR --format png|pdf --quick``.

:func:`render` writes the six figures of ``memdiff figures``. The modules compute everything
they draw; they read no files.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from ._common import FORMATS, write

__all__ = ["FIGURES", "render"]

#: The figures ``memdiff figures`` renders, in order (module names, also the file names).
FIGURES = ("fig2_published", "fig2_consistent", "fig3_kernels", "fig4_msd", "fig5_apparent_exponent",
           "fig6_residence_times")


def render(out, *, fmt: str = "png", quick: bool = False, names: Sequence[str] = FIGURES,
           report: Callable[[Path, float], None] | None = None) -> list[Path]:
    """Write figures into a directory.

    Parameters
    ----------
    out : path-like
        Output directory (created if missing).
    fmt : {"png", "pdf"}
    quick : bool
        Fewer terms, points and steps: the data take about 6 s instead of 11 s (most of it the
        sixth figure's inversions for the drum's bed law); drawing
        (3-4 s per figure on two cores) is the same.
    names : sequence of str
        Which figures, from :data:`FIGURES` or ``"exact_comparison"``; default all of :data:`FIGURES`.
    report : callable, optional
        Called as ``report(path, seconds)`` after each figure is written.

    Returns
    -------
    list of Path
        The files written, in the order of ``names``.
    """
    if fmt not in FORMATS:
        raise ValueError(f"fmt must be one of {', '.join(FORMATS)}, got {fmt!r}")
    known = (*FIGURES, "exact_comparison")
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ValueError(f"unknown figure {unknown[0]!r}; the figures are {', '.join(known)}")
    paths = []
    for name in names:
        t0 = time.perf_counter()
        module = importlib.import_module(f".{name}", __name__)
        path = write(module.plot, module.data(quick), Path(out), name, fmt)
        paths.append(path)
        if report is not None:
            report(path, time.perf_counter() - t0)
    return paths
