"""The command line's logic count (``benchmarks/cli_logic.py``) covers every function.

Its table classifies each function of ``src/valvewatch/cli/`` by reading it; a function
added, renamed or removed without its row changed fails here.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("cli_logic", ROOT / "benchmarks" / "cli_logic.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_cli_function_is_classified_and_every_row_is_a_function() -> None:
    mod = _script()
    assert mod.mismatch(mod.functions()) == []
    assert set(mod.CATEGORIES.values()) <= set(mod.KINDS)


def test_the_check_sees_a_new_and_a_removed_function(tmp_path: Path) -> None:
    mod = _script()
    code = 'def f():\n    """Doc."""\n    return 1\n\n\ndef g():\n    pass\n'
    (tmp_path / "_x.py").write_text(code)
    found = mod.functions(tmp_path)
    assert found == {"_x.f": 2, "_x.g": 2}  # the def line and the body, no docstring
    assert mod.mismatch(found, {"_x.f": "glue", "_x.h": "LOGIC"}) == [
        "not classified: _x.g",
        "classified but not in the source: _x.h",
    ]
    m = mod.measure(found, {"_x.f": "glue", "_x.g": "LOGIC"})
    assert m["logic"] == [{"function": "_x.g", "lines": 2}]
