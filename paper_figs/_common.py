"""Shared plumbing of the figure scripts: arguments, output paths, the Agg backend."""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BETA, ELL = 1.0 / 9.0, 0.2
DAS = (5e-3, 5e-2)
TIMES = (0.01, 0.1, 1.0)


def parse(doc: str, argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=doc.strip().splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("figures"))
    p.add_argument("--format", choices=("png", "pdf"), default="png")
    p.add_argument("--quick", action="store_true", help="reduced resolution, seconds")
    return p.parse_args(argv)


def save(fig, out: Path, name: str, fmt: str) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.{fmt}"
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def fig2_panels(ylabel: str):
    """The 2 x 3 layout of Fig. 2 (Da by row, T by column), titled and labelled.

    Returns ``(fig, axes, panels)`` with ``panels`` a list of ``(ax, row, col, Da, T)``.
    """
    fig, axes = plt.subplots(2, 3, figsize=(11, 6), sharex=True, constrained_layout=True)
    panels = []
    for row, Da in enumerate(DAS):
        for col, T in enumerate(TIMES):
            ax = axes[row, col]
            ax.set_title(f"({'abcdef'[3 * row + col]}) Da = {Da:g}, T = {T:g}", fontsize=10)
            if row == 1:
                ax.set_xlabel("$Z$")
            if col == 0:
                ax.set_ylabel(ylabel)
            panels.append((ax, row, col, Da, T))
    return fig, axes, panels
