"""The architecture rules of docs/architecture.md, checked on the source tree.

The layer order of the packages (a table: a package imports only packages of lower
layers), no module importing a private module of a package it is not in, no import
circle between modules (counting imports inside functions and under ``TYPE_CHECKING``),
the numerical core free of IO, plotting and the command line, training free of the
model, functions short enough to read, and the package table of docs/architecture.md
naming only modules that exist. The source is parsed once, by a session fixture.
"""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "valvewatch"
DOC = ROOT / "docs" / "architecture.md"

#: The layers, lowest first: a package imports only packages of lower layers. ``""`` is
#: the top-level ``valvewatch/__init__.py`` (the version and the error family).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("_errors",),
    (
        "",
        "_rng",
        "_atomic",
        "_limits",
        "_lazy",
        "_validation",
        "_users",
        "_advice",
        "_workers",
        "_words",
        "ne107",
    ),
    ("excitation", "valve", "training", "metrics", "detection", "data"),
    ("model", "diagnosis", "closedloop"),
    ("evaluation", "pipeline", "loops"),
    ("report", "live", "fleet"),
    ("web",),
    ("cli",),
    ("__main__",),
)
# The numerical core never imports the IO, plotting, evaluation or command-line layers.
CORE = {"excitation", "valve", "closedloop", "model", "training", "detection", "metrics"}
OUTER = {"data", "report", "evaluation", "pipeline", "cli", "live", "fleet", "web", "loops"}
MAX_MODULE_LINES = 500
#: Modules that are one concept and longer than that: the cap would cut a concept in two.
ONE_CONCEPT = {
    "valvewatch.model._estimator": "NarxPredictor: parameters, fit, prediction, its state",
    "valvewatch.live.monitor._monitor": "ValveMonitor: samples in, its grid, detector, commit",
    "valvewatch.live.opcua._service": (
        "MonitorService: subscription in, the valves' steps, status out"
    ),
    "valvewatch.live.store._store": "Store: one transaction of windows, journal and state",
}
MAX_FUNCTION_LINES = 80
# Argument-parser tables are long lists of options, not logic. A function's length is
# counted without its docstring.
PARSER_TABLES = {"add_parser", "add_data_options"}


@dataclass(frozen=True)
class Source:
    """The package's modules, parsed once: name -> path, tree and lines."""

    paths: dict[str, Path]
    trees: dict[str, ast.Module]
    lines: dict[str, int]

    def package_of(self, module: str) -> str:
        """The (sub-)package ``module`` is in: itself for a package's ``__init__``."""
        return module if self.paths[module].name == "__init__.py" else module.rsplit(".", 1)[0]

    def target(self, module: str, node: ast.ImportFrom) -> str:
        if node.level == 0:
            return node.module or ""
        base = self.package_of(module).split(".")
        base = base[: len(base) - (node.level - 1)]
        return ".".join([*base, *([node.module] if node.module else [])])

    def imports(self) -> dict[str, set[str]]:
        """Module -> the valvewatch modules it imports: at module level, inside functions
        and under ``if TYPE_CHECKING:`` alike (each is an edge of the import graph)."""
        edges: dict[str, set[str]] = defaultdict(set)
        for name, tree in self.trees.items():
            for node in ast.walk(tree):
                if isinstance(node, ast.ImportFrom):
                    target = self.target(name, node)
                    if not target.startswith("valvewatch"):
                        continue
                    edges[name].add(target)
                    for alias in node.names:
                        if f"{target}.{alias.name}" in self.paths:
                            edges[name].add(f"{target}.{alias.name}")
                elif isinstance(node, ast.Import):
                    edges[name].update(
                        a.name for a in node.names if a.name.startswith("valvewatch")
                    )
        return edges


@pytest.fixture(scope="session")
def source() -> Source:
    paths, trees, lines = {}, {}, {}
    for path in SRC.rglob("*.py"):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        name = ".".join(parts)
        text = path.read_text(encoding="utf-8")
        paths[name], trees[name], lines[name] = path, ast.parse(text), len(text.splitlines())
    return Source(paths, trees, lines)


@pytest.fixture(scope="session")
def edges(source: Source) -> dict[str, set[str]]:
    return source.imports()


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _layer(package: str) -> int:
    for i, layer in enumerate(LAYERS):
        if package in layer:
            return i
    raise AssertionError(f"package {package!r} is in no layer of LAYERS")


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


def test_the_import_graph_counts_function_level_and_type_checking_imports() -> None:
    code = (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from .b import B\n"
        "def f():\n    from .c import C\n"
    )
    tree = ast.parse(code)
    fake = Source({"valvewatch.x.a": Path("a.py")}, {"valvewatch.x.a": tree}, {})
    assert fake.imports()["valvewatch.x.a"] == {"valvewatch.x.b", "valvewatch.x.c"}


@pytest.mark.slow
def test_every_package_has_a_layer_and_imports_only_lower_layers(edges) -> None:
    bad = sorted(
        (a, b)
        for a, bs in edges.items()
        for b in bs
        if _package(a) != _package(b) and _layer(_package(b)) >= _layer(_package(a))
    )
    assert bad == []


@pytest.mark.slow
def test_no_import_circle_between_modules(source, edges) -> None:
    # A package's __init__ importing its own submodules is not a circle.
    graph = {
        a: {b for b in bs if b in source.paths and b != a and not b.startswith(a + ".")}
        for a, bs in edges.items()
    }
    assert _cycle(graph) is None


def test_the_numerical_core_imports_no_outer_layer(edges) -> None:
    bad = [
        (a, b) for a, bs in edges.items() if _package(a) in CORE for b in bs if _package(b) in OUTER
    ]
    assert bad == []


def test_training_imports_nothing_of_the_model(edges) -> None:
    bad = [
        (a, b)
        for a, bs in edges.items()
        if _package(a) == "training"
        for b in bs
        if _package(b) == "model"
    ]
    assert bad == []
    assert {_package(b) for b in edges["valvewatch.model._fit"]} >= {"training", "metrics"}


def _private_owner(module: str) -> str | None:
    """The package that holds ``module`` privately (``a.b._c`` -> ``a.b``), or None for
    a public module and for the shared top-level modules (``valvewatch._errors``)."""
    parts = module.split(".")
    for i in range(2, len(parts)):
        if parts[i].startswith("_") and not parts[i].startswith("__"):
            return ".".join(parts[:i])
    return None


def test_no_module_imports_a_private_module_of_a_package_it_is_not_in(source, edges) -> None:
    bad = sorted(
        (a, b)
        for a, bs in edges.items()
        for b in bs
        if (owner := _private_owner(b)) is not None
        and not (source.package_of(a) + ".").startswith(owner + ".")
    )
    assert bad == []


def test_the_private_module_rule_sees_a_violation() -> None:
    assert _private_owner("valvewatch.data._time") == "valvewatch.data"
    assert _private_owner("valvewatch.live.store._windows") == "valvewatch.live.store"
    assert _private_owner("valvewatch._errors") is None
    assert _private_owner("valvewatch.live.store") is None


def test_modules_are_short_unless_one_concept(source) -> None:
    long = {
        name: n
        for name, n in source.lines.items()
        if n > MAX_MODULE_LINES and name not in ONE_CONCEPT
    }
    assert long == {}
    assert set(ONE_CONCEPT) <= set(source.paths)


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


def test_functions_are_short(source) -> None:
    long = []
    for name, tree in source.trees.items():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = _code_lines(node)
                if n > MAX_FUNCTION_LINES and node.name not in PARSER_TABLES:
                    long.append(f"{name}.{node.name}: {n} lines")
    assert long == []


def _doc_table() -> dict[str, str]:
    """docs/architecture.md's package table: package -> what its row says it owns."""
    rows = {}
    for line in DOC.read_text(encoding="utf-8").splitlines():
        m = re.match(r"\| `([a-z0-9_]+)` \| (.*) \|$", line)
        if m:
            rows[m.group(1)] = m.group(2)
    return rows


def test_the_documented_packages_are_the_packages(source) -> None:
    public = {name.split(".")[1] for name in source.paths if "." in name}
    assert set(_doc_table()) == {p for p in public if not p.startswith("_")}


def test_every_module_the_package_table_names_exists(source) -> None:
    """A backticked ``_name`` or ``name/`` in a package's row is one of its modules or
    sub-packages (``live``'s ``store/``, ``valve``'s ``_kernel``)."""
    missing = []
    for package, owns in _doc_table().items():
        for word in re.findall(r"`([A-Za-z0-9_./]+)`", owns):
            name = word.rstrip("/").replace("/", ".")
            if not (word.startswith("_") or word.endswith("/")):
                continue
            if f"valvewatch.{package}.{name}" not in source.paths:
                missing.append(f"{package}: {word}")
    assert missing == []


def test_every_package_and_sub_package_says_what_it_is(source) -> None:
    bare = [
        name
        for name, path in source.paths.items()
        if path.name == "__init__.py" and not ast.get_docstring(source.trees[name])
    ]
    assert bare == []
