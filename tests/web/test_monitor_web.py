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

from ..helpers import free_port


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


@pytest.mark.slow
def test_monitor_serves_the_dashboard_while_it_runs(tmp_path, model_file, monitor_config):
    port = free_port()
    cfg = tmp_path / "m.toml"
    source = f"opc.tcp://127.0.0.1:{free_port()}"  # nothing listens: signals missing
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


@pytest.mark.slow
def test_a_dashboard_that_cannot_bind_leaves_the_monitor_running(
    tmp_path, model_file, monitor_config, caplog
):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        cfg = tmp_path / "m.toml"
        source = f"opc.tcp://127.0.0.1:{free_port()}"
        cfg.write_text(monitor_config(str(model_file), source, extra=f"[web]\nport = {port}\n"))
        assert main(["monitor", str(cfg), "--duration", "2"]) == 0
    assert "dashboard could not start" in caplog.text
    from valvewatch.live import Store

    with Store(tmp_path / "store") as s:  # the monitor ran on
        assert s.state("V003").reasons == ("signals missing",)


OPERATOR_TOKEN = "t0k-Qv8ZmR2xW7pLs4Nc9aJ"
VIEWER_PASSWORD = "pass-Hy6Tb3Kq8Wm2Zr5X"


def _web_files(folder, *, viewer_password=VIEWER_PASSWORD):
    """A users file (operator ana by hash, viewer vic by password) and a certificate for
    127.0.0.1 with its key, in ``folder``."""
    from .test_service import _self_signed, _users_file

    folder.mkdir(exist_ok=True)
    users = _users_file(folder / "users.toml", viewer_password=viewer_password)
    return (users, *_self_signed(folder))


def test_the_web_table_takes_serves_options(tmp_path, model_file, monitor_config):
    users, _, _ = _web_files(tmp_path / "web")
    cfg = tmp_path / "m.toml"
    web = (
        '[web]\nhost = "0.0.0.0"\nusers = "web/users.toml"\nallowed_host = "HMI.plant.example"\n'
        'tls_cert = "web/cert.pem"\ntls_key = "web/key.pem"\ntimeout_s = 2\n'
        'timezone = "Europe/Warsaw"\n'
    )
    cfg.write_text(monitor_config(str(model_file), "opc.tcp://127.0.0.1:4840", extra=web))
    s = web_settings(cfg)
    assert s == WebSettings(
        host="0.0.0.0",
        users_file=users,
        allowed_host=("hmi.plant.example",),
        tls_cert=tmp_path / "web" / "cert.pem",
        tls_key=tmp_path / "web" / "key.pem",
        timeout_s=2.0,
        timezone="Europe/Warsaw",
    )
    assert [(u.name, u.role.value) for u in s.users] == [("ana", "operator"), ("vic", "viewer")]
    assert s.url == f"https://0.0.0.0:{s.port}/"
    arrays = web.replace('"HMI.plant.example"', '["hmi.plant.example", "10.0.0.5"]')
    cfg.write_text(monitor_config(str(model_file), "opc.tcp://127.0.0.1:4840", extra=arrays))
    assert web_settings(cfg).allowed_host == ("hmi.plant.example", "10.0.0.5")


@pytest.mark.parametrize(
    ("web", "words"),
    [
        (
            'host = "0.0.0.0"',
            "'host' 0.0.0.0 is reachable from other machines: give 'users' (a users file) "
            "or 'token' (needed by acknowledge and shelve), or read_only = true",
        ),
        ('host = "0.0.0.0"\nusers = "web/weak.toml"', "user[1].password has 5 characters"),
        ('users = "web/none.toml"', "'users' {dir}/web/none.toml: no such users file"),
        ("users = 3", "'users' must be a file name, got 3"),
        ('tls_cert = "web/cert.pem"', "'tls_cert' needs 'tls_key' too"),
        (
            'tls_cert = "web/key.pem"\ntls_key = "web/cert.pem"',
            "'tls_cert' {dir}/web/key.pem and 'tls_key' {dir}/web/cert.pem do not make",
        ),
        ('allowed_host = "http://hmi:80"', "'allowed_host' must be a host name or IP address"),
        ("allowed_host = [1]", "'allowed_host' must be a host name or an array of them"),
        ("timeout_s = 0", "'timeout_s' must be a positive number of seconds, got 0"),
        ('timezone = "Mars/Olympus"', "'timezone' must be an IANA time zone"),
        ("port = 70000", "'port' must be an integer 0..65535, got 70000"),
    ],
)
def test_the_web_tables_refusals_are_serves(tmp_path, model_file, monitor_config, web, words):
    _web_files(tmp_path / "web")
    (tmp_path / "web" / "weak.toml").write_text(
        (tmp_path / "web" / "users.toml").read_text().replace(VIEWER_PASSWORD, "hello")
    )
    cfg = tmp_path / "m.toml"
    extra = f"[web]\n{web}\n"
    cfg.write_text(monitor_config(str(model_file), "opc.tcp://127.0.0.1:4840", extra=extra))
    with pytest.raises(ConfigError) as e:
        web_settings(cfg)
    msg = str(e.value)
    assert msg.startswith(f"{cfg}: [web]: ") and "\n" not in msg
    assert words.format(dir=tmp_path) in msg


def test_a_refused_web_table_stops_the_monitor_with_one_line(
    tmp_path, model_file, monitor_config, capsys
):
    cfg = tmp_path / "m.toml"
    extra = '[web]\nhost = "0.0.0.0"\ntoken = "aaaaaaaa"\n'
    cfg.write_text(monitor_config(str(model_file), "opc.tcp://127.0.0.1:4840", extra=extra))
    assert main(["monitor", str(cfg), "--duration", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("valvewatch monitor: error: ") and "\n" not in err
    assert "[web]: 'token' has 8 characters, fewer than 16" in err
    assert not (tmp_path / "store").exists()  # refused before anything started


def _probe(url: str, cert, port: int, timeout_s: float) -> dict:
    """What the monitor's dashboard answers: without a user, as a viewer, by an allowed
    and a foreign host name; and how long it holds a connection that stops mid-head."""
    import base64
    import ssl

    import httpx

    tls = ssl.create_default_context(cafile=str(cert))
    viewer = "Basic " + base64.b64encode(f"vic:{VIEWER_PASSWORD}".encode()).decode()
    out: dict = {}
    with httpx.Client(base_url=url, verify=tls, timeout=5) as c:
        deadline = time.monotonic() + 6
        while time.monotonic() < deadline:  # until the monitor has judged the valve once
            if c.get("/api/valves", headers={"authorization": viewer}).json()["valves"]:
                break
            time.sleep(0.2)
        out["anonymous"] = c.get("/api/valves").status_code
        r = c.get("/api/valves/V003", headers={"authorization": viewer})
        out["viewer"] = r.status_code, r.json()
        h = {"authorization": viewer, "host": "hmi.plant.example"}
        out["allowed"] = c.get("/api/valves", headers=h).status_code
        h["host"] = "evil.example"
        out["foreign"] = c.get("/api/valves", headers=h).status_code
    raw = socket.create_connection(("127.0.0.1", port), timeout=timeout_s * 4)
    with tls.wrap_socket(raw, server_hostname="127.0.0.1") as s:
        s.sendall(b"GET /api/valves HTTP/1.1\r\nHost: localhost\r\n")  # and no more
        t0 = time.monotonic()
        try:
            s.recv(64)
        except (TimeoutError, OSError):
            pass
        out["held_s"] = time.monotonic() - t0
    return out


@pytest.mark.slow
def test_the_monitors_dashboard_takes_users_tls_hosts_and_timeout(
    tmp_path, model_file, monitor_config
):
    _, cert, _ = _web_files(tmp_path / "web")
    port = free_port()
    web = (
        f'description = "Feed water control"\narea = "Boiler house"\n[web]\nport = {port}\n'
        'users = "web/users.toml"\nallowed_host = "hmi.plant.example"\n'
        'tls_cert = "web/cert.pem"\ntls_key = "web/key.pem"\ntimeout_s = 1.5\n'
    )
    cfg = tmp_path / "m.toml"
    source = f"opc.tcp://127.0.0.1:{free_port()}"  # nothing listens: signals missing
    cfg.write_text(monitor_config(str(model_file), source, extra=web))
    url = f"https://127.0.0.1:{port}"
    seen: list[dict] = []
    failed: list[BaseException] = []

    def probe() -> None:
        deadline = time.monotonic() + 8
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
            except OSError:
                time.sleep(0.2)
                continue
            try:
                seen.append(_probe(url, cert, port, 1.5))
            except BaseException as exc:  # said by the test, not lost in the thread
                failed.append(exc)
            return

    t = threading.Thread(target=probe)
    t.start()
    assert main(["monitor", str(cfg), "--duration", "10"]) == 0
    t.join()
    assert not failed, failed
    assert seen, "the dashboard did not answer over TLS"
    out = seen[0]
    assert out["anonymous"] == 401  # a users file: every page needs a user
    status, v3 = out["viewer"]
    assert status == 200
    assert v3["tags"] == {"description": "Feed water control", "area": "Boiler house"}
    assert out["allowed"] == 200 and out["foreign"] == 400
    assert 1.0 < out["held_s"] < 5.0, f"held {out['held_s']:.1f} s with a 1.5 s timeout"


def test_the_docs_web_table_loads_as_written(tmp_path, model_file, monitor_config):
    """docs/monitoring.md's [web] example, with the files it names, is a valid table."""
    import re
    import shutil
    import tomllib
    from pathlib import Path

    doc = (Path(__file__).parents[2] / "docs" / "monitoring.md").read_text(encoding="utf-8")
    (block,) = re.findall(r"```toml\n(\[web\]\n.*?)```", doc, flags=re.S)
    users, cert, key = _web_files(tmp_path / "web")
    shutil.copy(users, tmp_path / "users.toml")
    shutil.copy(cert, tmp_path / "hmi.pem")
    shutil.copy(key, tmp_path / "hmi.key")
    cfg = tmp_path / "plant.toml"
    cfg.write_text(monitor_config(str(model_file), "opc.tcp://127.0.0.1:4840", extra=block))
    s = web_settings(cfg)
    table = tomllib.loads(block)["web"]
    assert (s.host, s.port, s.read_only, s.poll_s) == (
        table["host"],
        table["port"],
        table["read_only"],
        table["poll_s"],
    )
    assert s.allowed_host == tuple(table["allowed_host"]) and s.timezone == table["timezone"]
    assert (s.users_file, s.tls_cert, s.tls_key) == tuple(
        tmp_path / table[k] for k in ("users", "tls_cert", "tls_key")
    )
    assert len(s.users) == 2 and s.timeout_s == table["timeout_s"] == WebSettings().timeout_s
