"""The dashboard's endpoints through Starlette's test client: data, validation, escaping, token."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("starlette", reason="the web extra is not installed")

from valvewatch._users import Role, User, Users, hash_secret
from valvewatch.cli import main
from valvewatch.live import Store, apply_action
from valvewatch.web import check_binding, create_app, is_loopback

from .servers import local_client

TOKEN = "s3cret-token"
#: A token a non-loopback bind accepts (16 varied characters and more).
STRONG = "Zq7-xP2mR9vK4tLw8sYc"
END = 1_797_336_000.0  # the sample stores' last window: 2026-12-15T12:00:00Z


def _users(*rows: tuple[str, str, str]) -> Users:
    """Users of (name, role, secret), hashed cheaply for the tests."""
    return Users(User(n, Role(r), hash_secret(secret, log2_n=4)) for n, r, secret in rows)


@pytest.fixture
def client(store):
    return local_client(create_app(store))


def test_fleet_json_has_every_valve_with_its_status_and_last_window(client):
    d = client.get("/api/valves").json()
    by = {v["valve"]: v for v in d["valves"]}
    assert sorted(by) == [f"V{i:03d}" for i in range(1, 13)]
    v3 = by["V003"]
    assert (v3["status"], v3["status_code"], v3["alarm_state"]) == (
        "maintenance_required",
        4,
        "unacknowledged",
    )
    assert v3["last_window"]["end_unix"] == END and v3["last_window"]["faulty"] is True
    assert v3["last_window"]["score"] > v3["last_window"]["threshold"] == 0.35
    assert v3["windows"] == 60
    assert by["V002"]["status"] == "failure" and by["V001"]["status"] == "normal"


def test_windows_are_decimated_to_the_asked_columns(client):
    d = client.get("/api/valves/V003/windows?points=6").json()
    assert d["windows"] == 60 and d["points"] <= 6 and d["decimated"] is True
    assert sum(d["count"]) == 60
    whole = client.get("/api/valves/V003/windows?points=1000").json()
    assert whole["points"] == 60 and whole["decimated"] is False
    top = max(whole["score"]["max"])
    assert max(d["score"]["max"]) == top and min(d["score"]["min"]) == min(whole["score"]["min"])
    span = client.get(
        "/api/valves/V003/windows?since=2026-12-15T11:00:00Z&until=2026-12-15T11:30Z"
    ).json()
    assert span["windows"] == 11  # windows end every 160 s: 11:02:40 ... 11:29:20
    assert all(1_797_332_400 <= t < 1_797_334_200 for t in span["t"])


@pytest.mark.parametrize(
    ("url", "status", "words"),
    [
        ("/api/valves/V003/windows?points=0", 400, "points"),
        ("/api/valves/V003/windows?points=abc", 400, "points"),
        ("/api/valves/V003/windows?points=99999", 400, "points"),
        ("/api/valves/V003/windows?since=yesterday", 400, "date-time"),
        ("/api/valves/V003/windows?since=2026-12-15T12:00Z&until=2026-12-15T11:00Z", 400, "since"),
        ("/api/valves/V003/windows?colour=red", 400, "unknown query parameter 'colour'"),
        ("/api/valves/V003/windows?points=5&points=6", 400, "more than once"),
        ("/api/valves/V999/windows", 404, "no valve 'V999'"),
        ("/api/valves/%3Cscript%3E/windows", 400, "valve name"),
        ("/api/alarms?all=maybe", 400, "The 'all' parameter must be 0 or 1. Got 'maybe'"),
        ("/api/nothing", 404, "no page"),
    ],
)
def test_bad_requests_are_4xx_json_with_a_message(client, url, status, words):
    r = client.get(url)
    assert r.status_code == status
    assert r.headers["content-type"] == "application/json"
    assert words in r.json()["error"] and "Traceback" not in r.text


def test_pages_escape_what_the_request_and_the_store_say(client, store):
    r = client.get("/valves/%3Cscript%3Ealert(1)")
    assert r.status_code == 400 and r.headers["content-type"].startswith("text/html")
    assert "<script>alert" not in r.text and "&lt;script&gt;alert(1)" in r.text
    r = client.get("/no/%3Cb%3Ehere")
    assert r.status_code == 404 and "<b>" not in r.text and "&lt;b&gt;here" in r.text
    with Store(store) as s:
        apply_action(s, "V003", "ack", END + 60, by="<script>alert('by')</script>")
    page = client.get("/valves/V003").text
    assert "<script>alert" not in page and "&lt;script&gt;alert(&#39;by&#39;)" in page
    assert "script-src 'self'" in client.get("/").headers["content-security-policy"]


def test_pages_render(client):
    for url in ("/", "/alarms", "/valves/V003"):
        r = client.get(url)
        assert r.status_code == 200 and 'src="/static/common.js"' in r.text
        # the scripts learn what the store can do from the page, not which kind it is
        for flag in ("grows", "alarms", "actions", "trace"):
            assert f'data-{flag}="1"' in r.text
        assert "data-source=" not in r.text
    assert "Maintenance required" in client.get("/valves/V003").text
    assert client.get("/static/chart.js").status_code == 200
    assert client.get("/static/../_app.py").status_code == 404


def test_alarms_list_and_actions_go_to_the_store(client, store):
    (a2, a3, a5) = client.get("/api/alarms").json()["alarms"]
    # V002's fault alarm stays in the list while its signals are lost
    assert (a2["valve"], a2["state"], a2["status"]) == ("V002", "unacknowledged", "failure")
    # the priority is the alarm's own (the sample store's valves keep the default, low)
    assert (a3["valve"], a3["state"], a3["priority"]) == ("V003", "unacknowledged", "low")
    assert a3["priority_rank"] == 3
    assert a5["valve"] == "V005" and a5["state"] == "shelved"
    assert len(client.get("/api/alarms?all=1").json()["alarms"]) == 12
    # who acted is the signed-in user, never a text the body gives
    r = client.post("/api/alarms/V003/ack", json={"by": "op1"})
    assert r.status_code == 400 and "unknown field 'by'" in r.json()["error"]
    r = client.post("/api/alarms/V003/ack", json={})
    assert r.status_code == 200 and r.json()["state"] == "acknowledged" and r.json()["changed"]
    r = client.post("/api/alarms/V003/shelve", json={"for": "8h"})
    assert r.json()["transitions"] == [
        {"from": "acknowledged", "to": "shelved", "cause": "shelved for 8 h"}
    ]
    with Store(store) as s:
        assert s.state("V003").alarm.state.value == "shelved"
        assert [j.by for j in s.journal("V003")][-2:] == ["web", "web"]
    # the same action from the command line agrees with the web's result
    assert main(["alarms", "unshelve", str(store), "V003"]) == 0
    with Store(store) as s:
        now = s.state("V003").alarm.state.value
    assert now != "shelved" and client.get("/api/valves/V003").json()["alarm"]["state"] == now


@pytest.mark.parametrize(
    ("kwargs", "status", "words"),
    [
        ({"json": {"for": "soon"}}, 400, "duration"),
        ({"json": {}}, 400, "shelve needs 'for'"),
        ({"json": {"for": "1h", "extra": 1}}, 400, "unknown field 'extra'"),
        ({"content": "{not json", "headers": {"content-type": "application/json"}}, 400, "JSON"),
        ({"content": "for=1h", "headers": {"content-type": "text/plain"}}, 415, "json"),
        ({"json": {"for": "1h"}, "headers": {"origin": "http://x.example"}}, 403, "another site"),
    ],
)
def test_bad_actions_are_refused(client, store, kwargs, status, words):
    r = client.post("/api/alarms/V003/shelve", **kwargs)
    assert r.status_code == status and words in r.json()["error"]
    with Store(store) as s:
        assert s.state("V003").alarm.state.value == "unacknowledged"


def test_unknown_action_and_valve(client):
    assert client.post("/api/alarms/V003/explode", json={}).status_code == 404
    assert client.post("/api/alarms/V999/ack", json={}).status_code == 404
    assert client.get("/api/alarms/V003/ack").status_code == 405


def test_token_and_read_only(store):
    c = local_client(create_app(store, token=TOKEN))
    assert c.post("/api/alarms/V003/ack", json={}).status_code == 401
    bad = {"authorization": "Bearer nope"}
    assert c.post("/api/alarms/V003/ack", json={}, headers=bad).status_code == 401
    good = {"authorization": f"Bearer {TOKEN}"}
    assert c.post("/api/alarms/V003/ack", json={}, headers=good).json()["state"] == "acknowledged"
    assert 'data-token-required="1"' in c.get("/").text
    ro = local_client(create_app(store, read_only=True))
    r = ro.post("/api/alarms/V003/shelve", json={"for": "1h"})
    assert r.status_code == 403 and "read-only" in r.json()["error"]
    assert ro.get("/api/valves").status_code == 200


def test_binding_rule():
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.0.2.7")
    check_binding("127.0.0.1", 8050, None, False)
    check_binding("127.0.0.1", 8050, "short", False)  # loopback: this machine's users only
    check_binding("0.0.0.0", 8050, STRONG, False)
    check_binding("0.0.0.0", 8050, None, True)
    with pytest.raises(Exception, match="--token"):
        check_binding("0.0.0.0", 8050, None, False)
    # beyond loopback a token must be one a guess does not find
    for weak, words in (("aaaaaaaa", "fewer than 16"), (" " * 20, "blank"), ("ab" * 10, "guess")):
        with pytest.raises(Exception, match=words):
            check_binding("0.0.0.0", 8050, weak, False)
    with pytest.raises(Exception, match=r"user\[0\]\.password has 5"):
        check_binding("0.0.0.0", 8050, None, False, _users(("u", "operator", "hello")),
                      [("u.toml user[0].password", "hello")])  # fmt: skip


def test_serve_cli_refuses_bad_setups(store, tmp_path, capsys):
    assert main(["serve", str(store), "--host", "0.0.0.0"]) == 2
    assert "--token" in capsys.readouterr().err
    assert main(["serve", str(tmp_path / "none")]) == 2
    assert "not a valvewatch store" in capsys.readouterr().err
    assert main(["serve", str(store), "--port", "70000"]) == 2
    assert "--port" in capsys.readouterr().err


def test_valve_page_shows_the_model_from_the_monitor_config(
    store, tmp_path, model_file, monitor_config
):
    from valvewatch.web import models_from_config

    cfg = tmp_path / "monitor.toml"
    cfg.write_text(monitor_config(str(model_file), "opc.tcp://127.0.0.1:4840"))
    models = models_from_config(cfg)
    assert models["V003"]["network"]["na"] == 2
    c = local_client(create_app(store, models=models))
    page = c.get("/valves/V003").text
    assert "<th>network.na</th><td>2</td>" in page and "<th>detector.threshold</th>" in page
    assert c.get("/api/valves/V003").json()["model"]["network"]["n_sigmoids"] == 2
    assert c.get("/api/valves/V001").json()["model"] is None
    assert "--config" in c.get("/valves/V001").text


def test_serve_without_the_web_extra_says_how_to_install_it(store, monkeypatch, capsys):
    monkeypatch.setitem(__import__("sys").modules, "starlette", None)  # import fails
    assert main(["serve", str(store)]) == 2
    err = capsys.readouterr().err
    assert "pip install 'valvewatch[web]'" in err and "Traceback" not in err


_QUERY_VALUE = st.one_of(
    st.text(max_size=30),
    st.from_regex(r"[0-9]{1,25}(\.[0-9]*)?[smhdw]?", fullmatch=True),
    st.from_regex(
        r"[+-]?[0-9]{4,6}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}(:[0-9]{2})?([+-][0-9]{2}:[0-9]{2}|Z)?",
        fullmatch=True,
    ),
)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(key=st.sampled_from(["since", "until", "points"]), value=_QUERY_VALUE,
       what=st.sampled_from(["windows", "trace"]))  # fmt: skip
@pytest.mark.slow
def test_no_query_value_makes_a_500(client, key, value, what):
    r = client.get(f"/api/valves/V003/{what}", params={key: value})
    assert r.status_code in (200, 400), (key, value, r.text)
    assert "error" in r.json() if r.status_code == 400 else "valve" in r.json()


_BODY = st.one_of(
    st.binary(max_size=64),
    st.text(max_size=64).map(str.encode),
    st.dictionaries(
        st.sampled_from(["for", "by", "x"]),
        st.one_of(st.none(), st.integers(), st.floats(), st.text(max_size=12), _QUERY_VALUE),
        max_size=3,
    ).map(lambda d: json.dumps(d).encode()),
)


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(body=_BODY, action=st.sampled_from(["shelve", "ack"]))
def test_no_action_body_makes_a_500(client, body, action):
    r = client.post(
        f"/api/alarms/V001/{action}", content=body, headers={"content-type": "application/json"}
    )
    assert r.status_code in (200, 400), (body, r.text)
