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
