"""``valvewatch monitor`` with a ``[web]`` table: the dashboard runs beside the monitor."""

from __future__ import annotations

import json
import socket
import threading
import time
import urllib.request

import pytest

pytest.importorskip("asyncua")
pytest.importorskip("starlette")

from valvewatch.cli import main
from valvewatch.live import ConfigError, load_config
from valvewatch.web import WebSettings, web_settings


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_web_table_is_checked_with_its_keys(tmp_path, model_file, monitor_config):
    cfg = tmp_path / "m.toml"
    ep = "opc.tcp://127.0.0.1:4840"
    cfg.write_text(monitor_config(str(model_file), ep, extra="[web]\nport = 8123\n"))
    assert web_settings(cfg) == WebSettings(port=8123)
    assert load_config(cfg).valves[0].name == "V003"  # the monitor accepts [web]
    cfg.write_text(monitor_config(str(model_file), ep))
    assert web_settings(cfg) is None
    bad = '[web]\nport = "x"\nread_only = 1\npoll_s = -1\ncolour = "red"\n'
    cfg.write_text(monitor_config(str(model_file), ep, extra=bad))
    with pytest.raises(ConfigError) as e:
        web_settings(cfg)
    msg = str(e.value)
    assert "[web]" in msg and "'colour'" in msg and "'port'" in msg and "'read_only'" in msg
    assert "'poll_s'" in msg and "\n" not in msg
    cfg.write_text(monitor_config(str(model_file), ep, extra='[web]\nhost = "0.0.0.0"\n'))
    with pytest.raises(ConfigError, match="'token'"):
        web_settings(cfg)
    # beyond loopback the token must be one a guess does not find
    weak = '[web]\nhost = "0.0.0.0"\ntoken = "aaaaaaaa"\n'
    cfg.write_text(monitor_config(str(model_file), ep, extra=weak))
    with pytest.raises(ConfigError, match="\\[web\\]: 'token' has 8 characters, fewer than 16"):
        web_settings(cfg)
    strong = '[web]\nhost = "0.0.0.0"\ntoken = "Zq7-xP2mR9vK4tLw8sYc"\n'
    cfg.write_text(monitor_config(str(model_file), ep, extra=strong))
    assert web_settings(cfg).token == "Zq7-xP2mR9vK4tLw8sYc"


def test_monitor_serves_the_dashboard_while_it_runs(tmp_path, model_file, monitor_config):
    port = _free_port()
    cfg = tmp_path / "m.toml"
    source = f"opc.tcp://127.0.0.1:{_free_port()}"  # nothing listens: signals missing
    cfg.write_text(monitor_config(str(model_file), source, extra=f"[web]\nport = {port}\n"))
    seen: list[dict] = []

    def poll() -> None:
        deadline = time.monotonic() + 8
        while time.monotonic() < deadline and not seen:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/valves", timeout=1) as r:
                    d = json.loads(r.read())
                if d["valves"] and d["valves"][0]["status"] == "failure":
                    seen.append(d)
            except OSError:
                pass
            time.sleep(0.2)

    t = threading.Thread(target=poll)
    t.start()
    assert main(["monitor", str(cfg), "--duration", "4"]) == 0
    t.join()
    assert seen, "the dashboard did not show the monitored valve"
    (v,) = seen[0]["valves"]
    assert v["valve"] == "V003" and v["reasons"] == ["signals missing"]
    with pytest.raises(OSError):  # stopped with the monitor
        urllib.request.urlopen(f"http://127.0.0.1:{port}/api/valves", timeout=1)


def test_a_dashboard_that_cannot_bind_leaves_the_monitor_running(
    tmp_path, model_file, monitor_config, caplog
):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        cfg = tmp_path / "m.toml"
        source = f"opc.tcp://127.0.0.1:{_free_port()}"
        cfg.write_text(monitor_config(str(model_file), source, extra=f"[web]\nport = {port}\n"))
        assert main(["monitor", str(cfg), "--duration", "2"]) == 0
    assert "dashboard could not start" in caplog.text
    from valvewatch.live import Store

    with Store(tmp_path / "store") as s:  # the monitor ran on
        assert s.state("V003").reasons == ("signals missing",)
