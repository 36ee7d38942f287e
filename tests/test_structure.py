"""The code's shape, read from its syntax trees: short functions, imports in one direction, renderers that only read.

Nothing here imports the packages: each module is parsed, so a cycle is found before it
would break an import, and the test costs no numpy. "Module-level" imports are the
statements Python runs when the module loads (top level, and inside top-level ``try`` and
``if`` blocks) except ``if TYPE_CHECKING:`` blocks, which only type checkers read; imports
inside functions run when the function does (the commands load the analysis in ``run()``
so that ``--help`` stays light) and are checked separately.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("coldphase", "daq", "postproc")
MAX_FUNCTION_LINES = 60

# What a renderer (the report page, summary.json and CSVs, the batch row, the fleet page) may import:
# the analysis's result types, the other renderers and light constants; never the stages that compute.
RENDERERS = ("postproc.report", "postproc.fleet", "postproc.batch.row")
RENDERERS_MAY_IMPORT = ("postproc.results.analysis", "postproc.residual.result", "postproc.report",
                        "postproc.fleet", "postproc.batch.schema", "postproc.names", "postproc.schedule", "coldphase")


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the three packages."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = _modules()


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _module_level(body: list[ast.stmt]) -> Iterator[ast.Import | ast.ImportFrom]:
    """The import statements a module runs when it loads."""
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If) and not _is_type_checking(node):
            yield from _module_level(node.body)
            yield from _module_level(node.orelse)
        elif isinstance(node, ast.Try):
            for block in (node.body, node.orelse, node.finalbody, *(h.body for h in node.handlers)):
                yield from _module_level(block)


def _lazy(tree: ast.Module) -> Iterator[ast.Import | ast.ImportFrom]:
    """The import statements inside functions."""
    for function in ast.walk(tree):
        if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(function):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    yield node


def _targets(module: str, node: ast.Import | ast.ImportFrom) -> set[str]:
    """The modules of the three packages an import statement loads (``from pkg import mod`` loads pkg.mod)."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:  # the packages import absolutely: a relative import (level > 0) names no module here
        base = node.module or ""
        names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base for alias in node.names]
    return {name for name in names if name in MODULES}


def _graph(lazy: bool = False) -> dict[str, set[str]]:
    graph = {}
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(), str(path))
        imports = list(_module_level(tree.body)) + (list(_lazy(tree)) if lazy else [])
        graph[module] = set().union(*(_targets(module, node) for node in imports)) - {module}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_between_modules() -> None:
    assert _cycles(_graph()) == []


def test_no_import_cycle_through_lazy_imports_in_postproc() -> None:
    """Imports inside functions (the commands' ``run()``, optional parts) close no loop in postproc either."""
    lazy = _graph(lazy=True)
    assert [c for c in _cycles(lazy) if any(m.startswith("postproc") for m in c)] == []


def test_renderers_import_nothing_of_the_analysis_but_its_result_types() -> None:
    wrong = {}
    for module, targets in _graph().items():
        if module.startswith(RENDERERS):
            bad = sorted(t for t in targets if not t.startswith(RENDERERS_MAY_IMPORT))
            if bad:
                wrong[module] = bad
    assert wrong == {}


def test_no_module_keeps_results_in_a_global() -> None:
    """A ``global`` statement in postproc is a module-level cache: results travel in the Analysis instead."""
    found = [f"{path.relative_to(ROOT)}:{node.lineno}" for path in (ROOT / "postproc").rglob("*.py")
             for node in ast.walk(ast.parse(path.read_text())) if isinstance(node, ast.Global)]
    assert found == []


@pytest.mark.parametrize("folder", ["postproc", "daq/sim", "coldphase"])
def test_no_function_over_60_lines(folder: str) -> None:
    long = []
    for path in sorted((ROOT / folder).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {lines} lines")
    assert long == []
