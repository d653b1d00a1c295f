"""`valvewatch demo --live`: plant, monitor and its server over OPC UA on 127.0.0.1, bounded."""

from __future__ import annotations

import sys
import time

import pytest

from valvewatch.cli import main


@pytest.mark.slow
def test_demo_live_prints_the_alarm_with_its_ne107_status(tmp_path, capsys):
    pytest.importorskip("asyncua")
    out = tmp_path / "live"
    t0 = time.perf_counter()
    assert main(["demo", "--live", "--valves", "3", "--speed", "25", "--out", str(out)]) == 0
    wall = time.perf_counter() - t0
    text = capsys.readouterr().out
    alarm_lines = [ln for ln in text.splitlines() if ln.startswith("  t = ")]
    # the alarm on the valve with friction, printed as it was raised, with NE 107 status
    assert alarm_lines and all(" V002 " in ln for ln in alarm_lines), text
    assert "normal -> unacknowledged" in alarm_lines[0]
    assert "NE 107: Maintenance required (4)" in alarm_lines[0]
    # read back over the monitor's OPC UA server
    assert "V002  DeviceHealth 4 (Maintenance required)  AlarmState unacknowledged" in text
    for v in ("V001", "V003"):
        assert f"{v}  DeviceHealth 0 (Good)  AlarmState normal" in text
    assert "2 of 2 healthy valves raised none" in text
    raised = float(text.split("V002 raised its alarm ")[1].split(" s")[0])
    assert 0 < raised <= 3 * 16.0 + 30.0  # within 3 windows of the friction's full size
    assert wall < 120  # bounded (200 simulated s at x25, training included; loaded CI)
    # the store it leaves answers `alarms`
    assert main(["alarms", str(out / "store"), "--json"]) == 0
    assert '"V002"' in capsys.readouterr().out


def test_demo_live_without_asyncua_says_how_to_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "valvewatch.live._live_demo", None)
    assert main(["demo", "--live"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'valvewatch[live]'" in err and "Traceback" not in err
