"""finsler's module graph is acyclic, with no function-level imports working around a cycle.

Reference: the import statements themselves, read from the source with ``ast`` (not by
importing), topologically sorted.
"""

import ast
import dataclasses
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import finsler

PACKAGE = Path(finsler.__file__).parent


def _finsler_imports(node, module):
    """Names of the finsler modules an import statement loads."""
    if isinstance(node, ast.ImportFrom):
        if node.level:  # relative: from .x import y / from . import x
            base = node.module.split(".")[0] if node.module else None
            return [base] if base else [a.name for a in node.names]
        if node.module and node.module.startswith("finsler."):
            return [node.module.split(".")[1]]
    if isinstance(node, ast.Import):
        return [a.name.split(".")[1] for a in node.names if a.name.startswith("finsler.")]
    return []


def _graph():
    graph, nested = {}, []
    for path in sorted(PACKAGE.glob("*.py")):
        name = path.stem
        tree = ast.parse(path.read_text())
        top = {n for stmt in tree.body for n in _finsler_imports(stmt, name)}
        graph[name] = top - {name}
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for inner in ast.walk(node):
                    if _finsler_imports(inner, name) and name != "_compat":
                        nested.append((name, node.name))
    return graph, nested


def test_no_import_cycle_inside_finsler():
    graph, _ = _graph()
    order = []
    try:
        order = list(TopologicalSorter(graph).static_order())
    except CycleError as exc:
        raise AssertionError(f"import cycle in finsler: {exc.args[1]}") from None
    # The derived objects sit below the locomotor that offers them.
    assert order.index("metric") < order.index("locomotor")
    assert order.index("connection") < order.index("locomotor")
    assert "locomotor" not in graph["metric"] | graph["connection"]


def test_no_local_import_workarounds():
    _, nested = _graph()
    assert nested == []


def test_the_derived_objects_name_what_they_need():
    for cls in (finsler.PowerMetric, finsler.PiecewiseConnection):
        hint = {f.name: f.type for f in dataclasses.fields(cls)}["system"]
        assert hint not in ("object", object), cls
