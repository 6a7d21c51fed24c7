"""The shape of the package (docs/architecture.md): no import circles between memdiff's modules,
counting imports inside functions, and no module reaching into another module's private names."""

from __future__ import annotations

import ast
from pathlib import Path

import memdiff

ROOT = Path(memdiff.__file__).parent


def _modules() -> dict[str, tuple[Path, bool]]:
    """Dotted name -> (file, is a package)."""
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        package = parts[-1] == "__init__"
        if package:
            parts = parts[:-1]
        out[".".join(parts)] = (path, package)
    return out


MODULES = _modules()


def _base(name: str, package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    parts = name.split(".") if package else name.split(".")[:-1]
    parts = parts[: len(parts) - (node.level - 1)]
    return ".".join(parts + ([node.module] if node.module else []))


def _imports(name: str):
    """``(imported module, name taken from it or None, alias bound)`` for every import of ``name``,
    module level and inside functions alike."""
    path, package = MODULES[name]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = _base(name, package, node)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if sub in MODULES:
                    yield sub, None, alias.asname or alias.name
                elif base in MODULES:
                    yield base, alias.name, alias.asname or alias.name
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in MODULES:
                    yield alias.name, None, alias.asname or alias.name


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in edges:
        if v not in index:
            visit(v)
    return found


def test_no_import_circles():
    edges = {m: {target for target, _, _ in _imports(m)} - {m} for m in MODULES}
    assert _cycles(edges) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_module_uses_another_modules_private_names():
    """``from x import _y`` and ``x._y`` for a memdiff module x other than the module itself are
    refused, unless ``_y`` is a module (private modules are the package's own: their public names
    are for the package's use)."""
    offences = []
    for name in MODULES:
        bound = {}
        for target, taken, alias in _imports(name):
            if taken is not None and taken.startswith("_") and not taken.startswith("__") and target != name:
                offences.append(f"{name}: from {target} import {taken}")
            if taken is None:
                bound[alias] = target
        tree = ast.parse(MODULES[name][0].read_text())
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in bound
                    and node.attr.startswith("_") and not node.attr.startswith("__")
                    and f"{bound[node.value.id]}.{node.attr}" not in MODULES and bound[node.value.id] != name):
                offences.append(f"{name}: {bound[node.value.id]}.{node.attr}")
    assert offences == []
