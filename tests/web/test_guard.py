"""The dashboard's guards on their own: host names, the body's JSON rules, credentials."""

from __future__ import annotations

import base64
import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

pytest.importorskip("starlette", reason="the web extra is not installed")
from starlette.exceptions import HTTPException

from valvewatch._errors import ParameterError
from valvewatch._users import Role, User, Users, hash_secret
from valvewatch.web._guard import (
    Access,
    _depth,
    allowed_hosts,
    check_host_name,
    host_of,
    json_object,
)

_text = st.text(alphabet=st.sampled_from('ab[]{}"\\:, \u00e9'), max_size=6)
_json = st.recursive(
    st.none() | st.booleans() | st.integers() | _text,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(_text, inner, max_size=3),
    max_leaves=12,
)


def _nesting(x) -> int:
    if isinstance(x, list):
        return 1 + max((_nesting(v) for v in x), default=0)
    if isinstance(x, dict):
        return 1 + max((_nesting(v) for v in x.values()), default=0)
    return 0


@given(_json, st.booleans())
def test_the_depth_scanner_counts_nesting_and_skips_strings(x, ascii_only):
    assert _depth(json.dumps(x, ensure_ascii=ascii_only)) == _nesting(x)


@given(st.dictionaries(_text, st.none() | st.integers() | _text, max_size=4))
def test_a_flat_object_reads_back_as_itself(d):
    assert json_object(json.dumps(d).encode()) == d


@pytest.mark.parametrize(
    ("raw", "words"),
    [
        (b'{"a": {"b": {"c": 1}}}', "nested deeper"),
        (b'{"a": 1, "a": 2}', "'a' twice"),
        (b"[1, 2]", "JSON object"),
        (b"{", "not valid JSON"),
        (b"\xff", "UTF-8"),
    ],
)
def test_bodies_the_actions_refuse(raw, words):
    with pytest.raises(ParameterError, match=words):
        json_object(raw)
    assert json_object(b"  ") == {}


@pytest.mark.parametrize(
    ("header", "host"),
    [
        ("localhost:8050", "localhost"),
        ("LOCALHOST.", "localhost"),
        ("[::1]:8050", "::1"),
        ("127.0.0.1", "127.0.0.1"),
        ("evil.example:80", "evil.example"),
        ("::1", "::1"),
    ],
)
def test_the_host_of_a_host_header(header, host):
    assert host_of(header) == host


def test_allowed_hosts_are_the_loopback_names_the_bound_address_and_the_given_ones():
    assert allowed_hosts("127.0.0.1") == {"localhost", "127.0.0.1", "::1"}
    assert "0.0.0.0" not in allowed_hosts("0.0.0.0") and "::" not in allowed_hosts("::")
    assert "192.0.2.7" in allowed_hosts("192.0.2.7")
    assert "hmi.plant.example" in allowed_hosts("0.0.0.0", ["HMI.Plant.Example."])
    for bad in ("http://x", "x:80", "a..b", "-x.example", "", "x" * 300):
        with pytest.raises(ParameterError, match="allowed_host"):
            check_host_name(bad)


def test_credentials_name_a_user_or_are_refused():
    ana = User("ana", Role.OPERATOR, hash_secret("s3cret-Token-abcdefgh", log2_n=4))
    access = Access(Users([ana]), read_needs_user=True)
    assert access.identify(None) is None and access.identify("") is None
    assert access.identify("Bearer s3cret-Token-abcdefgh") is ana
    basic = base64.b64encode(b"ana:s3cret-Token-abcdefgh").decode()
    assert access.identify(f"Basic {basic}") is ana
    for bad in (
        "Bearer nope",
        "Bearer ",
        "Basic !!!",
        "Basic " + base64.b64encode(b"ana-without-colon").decode(),
        "Basic " + base64.b64encode(b"bob:s3cret-Token-abcdefgh").decode(),
        "Digest x",
    ):
        with pytest.raises(HTTPException) as e:
            access.identify(bad)
        assert e.value.status_code == 401


def test_a_header_that_named_a_user_is_known_without_hashing_again(monkeypatch):
    ana = User("ana", Role.OPERATOR, hash_secret("s3cret-Token-abcdefgh", log2_n=4))
    access = Access(Users([ana]))
    header = "Bearer s3cret-Token-abcdefgh"
    assert access.known(header) is None and access.known(None) is None
    assert access.identify(header) is ana
    with pytest.raises(HTTPException):
        access.identify("Bearer wrong")
    assert access.known("Bearer wrong") is None  # a refused header is not remembered
    monkeypatch.setattr(User, "verify", lambda self, secret: pytest.fail("hashed again"))
    assert access.known(header) is ana
    assert access.known("Bearer s3cret-Token-abcdefgX") is None  # another header
