"""The solver package's modules import one another without a cycle.

Every import counts, the ones inside functions and under ``TYPE_CHECKING`` included: a cycle
hidden by a local import is still two modules that each need the other (docs/architecture.md).
"""

from __future__ import annotations

import ast
from pathlib import Path

SOLVER = Path(__file__).resolve().parents[1] / "solver"


def import_graph(package: Path) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (relative or ``solver.``-absolute imports)."""
    modules = {path.stem for path in package.glob("*.py")}
    graph = {}
    for path in package.glob("*.py"):
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and (node.level == 1 or (node.module or "").startswith("solver")):
                parts = (node.module or "").split(".")
                if node.level == 0:
                    parts = parts[1:]
                deps.update([parts[0]] if parts and parts[0] else [alias.name for alias in node.names])
            elif isinstance(node, ast.Import):
                deps.update(alias.name.split(".")[1] for alias in node.names if alias.name.startswith("solver."))
        graph[path.stem] = {dep for dep in deps if dep in modules and dep != path.stem}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as a list of modules (first == last), or None."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        state[module] = 1
        path.append(module)
        for dep in sorted(graph[module]):
            if state.get(dep) == 1:
                return path[path.index(dep):] + [dep]
            if dep not in state and (cycle := visit(dep)):
                return cycle
        path.pop()
        state[module] = 2
        return None

    for module in sorted(graph):
        if module not in state and (cycle := visit(module)):
            return cycle
    return None


def test_the_cycle_finder_finds_a_hidden_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_the_graph_sees_local_and_type_checking_imports(tmp_path):
    (tmp_path / "one.py").write_text("def f():\n    from .two import g\n")
    (tmp_path / "two.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                                     "    from solver.one import f\n")
    assert import_graph(tmp_path) == {"one": {"two"}, "two": {"one"}}


def test_solver_modules_import_without_a_cycle():
    cycle = find_cycle(import_graph(SOLVER))
    assert cycle is None, "import cycle: " + " -> ".join(cycle)
