"""The position trace and the diagnosis on the dashboard: endpoint, page and alarm list."""

from __future__ import annotations

import pytest

pytest.importorskip("starlette", reason="the web extra is not installed")

from valvewatch.live import AlarmState, Store, Transition
from valvewatch.web import create_app

from .conftest import END
from .servers import local_client


@pytest.fixture(scope="module")
def dclient(diagnosed_store):
    return local_client(create_app(diagnosed_store))


def test_trace_gives_every_stored_sample_when_the_chart_is_wide_enough(dclient, diagnosed_store):
    d = dclient.get("/api/valves/V002/trace?since=2026-12-15T11:56:40Z&points=5000").json()
    with Store(diagnosed_store) as s:
        tr = s.trace("V002")
    assert d["stored"] is True and d["note"] is None
    assert d["samples"] == tr.size == 1920 and d["decimated"] is False  # 12 windows of 160
    assert d["t"] == pytest.approx(tr.t.tolist())
    assert d["position"]["min"] == pytest.approx(tr.position.tolist(), abs=1e-4)
    assert d["predicted"]["max"] == pytest.approx(tr.predicted.tolist(), abs=1e-4)
    assert d["residual"]["min"] == pytest.approx(tr.residual.tolist(), abs=1e-4)
    assert d["input"]["max"] == pytest.approx(tr.input.tolist(), abs=1e-4)


def test_trace_is_decimated_min_max_and_keeps_the_extremes(dclient):
    whole = dclient.get("/api/valves/V002/trace?points=5000").json()
    d = dclient.get("/api/valves/V002/trace?points=100").json()
    # the default span: the hour before the last committed sample, which holds them all
    assert d["samples"] == whole["samples"] == 1920
    assert d["decimated"] is True and d["points"] <= 100 and sum(d["count"]) == 1920
    for k in ("position", "predicted", "residual"):
        assert max(d[k]["max"]) == pytest.approx(max(whole[k]["max"]))
        assert min(d[k]["min"]) == pytest.approx(min(whole[k]["min"]))


def test_a_span_of_the_trace(dclient):
    d = dclient.get(
        "/api/valves/V002/trace?since=2026-12-15T11:57:00Z&until=2026-12-15T11:57:10Z"
    ).json()
    assert d["samples"] == 100
    assert all(END - 180.0 <= t < END - 170.0 for t in d["t"])


@pytest.mark.parametrize(
    ("url", "status", "words"),
    [
        ("/api/valves/V002/trace?points=0", 400, "points"),
        ("/api/valves/V002/trace?points=many", 400, "points"),
        ("/api/valves/V002/trace?since=soon", 400, "date-time"),
        ("/api/valves/V002/trace?since=2026-12-15T12:00Z&until=2026-12-15T11:00Z", 400, "since"),
        ("/api/valves/V002/trace?valve=V001", 400, "unknown query parameter 'valve'"),
        ("/api/valves/V002/trace?since=1h&since=2h", 400, "more than once"),
        ("/api/valves/V404/trace", 404, "no valve 'V404'"),
        ("/api/valves/%3Cb%3E/trace", 400, "valve name"),
    ],
)
def test_bad_trace_requests_are_4xx_with_a_message(dclient, url, status, words):
    r = dclient.get(url)
    assert r.status_code == status and words in r.json()["error"]


def test_a_long_span_asks_to_zoom_in(dclient):
    d = dclient.get("/api/valves/V002/trace?since=2026-12-01T00:00Z").json()
    assert d["samples"] == 0 and "zoom in" in d["note"]


def test_a_store_without_traces_says_so(store):
    c = local_client(create_app(store))
    d = c.get("/api/valves/V003/trace").json()
    assert d["stored"] is False and d["note"].startswith("no trace stored") and d["t"] == []
    html = c.get("/valves/V003").text
    assert 'id="chart-position"' in html and "not diagnosed" in html  # windows from before


def test_the_valve_and_the_alarms_carry_the_diagnosis_and_priority(dclient):
    v = dclient.get("/api/valves/V002").json()
    assert v["priority"] == "high"
    f = v["last_fault"]
    assert f["fault"] == "friction" and f["size"] == pytest.approx(10.0, abs=0.5)
    assert f["diagnosis"].startswith("friction rose from 5.0 % to about")
    raise_row = next(j for j in v["journal"] if j["to_state"] == "unacknowledged")
    assert raise_row["diagnosis"].startswith("friction rose from 5.0 % to about")
    assert raise_row["priority"] == "high" and raise_row["ranked"][0]["fault"] == "friction"
    assert dclient.get("/api/valves/V001").json()["last_fault"] is None
    (a,) = dclient.get("/api/alarms").json()["alarms"]
    assert (a["valve"], a["priority"], a["priority_rank"]) == ("V002", "high", 1)
    assert a["diagnosis"].startswith("friction rose")
    html = dclient.get("/valves/V002").text
    assert "Latest faulty window" in html and "friction rose from 5.0 %" in html


def test_a_stored_diagnosis_is_shown_as_text(tmp_path, store):
    """A diagnosis text with markup (the journal is a file anyone could write) is escaped."""
    evil = '<img src=x onerror="alert(1)">'
    with Store(store) as s, s.transaction("V003") as tx:
        tx.add_transitions(
            [
                Transition(
                    END + 1, AlarmState.NORMAL, AlarmState.UNACKNOWLEDGED, "test", "window",
                    diagnosis=evil, ranked='[{"fault": "<b>x</b>"}]',
                )
            ]
        )  # fmt: skip
    c = local_client(create_app(store))
    html = c.get("/valves/V003").text
    assert evil not in html and "&lt;img src=x onerror=&#34;alert(1)&#34;&gt;" in html
