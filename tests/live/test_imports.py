"""The core package and the CLI do not import asyncua until a live command runs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.mark.slow
def test_no_asyncua_at_import_time():
    code = (
        "import sys, valvewatch, valvewatch.live, valvewatch.cli\n"
        "from valvewatch.cli import build_parser; build_parser()\n"
        "assert 'asyncua' not in sys.modules, 'asyncua imported'\n"
        "print('ok')"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(SRC)},
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_lazy_names():
    pytest.importorskip("asyncua")
    import valvewatch.live as live

    assert live.SIM_PLANT_NAMESPACE == "urn:valvewatch:sim-plant"
    assert live.MonitorService.__name__ == "MonitorService"
    assert live.MONITOR_NAMESPACE == "urn:valvewatch:monitor"
    assert live.MonitorServer.__name__ == "MonitorServer"
    assert callable(live.run_live_demo)
    with pytest.raises(AttributeError):
        _ = live.NoSuchName
