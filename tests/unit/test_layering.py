"""Imports run one way: no cycle between modules or packages, no lower layer importing a higher.

The graph is read from the source with :mod:`ast` (nothing is imported), counting every
import inside a function too (it runs when the function does), except those under
``if TYPE_CHECKING:`` (annotations only, never executed).
"""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2] / "pipeline"

#: package -> the packages it may import (besides itself); a lower layer never names a higher one
ALLOWED = {
    "errors": set(),
    # the results folder's one writer (pipeline/artifacts.py): at the bottom so every layer's
    # writers hand it their content; the summary-table formatter is plain text rules
    "summary_table": set(),
    "artifacts": {"errors", "summary_table"},
    "timing": set(),
    "layout": set(),  # fixed figure layouts in inches: no pipeline imports
    "loading": {"errors"},
    "config_fe3d": set(),
    "config_contact": set(),
    "config_output": set(),
    "families": {"errors", "geometry"},
    "fatigue": {"errors"},
    "config": {"errors", "config_fe3d", "config_contact", "config_output", "families", "fatigue"},
    "geometry": {"errors"},
    "mesh": {"errors", "geometry", "artifacts"},
    "fe": {"errors", "geometry", "mesh", "config", "loading", "artifacts"},
    "fe3d": {"errors", "geometry", "mesh", "fe", "config_fe3d", "artifacts"},
    "kinematics": {"errors", "geometry", "families", "layout", "artifacts"},
    # beside fe: contact problems on the 2D models (nothing below imports it)
    "contact": {"errors", "geometry", "mesh", "fe", "kinematics", "config", "config_contact"},
}
LOW = set(ALLOWED)
HIGH = {"stages", "verification", "report", "sweep", "cli", "__main__"}


def _module_name(path: Path) -> str:
    parts = ("pipeline",) + path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, name: str, known: set[str]) -> set[str]:
    tree = ast.parse(path.read_text())
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for b in node.body for n in ast.walk(b)}
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
        for t in targets:
            while t not in known and "." in t:
                t = t.rpartition(".")[0]
            if t in known and t != name:
                out.add(t)
    return out


def _graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in ROOT.rglob("*.py")}
    known = set(paths)
    return {m: _imports(p, m, known) for m, p in paths.items()}


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "pipeline"


GRAPH = _graph()


def test_graph_is_read():
    # a broken reader would find no edges and pass every check below
    assert len(GRAPH) > 80
    assert "pipeline.geometry.outline" in GRAPH["pipeline.stages.fe2d"]


def test_no_cycle_between_modules():
    try:
        tuple(graphlib.TopologicalSorter(GRAPH).static_order())
    except graphlib.CycleError as err:
        pytest.fail(f"import cycle between modules: {' -> '.join(err.args[1])}")


def test_no_cycle_between_packages():
    pkg: dict[str, set[str]] = {}
    for m, deps in GRAPH.items():
        pkg.setdefault(_package(m), set()).update(_package(d) for d in deps if _package(d) != _package(m))
    try:
        tuple(graphlib.TopologicalSorter(pkg).static_order())
    except graphlib.CycleError as err:
        pytest.fail(f"import cycle between packages: {' -> '.join(err.args[1])}")


@pytest.mark.parametrize("package", sorted(LOW))
def test_lower_layers_import_only_below(package):
    bad = sorted(
        f"{m} -> {d}"
        for m, deps in GRAPH.items()
        if _package(m) == package
        for d in deps
        if _package(d) != package and _package(d) not in ALLOWED[package]
    )
    assert not bad, "lower layer imports upward or sideways: " + "; ".join(bad)


def test_a_cycle_is_detected():
    # the check above must be able to fail: a two-module loop is reported
    with pytest.raises(graphlib.CycleError):
        tuple(graphlib.TopologicalSorter({"a": {"b"}, "b": {"a"}}).static_order())
