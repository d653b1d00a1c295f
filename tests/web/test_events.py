"""Live updates: /api/events over real uvicorn on 127.0.0.1, read with httpx."""

from __future__ import annotations

import signal
import threading
import time

import httpx
import pytest

pytest.importorskip("uvicorn", reason="the web extra is not installed")

from valvewatch.live import Store, apply_action
from valvewatch.web import create_app
from valvewatch.web._data import StoreReader

from .servers import ServeProcess, ThreadedServer, wait_for


def Threaded(path, **kw) -> ThreadedServer:
    """The dashboard over ``path`` under uvicorn in a thread (signals left alone)."""
    return ThreadedServer(create_app(path, **kw))


def _events(lines, until: float):
    """(event, data) pairs and comment lines (as (":", text)) from an SSE line stream."""
    name, data = None, None
    for line in lines:
        if time.monotonic() > until:
            return
        if line.startswith(":"):
            yield (":", line[1:].strip())
        elif line.startswith("event:"):
            name = line[6:].strip()
        elif line.startswith("data:"):
            data = line[5:].strip()
        elif line == "" and name is not None:
            yield (name, data)
            name, data = None, None


@pytest.fixture
def threaded(store):
    s = Threaded(store, watch_s=0.1, heartbeat_s=0.4, max_streams=2)
    yield s
    s.stop()


def test_a_change_to_the_store_is_pushed_and_quiet_times_have_a_heartbeat(threaded, store):
    with httpx.stream("GET", threaded.url + "/api/events", timeout=10) as r:
        assert r.status_code == 200
        assert r.headers["content-type"].startswith("text/event-stream")
        ev = _events(r.iter_lines(), time.monotonic() + 10)
        assert next(ev) == ("hello", '{"changes": 0}')
        assert next(ev) == (":", "heartbeat")  # nothing changed for heartbeat_s
        with Store(store) as s:
            apply_action(s, "V003", "ack", time.time(), by="cli")
        assert next(e for e in ev if e[0] != ":") == ("change", '{"changes": 1}')


def test_no_change_means_no_change_event(threaded):
    with httpx.stream("GET", threaded.url + "/api/events", timeout=10) as r:
        seen = [e[0] for e in _events(r.iter_lines(), time.monotonic() + 1.5)]
    assert seen[0] == "hello" and set(seen[1:]) == {":"} and len(seen) >= 3


def test_streams_are_bounded_and_a_closed_one_frees_its_place(threaded):
    url = threaded.url + "/api/events"
    with httpx.stream("GET", url, timeout=10) as a, httpx.stream("GET", url, timeout=10) as b:
        assert a.status_code == b.status_code == 200
        r = httpx.get(url, timeout=10)
        assert r.status_code == 503 and "falls back to polling" in r.json()["error"]
        assert r.json()["status"] == 503
    # the server sees the disconnect at the next heartbeat
    wait_for(lambda: not threaded.app.state.events.clients, 5, "the closed streams freed")
    with httpx.stream("GET", url, timeout=10) as c:
        assert c.status_code == 200
    assert httpx.get(url + "?x=1", timeout=10).status_code == 400


def test_stopping_the_server_ends_open_streams(store):
    s = Threaded(store, watch_s=0.1, heartbeat_s=30.0)
    got: list[tuple[str, str | None]] = []

    def read() -> None:
        with httpx.stream("GET", s.url + "/api/events", timeout=30) as r:
            got.extend(_events(r.iter_lines(), time.monotonic() + 30))

    reader = threading.Thread(target=read)
    reader.start()
    wait_for(lambda: bool(got), 10, "the stream's hello")
    assert s.stop() < 5  # not the 30 s heartbeat, nor uvicorn's graceful timeout
    reader.join(10)
    assert [e[0] for e in got] == ["hello", "bye"]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
@pytest.mark.slow
def test_serve_stops_at_a_signal_with_a_stream_open(store, sig):
    srv = ServeProcess(store)
    proc = srv.proc
    try:
        with httpx.stream("GET", srv.url + "/api/events", timeout=20) as r:
            lines = r.iter_lines()
            assert next(lines).startswith("retry:")
            t = time.monotonic()
            proc.send_signal(sig)
            rest = list(lines)  # the server ends the stream
            assert "event: bye" in rest
        proc.wait(10)
        assert time.monotonic() - t < 5
        assert proc.returncode in (0, -sig, 128 + sig)
    finally:
        srv.stop()


def test_an_unchanged_store_reads_no_state_again(store):
    reader = StoreReader(store)
    calls = []
    real = reader._fleet
    reader._fleet = lambda: calls.append(1) or real()  # type: ignore[method-assign]
    first = reader.fleet(time.time())
    again = reader.fleet(time.time() + 60)
    assert len(calls) == 1 and [r["valve"] for r in again] == [r["valve"] for r in first]
    assert again[0]["age_s"] == pytest.approx(first[0]["age_s"] + 60, abs=1)
    with Store(store) as s:
        apply_action(s, "V003", "ack", time.time(), by="cli")
    after = {r["valve"]: r for r in reader.fleet(time.time())}
    assert len(calls) == 2 and after["V003"]["alarm_state"] == "acknowledged"
    reader.close()


@pytest.mark.slow
def test_the_fleet_body_is_the_fleet_as_json_with_fresh_ages(store, fleet_results):
    import json

    from valvewatch.report import dumps
    from valvewatch.web._fleet_json import FleetJson
    from valvewatch.web._fleet_source import open_source

    for path in (store, fleet_results):
        reader = open_source(path)
        body = FleetJson(reader)
        for now in (1_797_336_100.0, 1_797_336_160.5):  # the second reuses the first's JSON
            got = json.loads(body.body(now))
            assert got == json.loads(dumps({"now": now, "valves": reader.fleet(now)}))
        assert got["valves"][0]["age_s"] is not None
        reader.close()
