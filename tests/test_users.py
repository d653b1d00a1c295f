"""Named users: hashing, verification, strength, configuration tables, ``valvewatch user``."""

from __future__ import annotations

import io
import random
import string
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from valvewatch._errors import ParameterError
from valvewatch._users import (
    MIN_SECRET_BITS,
    Role,
    User,
    Users,
    check_secret_strength,
    hash_secret,
    is_secret_hash,
    secret_bits,
    users_from_tables,
    verify_secret,
)
from valvewatch.cli import main

FAST = 4  # scrypt cost of the tests' hashes (2**4): the same code, a thousandth of the time


@settings(max_examples=25, deadline=None)
@given(st.text(min_size=1, max_size=40), st.text(min_size=1, max_size=40))
def test_a_hash_verifies_its_secret_and_no_other(secret: str, other: str) -> None:
    h = hash_secret(secret, log2_n=FAST)
    assert is_secret_hash(h)
    assert verify_secret(secret, h)
    assert verify_secret(other, h) == (other == secret)


def test_two_hashes_of_one_secret_differ_by_their_salt() -> None:
    a, b = hash_secret("s3cret", log2_n=FAST), hash_secret("s3cret", log2_n=FAST)
    assert a != b and verify_secret("s3cret", a) and verify_secret("s3cret", b)


@pytest.mark.parametrize(
    "stored",
    [
        "",
        "plain",
        "scrypt$14$8$1$AAAA",
        "scrypt$99$8$1$AAAAAAAAAAAAAAAAAAAAAA==$" + "A" * 44,  # a cost beyond the cap
        "scrypt$4$8$1$not base64!$" + "A" * 44,
        "scrypt$4$8$1$AAAAAAAAAAAAAAAAAAAAAA==$AAAA",  # key too short
        "md5$4$8$1$AAAA$AAAA",
    ],
)
def test_a_malformed_hash_verifies_nothing_and_never_raises(stored: str) -> None:
    assert not is_secret_hash(stored)
    assert verify_secret("anything", stored) is False


def test_a_hash_keeps_its_cost_so_old_hashes_verify_after_the_default_changes() -> None:
    h = hash_secret("pw", log2_n=5)
    assert h.split("$")[1] == "5" and verify_secret("pw", h)


def test_secret_bits_is_length_times_shannon_entropy_without_patterns() -> None:
    assert secret_bits("") == 0.0
    assert secret_bits("a" * 50) == 0.0
    assert secret_bits("ab" * 8) == pytest.approx(16.0)
    assert secret_bits("qwhzkmpxbvtrnlgd") == pytest.approx(64.0)  # 16 letters, no pattern


@pytest.mark.parametrize(
    "weak",
    ["abcdefghijklmnopqrstuvwxyz", "0123456789012345678901", "passwordpassword1234",
     "zyxwvutsrqponmlkjihg", "Valvewatch2024Valvewatch2024", "qwerty123456qwerty123456"],
)  # fmt: skip
def test_runs_words_and_repeats_count_as_little(weak: str) -> None:
    assert secret_bits(weak) < MIN_SECRET_BITS
    with pytest.raises(ParameterError, match="too easy to guess"):
        check_secret_strength(weak, "--token")


def test_random_tokens_and_passphrases_pass() -> None:
    rng = random.Random(0)
    alphabet = string.ascii_letters + string.digits + "-_"
    for _ in range(200):
        token = "".join(rng.choice(alphabet) for _ in range(24))
        check_secret_strength(token, "--token")
    check_secret_strength("an operator's own passphrase", "password")
    check_secret_strength("correct horse battery staple", "password")


def test_a_long_secret_is_judged_quickly() -> None:
    assert secret_bits("x" + "ab" * 50_000) < MIN_SECRET_BITS  # the prefix is read only


@pytest.mark.parametrize(
    ("secret", "words"),
    [
        ("", "empty or blank"),
        (" " * 20, "empty or blank"),
        ("aaaaaaaa", "fewer than 16"),
        ("a" * 30, "too easy to guess"),
        ("abababababababababab", "too easy to guess"),
    ],
)
def test_weak_secrets_are_refused_with_the_name(secret: str, words: str) -> None:
    with pytest.raises(ParameterError, match=words) as exc:
        check_secret_strength(secret, "--token")
    assert str(exc.value).startswith("--token ")


def test_a_random_token_is_strong() -> None:
    import secrets

    for _ in range(20):
        check_secret_strength(secrets.token_urlsafe(24), "--token")


def test_users_authenticate_by_name_and_by_token() -> None:
    ana = User("ana", Role.OPERATOR, hash_secret("ana-secret", log2_n=FAST))
    bob = User("bob", Role.VIEWER, hash_secret("bob-secret", log2_n=FAST))
    users = Users([ana, bob])
    assert len(users) == 2 and "ana" in users and users.get("carl") is None
    assert users.authenticate("ana", "ana-secret") is ana
    assert users.authenticate("ana", "ana-secret") is ana  # the remembered check
    assert users.authenticate("ana", "bob-secret") is None
    assert users.authenticate("carl", "ana-secret") is None
    assert users.by_secret("bob-secret") is bob
    assert users.by_secret("nobody's") is None
    assert Role.OPERATOR.may_act and not Role.VIEWER.may_act
    assert "scrypt" not in repr(ana)


def test_a_name_given_twice_is_refused() -> None:
    h = hash_secret("x", log2_n=FAST)
    with pytest.raises(ParameterError, match="named twice"):
        Users([User("ana", Role.VIEWER, h), User("ana", Role.OPERATOR, h)])


def test_users_from_tables_reads_passwords_and_hashes() -> None:
    h = hash_secret("viewer-secret", log2_n=FAST)
    users = users_from_tables(
        [
            {"name": "ana", "role": "operator", "password": "operator-secret"},
            {"name": "bob", "role": "viewer", "password_hash": h},
        ],
        source="plant.toml [server]",
    )
    assert users.authenticate("ana", "operator-secret").role is Role.OPERATOR
    assert users.authenticate("bob", "viewer-secret").role is Role.VIEWER


@pytest.mark.parametrize(
    ("table", "where"),
    [
        ("ana", r"user\[0\]: must be a table"),
        ({"name": "ana", "role": "admin", "password": "x"}, r"user\[0\]\.role: must be"),
        ({"name": "", "role": "viewer", "password": "x"}, r"user\[0\]\.name"),
        ({"name": "a\0b", "role": "viewer", "password": "x"}, r"user\[0\]\.name"),
        ({"name": "ana", "role": "viewer"}, r"user\[0\]: give exactly one of password and"),
        (
            {"name": "ana", "role": "viewer", "password": "x", "password_hash": "y"},
            r"user\[0\]: give exactly one of",
        ),
        (
            {"name": "ana", "role": "viewer", "password_hash": "nope"},
            r"user\[0\]\.password_hash: not a hash",
        ),
        ({"name": "ana", "role": "viewer", "pasword": "x"}, r"user\[0\]: unknown key 'pasword'"),
    ],
)
def test_a_bad_user_table_names_the_source_index_and_key(table: object, where: str) -> None:
    with pytest.raises(ParameterError, match=r"^plant\.toml \[server\] " + where):
        users_from_tables([table], source="plant.toml [server]")


def test_a_duplicate_user_in_tables_names_the_source() -> None:
    t = {"name": "ana", "role": "viewer", "password": "x"}
    with pytest.raises(ParameterError, match=r"^plant\.toml \[server\]: user 'ana' is named twice"):
        users_from_tables([t, t], source="plant.toml [server]")


def test_user_token_prints_a_strong_token_and_its_hash(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["user", "token"]) == 0
    token, hashed = capsys.readouterr().out.splitlines()
    check_secret_strength(token, "token")
    assert verify_secret(token, hashed)


def test_user_hash_reads_the_secret_from_stdin(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "stdin", io.StringIO("Tr0ub4dor&3-horse-staple\n"))
    assert main(["user", "hash"]) == 0
    (hashed,) = capsys.readouterr().out.splitlines()
    assert verify_secret("Tr0ub4dor&3-horse-staple", hashed)


def test_user_hash_refuses_a_weak_secret_in_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "stdin", io.StringIO("short\n"))
    assert main(["user", "hash"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fewer than 16" in err[0]
