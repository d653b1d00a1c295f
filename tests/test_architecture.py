"""The architecture rules of docs/architecture.md, checked on the source tree.

One-way imports between packages, no import circles between modules, the numerical core free
of IO, plotting and the command line, and modules and functions short enough to read.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "valvewatch"

# The numerical core never imports the IO, plotting, evaluation or command-line layers.
CORE = {"excitation", "valve", "model", "training", "detection", "metrics"}
OUTER = {"data", "report", "evaluation", "cli", "live", "fleet", "web"}
MAX_MODULE_LINES = 500
# Modules that are one concept and longer than that: the cap cuts along concepts here.
ONE_CONCEPT = {
    "valvewatch.model._estimator": "NarxPredictor: parameters, fit, prediction, its state",
}
MAX_FUNCTION_LINES = 80
# Argument-parser tables are long lists of options, not logic. A function's length is
# counted without its docstring.
PARSER_TABLES = {"add_parser", "add_data_options"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _target(module: str, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    if MODULES[module].name != "__init__.py":
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, *([node.module] if node.module else [])])


def _type_checking_only(path: Path) -> set[int]:
    """Line numbers of imports under ``if TYPE_CHECKING:`` (they do not run)."""
    lines: set[int] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                lines.update(range(sub.lineno, (sub.end_lineno or sub.lineno) + 1))
    return lines


def _imports() -> dict[str, set[str]]:
    """Module -> the valvewatch modules it imports at module level or in functions."""
    edges: dict[str, set[str]] = defaultdict(set)
    for name, path in MODULES.items():
        typing_only = _type_checking_only(path)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if getattr(node, "lineno", 0) in typing_only:
                continue
            if isinstance(node, ast.ImportFrom):
                target = _target(name, node)
                if not target.startswith("valvewatch"):
                    continue
                edges[name].add(target)
                for alias in node.names:
                    if f"{target}.{alias.name}" in MODULES:
                        edges[name].add(f"{target}.{alias.name}")
            elif isinstance(node, ast.Import):
                edges[name].update(a.name for a in node.names if a.name.startswith("valvewatch"))
    return edges


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` (a list of nodes), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if state.get(w) == 1:
                return [*stack[stack.index(w) :], w]
            if w not in state and (found := visit(w)):
                return found
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (found := visit(v)):
            return found
    return None


def test_cycle_finder_finds_a_known_cycle() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_circle_between_modules() -> None:
    edges = _imports()
    # A package's __init__ importing its own submodules is not a circle.
    graph = {
        a: {b for b in bs if b in MODULES and b != a and not b.startswith(a + ".")}
        for a, bs in edges.items()
    }
    assert _cycle(graph) is None


def test_no_import_circle_between_packages() -> None:
    graph: dict[str, set[str]] = defaultdict(set)
    for a, bs in _imports().items():
        for b in bs:
            if _package(a) != _package(b) and not _package(b).startswith("_"):
                graph[_package(a)].add(_package(b))
    assert _cycle(graph) is None


def test_the_numerical_core_imports_no_outer_layer() -> None:
    bad = [
        (a, b)
        for a, bs in _imports().items()
        if _package(a) in CORE
        for b in bs
        if _package(b) in OUTER
    ]
    assert bad == []


@pytest.mark.parametrize("package", ["model", "detection", "training", "valve"])
def test_no_package_imports_a_private_module_of_another(package: str) -> None:
    bad = [
        (a, b)
        for a, bs in _imports().items()
        if _package(a) == package
        for b in bs
        if _package(b) not in (package, "")
        and not _package(b).startswith("_")
        and any(p.startswith("_") for p in b.split(".")[2:])
    ]
    assert bad == []


def test_modules_are_short() -> None:
    long = {
        name: n
        for name, path in MODULES.items()
        if name not in ONE_CONCEPT
        and (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES
    }
    assert long == {}


def _code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of a function without its docstring (documentation is not logic)."""
    n = (node.end_lineno or node.lineno) - node.lineno + 1
    first = node.body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
        if isinstance(first.value.value, str):
            n -= (first.end_lineno or first.lineno) - first.lineno + 1
    return n


def test_function_length_leaves_out_the_docstring() -> None:
    tree = ast.parse('def f():\n    """Doc\n\n    more.\n    """\n    return 1\n')
    func = tree.body[0]
    assert isinstance(func, ast.FunctionDef) and _code_lines(func) == 2


def test_functions_are_short() -> None:
    long = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = _code_lines(node)
                if n > MAX_FUNCTION_LINES and node.name not in PARSER_TABLES:
                    long.append(f"{name}.{node.name}: {n} lines")
    assert long == []
