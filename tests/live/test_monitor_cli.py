"""`valvewatch monitor` through main([...]): config errors before anything starts, no server."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("asyncua")

from valvewatch.cli import main

from ..helpers import free_port

CONFIG = """
[source]
endpoint = "opc.tcp://127.0.0.1:{port}"
namespace = "urn:valvewatch:sim-plant"
reconnect_min_s = 0.2
reconnect_max_s = 0.4
timeout_s = 1.0

[store]
path = "store"
flush_s = 0.3

[[valve]]
name = "V001"
model = "v.json"
input = "Plant/V001/Input"
position = "Plant/V001/Position"
input_range = [20.0, 100.0]
position_range = [0.0, 100.0]
stale_after_s = 1.0
"""


def test_config_error_is_one_line_and_nothing_starts(tmp_path, model_file, capsys):
    cfg = tmp_path / "m.toml"
    cfg.write_text(CONFIG.format(port=4840).replace('model = "v.json"', 'model = "none.json"'))
    assert main(["monitor", str(cfg)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "[[valve]] 1 (V001): 'model'" in err
    assert not (tmp_path / "store").exists()
    assert main(["monitor", str(tmp_path / "missing.toml")]) == 2
    assert "no such configuration file" in capsys.readouterr().err


def test_config_errors_keep_the_file_s_key_names(tmp_path, model_file, capsys):
    cfg = tmp_path / "m.toml"
    cfg.write_text(CONFIG.format(port=4840).replace("input_range = [20.0, 100.0]\n", ""))
    assert main(["monitor", str(cfg)]) == 2
    err = capsys.readouterr().err.strip()
    assert "(e.g. input_range = [20.0, 100.0])" in err  # the TOML key, not the option
    assert "--input-range" not in err


@pytest.mark.slow
def test_unreachable_source_keeps_retrying_and_reports_failure(tmp_path, model_file, capsys):
    cfg = tmp_path / "m.toml"
    cfg.write_text(CONFIG.format(port=free_port()))  # nothing listens there
    assert main(["monitor", str(cfg), "--duration", "2"]) == 0
    out = capsys.readouterr().out.splitlines()
    # the change to Failure is printed once, at the default verbosity
    changes = [ln for ln in out if "NE 107: " in ln]
    assert len(changes) == 1 and changes[0].endswith("  V001  NE 107: Function check -> Failure "
                                                    "(signals missing)"), out  # fmt: skip
    assert main(["alarms", str(tmp_path / "store"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"alarms": []}
    from valvewatch.live import NE107, Store

    with Store(tmp_path / "store") as s:
        st = s.state("V001")
        assert st.status is NE107.FAILURE and st.reasons == ("signals missing",)
        assert st.window_seq == 0 and s.history().empty


def test_status_lines_print_each_change_once_with_its_reasons():
    from types import SimpleNamespace

    from valvewatch.cli._monitor import status_lines
    from valvewatch.live import NE107

    now = {"V001": (NE107.CHECK_FUNCTION, ()), "V002": (NE107.CHECK_FUNCTION, ())}
    service = SimpleNamespace(
        monitors=now,
        published_status=lambda v: SimpleNamespace(status=now[v][0], reasons=now[v][1]),
    )
    shown: dict = {}
    assert status_lines(service, shown, 0.0) == []  # the first status: no line
    now["V001"] = (NE107.NORMAL, ())
    now["V002"] = (NE107.FAILURE, ("signals lost",))
    assert status_lines(service, shown, 0.0) == [
        "1970-01-01T00:00:00.000000+00:00  V001  NE 107: Function check -> Good",
        "1970-01-01T00:00:00.000000+00:00  V002  NE 107: Function check -> Failure (signals lost)",
    ]
    assert status_lines(service, shown, 1.0) == []  # unchanged: nothing more
    now["V001"] = (NE107.MAINTENANCE_REQUIRED, ("2 of the last 3 windows faulty",))
    (line,) = status_lines(service, shown, 2.0)
    assert line.endswith(
        "V001  NE 107: Good -> Maintenance required (2 of the last 3 windows faulty)"
    )
