"""The Python examples in README.md and docs/ run as written (```python blocks; ```py blocks
are illustrative, e.g. they need a Dask cluster)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCKS = [(p, i, code) for p in DOCS for i, code in enumerate(re.findall(r"```python\n(.*?)```", p.read_text(), re.S))]


@pytest.mark.parametrize("path,index,code", BLOCKS, ids=[f"{p.name}-{i}" for p, i, _ in BLOCKS])
def test_example_runs(path, index, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples may write files
    exec(compile(code, f"{path.name}[{index}]", "exec"), {})


def test_every_test_named_in_the_guarantees_exists():
    """docs/guarantees.md backs each promise with `file::test` names; a renamed or deleted test breaks it."""
    doc = (ROOT / "docs" / "guarantees.md").read_text()
    last, missing, seen = None, [], 0
    for m in re.finditer(r"`(?:tests/)?(test_\w+\.py)?::(\*?\w*\*?)`", doc):
        last = m.group(1) or last
        src = (ROOT / "tests" / last).read_text()
        pattern = m.group(2).replace("*", r"\w*")
        seen += 1
        if not re.search(rf"def {pattern}\(", src):
            missing.append(f"{last}::{m.group(2)}")
    assert seen > 40 and not missing, missing
