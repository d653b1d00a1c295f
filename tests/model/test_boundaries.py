"""The model/training boundary: training knows no NARX internals; model uses only public names
of the other subpackages."""

from __future__ import annotations

import ast
from pathlib import Path

import valvewatch

SRC = Path(valvewatch.__file__).parent
SUBPACKAGES = {p.name for p in SRC.iterdir() if (p / "__init__.py").exists()}


def _imports(package: str) -> list[tuple[str, str]]:
    """(module file, absolute imported module) for every import in ``package``."""
    out = []
    for path in (SRC / package).rglob("*.py"):
        rel = path.relative_to(SRC.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        else:
            parts = parts[:-1]  # the module's package
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = parts[: len(parts) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                names = [f"{mod}.{a.name}" for a in node.names]
                out += [(str(rel), m) for m in [mod, *names]]
            elif isinstance(node, ast.Import):
                out += [(str(rel), a.name) for a in node.names]
    return out


def test_training_imports_nothing_of_the_model() -> None:
    bad = [(f, m) for f, m in _imports("training") if m.startswith("valvewatch.model")]
    assert bad == []


def test_model_imports_no_private_module_of_another_subpackage() -> None:
    bad = []
    for f, m in _imports("model"):
        parts = m.split(".")
        if len(parts) >= 3 and parts[0] == "valvewatch" and parts[1] in SUBPACKAGES - {"model"}:
            if parts[2].startswith("_"):
                bad.append((f, m))
    assert bad == []


def test_the_boundary_test_sees_imports() -> None:
    found = {m for _, m in _imports("model")}
    assert "valvewatch.training" in found and "valvewatch.metrics" in found
