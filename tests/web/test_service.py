"""The dashboard as a service on a plant network, against a real ``valvewatch serve``.

Each case was first seen to fail against the dashboard as it was (issue: DNS rebinding,
a 1.2 GB body, 500s for out-of-range parameters, weak tokens, unbounded shelves, held
connections): here each is a request to a ``valvewatch serve`` child process on
127.0.0.1, at the port it chose itself, and the store or the server is looked at after.
"""

from __future__ import annotations

import base64
import datetime as dt
import json
import socket
import ssl
import time

import httpx
import pytest

pytest.importorskip("uvicorn", reason="the web extra is not installed")

from valvewatch._users import hash_secret
from valvewatch.cli import main
from valvewatch.live import Store

from .conftest import END
from .sample_store import build_sample_store
from .servers import ServeProcess, rss_peak_kib

#: An operator's access token and a viewer's password (strong enough beyond loopback).
OPERATOR_TOKEN = "t0k-Qv8ZmR2xW7pLs4Nc9aJ"
VIEWER_PASSWORD = "pass-Hy6Tb3Kq8Wm2Zr5X"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return build_sample_store(
        tmp_path_factory.mktemp("svc") / "store", valves=12, windows=60, end=END, rng=0
    )


@pytest.fixture(scope="module")
def server(store):
    """Loopback, no users, a 2 s limit for a request's head and an action's body."""
    s = ServeProcess(store, "--timeout", "2", "--allowed-host", "hmi.plant.example")
    yield s
    s.stop()
    assert "Traceback" not in s.output(), s.output()


def _state(store, valve="V003") -> str:
    with Store(store) as s:
        return s.state(valve).alarm.state.value


# --- allowed hosts (DNS rebinding) ------------------------------------------------------


def test_a_rebound_host_is_refused_before_anything_else(server, store):
    evil = {"host": "evil.example", "origin": "http://evil.example"}
    r = httpx.post(server.url + "/api/alarms/V003/shelve", json={"for": "7d"}, headers=evil)
    assert r.status_code == 400 and "evil.example" in r.json()["error"]
    assert "--allowed-host" in r.json()["error"]
    assert _state(store) == "unacknowledged"  # not shelved
    r = httpx.get(server.url + "/api/valves", headers={"host": "evil.example"})
    assert r.status_code == 400 and "valves" not in r.json()
    r = httpx.get(server.url + "/", headers={"host": "evil.example:8050"})
    assert r.status_code == 400
    # the loopback names, and a name the operator allowed, are answered
    for host in ("localhost", f"127.0.0.1:{server.port}", f"[::1]:{server.port}"):
        assert httpx.get(server.url + "/api/valves", headers={"host": host}).status_code == 200
    r = httpx.get(server.url + "/api/valves", headers={"host": "HMI.plant.example"})
    assert r.status_code == 200 and len(r.json()["valves"]) == 12


def test_a_request_without_a_host_is_refused(server):
    with socket.create_connection(("127.0.0.1", server.port), timeout=5) as s:
        s.sendall(b"GET /api/valves HTTP/1.0\r\n\r\n")
        head = s.recv(200)
    assert head.startswith(b"HTTP/1.1 400")


# --- the body limit ---------------------------------------------------------------------


def _gigabytes(n_mib: int):
    chunk = b" " * 2**20
    for _ in range(n_mib):
        yield chunk


@pytest.mark.parametrize("declared", [False, True], ids=["chunked", "content-length"])
@pytest.mark.slow
def test_a_huge_body_is_refused_while_it_arrives(server, store, declared):
    before = rss_peak_kib(server.pid)
    headers = {"content-type": "application/json"}
    if declared:
        headers["content-length"] = str(1200 * 2**20)
    try:
        r = httpx.post(
            server.url + "/api/alarms/V003/ack",
            content=_gigabytes(1200),
            headers=headers,
            timeout=60,
        )
    except httpx.HTTPError:  # the server may close before the client has sent it all
        r = None
    if r is not None:
        assert r.status_code == 413 and "4096 bytes" in r.json()["error"]
    grown_mib = (rss_peak_kib(server.pid) - before) / 1024
    assert grown_mib < 50, f"the server's peak memory grew by {grown_mib:.0f} MiB"
    assert _state(store) == "unacknowledged"
    assert httpx.get(server.url + "/api/alarms").status_code == 200  # still serving


# --- every parameter out of range is a 4xx with a message -------------------------------


@pytest.mark.parametrize(
    ("query", "words"),
    [
        ("since=99999999999999", "'since'"),
        ("since=" + "9" * 20 + "s", "'since'"),
        ("since=0001-01-01T00:00:00%2B14:00", "years 1..9999"),
        ("until=9999-12-31T23:59:59-14:00", "'until'"),
        ("since=nan", "'since'"),
        ("since=1e400", "'since'"),
        ("since=-5s", "'since'"),
        ("points=" + "9" * 20, "points"),
        ("points=" + "9" * 5000, "points"),
        ("since=" + "x" * 3000, "'since'"),
    ],
)
def test_parameters_out_of_range_are_400_with_a_message(server, query, words):
    for what in ("windows", "trace"):
        r = httpx.get(f"{server.url}/api/valves/V003/{what}?{query}")
        assert r.status_code == 400, (what, r.text)
        assert words in r.json()["error"] and len(r.json()["error"]) < 400


def test_the_span_defaults_stay_inside_the_calendar(server):
    # a span ending in year 1 has its default start no earlier than year 1
    r = httpx.get(server.url + "/api/valves/V003/trace?until=0001-01-01T00:30:00Z")
    assert r.status_code == 200 and r.json()["since"].startswith("0001-01-01T00:00:00")
    r = httpx.get(server.url + "/api/valves/V003/windows?until=0001-01-01T12:00:00Z")
    assert r.status_code == 400 and "before until" in r.json()["error"]


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ("[" * 2000 + "]" * 2000, "nested deeper"),
        ('{"for": ' + "[" * 1500 + "]" * 1500 + "}", "nested deeper"),
        ('{"for": "1h", "for": "7d"}', "'for' twice"),
        ('{"for": "1e308"}', "at most 7 d"),
        ('{"for": "8d"}', "at most 7 d"),
        ('{"for": "168h1s"}', "at most 7 d"),
        ('{"for": "nan"}', "positive duration"),
        ('{"for": 3600}', "shelve needs 'for'"),
        ('{"for": "1h", "by": "mallory"}', "unknown field 'by'"),
        ("\xff\xfe", "UTF-8"),
    ],
)
def test_bad_shelve_bodies_are_400_and_change_nothing(server, store, body, words):
    r = httpx.post(
        server.url + "/api/alarms/V003/shelve",
        content=body.encode("latin-1") if body.startswith("\xff") else body.encode(),
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 400 and words in r.json()["error"], r.text
    assert _state(store) == "unacknowledged"


@pytest.mark.slow
def test_a_shelve_of_exactly_the_longest_is_taken(tmp_path):
    store = build_sample_store(tmp_path / "store", valves=5, windows=10, end=END, rng=1)
    srv = ServeProcess(store)
    try:
        r = httpx.post(srv.url + "/api/alarms/V003/shelve", json={"for": "7d"})
        assert r.status_code == 200 and r.json()["state"] == "shelved"
    finally:
        srv.stop()
    with Store(store) as s:
        j = s.journal("V003")[-1]
    assert (j.to_state, j.by, j.cause) == ("shelved", "web", "shelved for 168 h")


# --- slow and idle connections ----------------------------------------------------------


@pytest.mark.slow
def test_connections_trickling_their_headers_are_closed(server):
    """200 connections that send a header byte every half second are closed after the
    2 s head limit, and the dashboard answers meanwhile."""
    socks = []
    for _ in range(200):
        s = socket.create_connection(("127.0.0.1", server.port), timeout=5)
        s.setblocking(False)
        s.sendall(b"GET /api/valves HTTP/1.1\r\nHost: localhost\r\n")
        socks.append(s)
    idle = socket.create_connection(("127.0.0.1", server.port), timeout=5)  # sends nothing
    idle.setblocking(False)
    t0 = time.monotonic()
    closed: dict[int, float] = {}
    answered = None
    try:
        while len(closed) < len(socks) and time.monotonic() - t0 < 40:
            for i, s in enumerate(socks):
                if i in closed:
                    continue
                try:
                    if s.recv(64) == b"":
                        closed[i] = time.monotonic() - t0
                        continue
                except BlockingIOError:
                    pass
                except OSError:
                    closed[i] = time.monotonic() - t0
                    continue
                try:
                    s.send(b"X")
                except OSError:
                    closed[i] = time.monotonic() - t0
            if answered is None:
                answered = httpx.get(server.url + "/api/alarms", timeout=10).status_code
            time.sleep(0.5)
        try:
            idle_closed = idle.recv(64) == b""
        except BlockingIOError:
            idle_closed = False
    finally:
        for s in [*socks, idle]:
            s.close()
    assert answered == 200
    assert len(closed) == 200, f"{200 - len(closed)} connections still held after 40 s"
    assert max(closed.values()) < 10, f"the last was closed after {max(closed.values()):.1f} s"
    assert idle_closed


@pytest.mark.slow
def test_a_body_that_trickles_is_cut_off(server, store):
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as s:
        s.sendall(
            b"POST /api/alarms/V003/ack HTTP/1.1\r\nHost: localhost\r\n"
            b"Content-Type: application/json\r\nContent-Length: 100\r\n\r\n{"
        )
        t0 = time.monotonic()
        head = s.recv(200)
        took = time.monotonic() - t0
    assert head.startswith(b"HTTP/1.1 408") and took < 8
    assert _state(store) == "unacknowledged"


# --- tokens, users and roles ------------------------------------------------------------


@pytest.mark.parametrize(
    ("token", "words"),
    [("aaaaaaaa", "fewer than 16"), (" " * 24, "blank"), ("abababababababababab", "guess")],
)
def test_weak_tokens_are_refused_beyond_loopback(store, capsys, token, words):
    assert main(["serve", str(store), "--host", "0.0.0.0", "--token", token]) == 2
    err = capsys.readouterr().err.strip()
    assert "--token" in err and words in err and "\n" not in err and "Traceback" not in err


def _users_file(path, *, viewer_password=VIEWER_PASSWORD):
    path.write_text(
        "[[user]]\n"
        'name = "ana"\nrole = "operator"\n'
        f'password_hash = "{hash_secret(OPERATOR_TOKEN, log2_n=10)}"\n'
        "[[user]]\n"
        'name = "vic"\nrole = "viewer"\n'
        f'password = "{viewer_password}"\n'
    )
    return path


def test_a_weak_password_in_the_users_file_is_refused_beyond_loopback(store, tmp_path, capsys):
    users = _users_file(tmp_path / "users.toml", viewer_password="hello")
    assert main(["serve", str(store), "--host", "0.0.0.0", "--users", str(users)]) == 2
    err = capsys.readouterr().err
    assert "user[1].password has 5 characters" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("", "no [[user]] table"),
        ("[[user]]\nname = 'x'\nrole = 'boss'\npassword = 'p'\n", "role"),
        ("[[user]]\nname = 'x'\nrole = 'viewer'\n", "exactly one of password"),
        ("colour = 1\n", "unknown key 'colour'"),
        ("a = " + "[" * 5000 + "]" * 5000 + "\n", "users.toml"),
        ("[[user\n", "not TOML"),
    ],
)
def test_a_bad_users_file_is_one_line(store, tmp_path, capsys, text, words):
    f = tmp_path / "users.toml"
    f.write_text(text)
    assert main(["serve", str(store), "--users", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err and "Traceback" not in err


def _basic(name: str, secret: str) -> dict[str, str]:
    return {"authorization": "Basic " + base64.b64encode(f"{name}:{secret}".encode()).decode()}


def _self_signed(tmp_path):
    """A certificate for 127.0.0.1 and localhost and its key, PEM files."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    key = ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "valvewatch test")])
    now = dt.datetime.now(dt.UTC)
    import ipaddress

    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))
        .not_valid_after(now + dt.timedelta(days=1))
        .add_extension(
            x509.SubjectAlternativeName(
                [x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]
            ),
            critical=False,
        )
        .sign(key, hashes.SHA256())
    )
    cert_pem, key_pem = tmp_path / "cert.pem", tmp_path / "key.pem"
    cert_pem.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    key_pem.write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.PKCS8,
            serialization.NoEncryption(),
        )
    )
    return cert_pem, key_pem


@pytest.mark.slow
def test_viewers_read_operators_act_over_tls(tmp_path):
    """A users file and TLS: nobody reads without signing in, a viewer reads and may not
    act, an operator's action is journaled with the operator's name."""
    store = build_sample_store(tmp_path / "store", valves=5, windows=10, end=END, rng=2)
    users = _users_file(tmp_path / "users.toml")
    cert, key = _self_signed(tmp_path)
    srv = ServeProcess(store, "--users", str(users), "--tls-cert", str(cert), "--tls-key", str(key))
    tls = ssl.create_default_context(cafile=str(cert))
    try:
        assert srv.url.startswith("https://127.0.0.1:")
        c = httpx.Client(base_url=srv.url, verify=tls, timeout=20)
        r = c.get("/api/valves")
        assert r.status_code == 401 and r.headers["www-authenticate"].startswith("Basic")
        assert c.get("/", headers=_basic("vic", "wrong-password")).status_code == 401
        assert c.get("/api/valves", headers=_basic("vic", VIEWER_PASSWORD)).status_code == 200
        page = c.get("/valves/V003", headers=_basic("vic", VIEWER_PASSWORD)).text
        assert 'data-user="vic"' in page and 'data-role="viewer"' in page
        assert 'data-action="ack"' not in page  # no buttons for a viewer
        r = c.post("/api/alarms/V003/ack", json={}, headers=_basic("vic", VIEWER_PASSWORD))
        assert r.status_code == 403 and "only operators" in r.json()["error"]
        assert _state(store) == "unacknowledged"
        bearer = {"authorization": f"Bearer {OPERATOR_TOKEN}"}
        r = c.post("/api/alarms/V003/ack", json={}, headers=bearer)
        assert r.status_code == 200 and r.json()["state"] == "acknowledged"
        # the same operator by name and token, as a browser sends it
        r = c.post(
            "/api/alarms/V003/shelve", json={"for": "1h"}, headers=_basic("ana", OPERATOR_TOKEN)
        )
        assert r.status_code == 200 and r.json()["state"] == "shelved"
        assert c.get("/static/common.js").status_code == 200  # the scripts need no user
        # plain HTTP to the TLS port gets no dashboard
        with pytest.raises(httpx.HTTPError):
            httpx.get(srv.url.replace("https:", "http:") + "/api/valves", timeout=5)
    finally:
        srv.stop()
    with Store(store) as s:
        rows = s.journal("V003")[-2:]
    assert [(j.event, j.by) for j in rows] == [("acknowledge", "ana"), ("shelve", "ana")]


def test_half_a_tls_setup_is_refused(store, tmp_path, capsys):
    cert, key = _self_signed(tmp_path)
    assert main(["serve", str(store), "--tls-cert", str(cert)]) == 2
    assert "--tls-cert needs --tls-key" in capsys.readouterr().err
    assert main(["serve", str(store), "--tls-cert", str(key), "--tls-key", str(cert)]) == 2
    assert "do not make a certificate" in capsys.readouterr().err


@pytest.mark.slow
def test_the_single_token_is_one_operator(tmp_path):
    store = build_sample_store(tmp_path / "store", valves=5, windows=10, end=END, rng=3)
    srv = ServeProcess(store, env={"VALVEWATCH_WEB_TOKEN": OPERATOR_TOKEN})
    try:
        assert httpx.get(srv.url + "/api/valves").status_code == 200  # reading stays open
        assert httpx.post(srv.url + "/api/alarms/V003/ack", json={}).status_code == 401
        r = httpx.post(
            srv.url + "/api/alarms/V003/ack",
            json={},
            headers={"authorization": f"Bearer {OPERATOR_TOKEN}"},
        )
        assert r.status_code == 200
    finally:
        srv.stop()
    with Store(store) as s:
        assert s.journal("V003")[-1].by == "operator"


def test_the_server_says_where_it_listens(server):
    r = httpx.get(server.url + "/api/valves")
    assert r.status_code == 200 and json.loads(r.text)["valves"]
