"""Named users and their roles: who may read and who may act.

The monitor's OPC UA server and the dashboard share one idea of a user: a name, a role
and a secret (a password or an access token) kept only as a salted hash. A *viewer*
may browse and read; an *operator* may also act on alarms (acknowledge, shelve,
unshelve), and every action is recorded with the operator's name.

Secrets are hashed with scrypt (:func:`hashlib.scrypt`, memory-hard, so a stolen
configuration does not give the passwords away cheaply)::

    scrypt$<log2 n>$<r>$<p>$<salt, base64>$<hash, base64>

:func:`hash_secret` writes that form, :func:`verify_secret` checks a secret against it
in constant time. A configuration names its users in tables of ``name``, ``role`` and
either ``password`` (the secret itself, for tests and loopback set-ups) or
``password_hash`` (the hashed form); :func:`users_from_tables` reads them and names the
table and key of any problem.

Examples
--------
>>> h = hash_secret("correct horse battery staple", log2_n=10)
>>> verify_secret("correct horse battery staple", h), verify_secret("wrong", h)
(True, False)
>>> users = users_from_tables(
...     [{"name": "ana", "role": "operator", "password_hash": h}], source="plant.toml [server]"
... )
>>> users.authenticate("ana", "correct horse battery staple").role
<Role.OPERATOR: 'operator'>
>>> users.authenticate("ana", "wrong") is None
True
"""

from __future__ import annotations

import base64
import enum
import hashlib
import hmac
import math
import os
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from ._errors import ParameterError

__all__ = [
    "MIN_SECRET_BITS",
    "MIN_SECRET_LENGTH",
    "Role",
    "User",
    "Users",
    "check_secret_strength",
    "hash_secret",
    "is_secret_hash",
    "users_from_tables",
    "verify_secret",
]

#: Shortest secret accepted where it guards a service reachable from other machines.
MIN_SECRET_LENGTH = 16
#: Least estimated entropy of such a secret, bits (:func:`secret_bits`): a run of one
#: character, a short alphabet repeated, ``abcd...`` or ``password1234`` fall below.
MIN_SECRET_BITS = 64.0
#: scrypt's cost of :func:`hash_secret` (n = 2**14, r = 8, p = 1: about 16 MiB and
#: some tens of milliseconds a check).
DEFAULT_LOG2_N = 14
_R, _P = 8, 1
_SALT_BYTES = 16
_KEY_BYTES = 32
_PREFIX = "scrypt"
#: Largest scrypt cost a stored hash may ask for (a hash is configuration: it must not
#: be able to make every check cost seconds or gigabytes).
_MAX_LOG2_N = 20


class Role(enum.Enum):
    """What a user may do: a viewer reads, an operator also acts on alarms."""

    VIEWER = "viewer"
    OPERATOR = "operator"

    @property
    def may_act(self) -> bool:
        """Whether the role may acknowledge, shelve and unshelve alarms."""
        return self is Role.OPERATOR


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def _scrypt(secret: str, salt: bytes, log2_n: int, r: int, p: int) -> bytes:
    return hashlib.scrypt(
        secret.encode("utf-8"),
        salt=salt,
        n=2**log2_n,
        r=r,
        p=p,
        maxmem=2 * 128 * r * 2**log2_n + 2**20,
        dklen=_KEY_BYTES,
    )


def hash_secret(secret: str, *, log2_n: int = DEFAULT_LOG2_N) -> str:
    """The salted scrypt hash of ``secret``, in the stored form of the module notes.

    A fresh random salt is drawn for each call, so two hashes of one secret differ.
    """
    if not isinstance(secret, str) or not secret:
        raise ParameterError("The 'secret' parameter must be a non-empty string.")
    if not (isinstance(log2_n, int) and 1 <= log2_n <= _MAX_LOG2_N):
        raise ParameterError(
            f"The 'log2_n' parameter must be an integer in 1..{_MAX_LOG2_N}. "
            f"Got {log2_n!r} instead.",
            params=("log2_n",),
        )
    salt = os.urandom(_SALT_BYTES)
    key = _scrypt(secret, salt, log2_n, _R, _P)
    return f"{_PREFIX}${log2_n}${_R}${_P}${_b64(salt)}${_b64(key)}"


def _parse_hash(stored: str) -> tuple[int, int, int, bytes, bytes]:
    """The parameters, salt and key of a stored hash; ValueError when it is not one."""
    parts = stored.split("$")
    if len(parts) != 6 or parts[0] != _PREFIX:
        raise ValueError("not a scrypt hash")
    log2_n, r, p = (int(x) for x in parts[1:4])
    if not (1 <= log2_n <= _MAX_LOG2_N and 1 <= r <= 32 and 1 <= p <= 16):
        raise ValueError("scrypt cost out of range")
    salt = base64.b64decode(parts[4], validate=True)
    key = base64.b64decode(parts[5], validate=True)
    if not salt or len(key) != _KEY_BYTES:
        raise ValueError("bad salt or key length")
    return log2_n, r, p, salt, key


def is_secret_hash(stored: object) -> bool:
    """Whether ``stored`` is a hash in the form :func:`hash_secret` writes."""
    if not isinstance(stored, str):
        return False
    try:
        _parse_hash(stored)
    except ValueError:
        return False
    return True


def verify_secret(secret: str, stored: str) -> bool:
    """Whether ``secret`` is the one ``stored`` was made from (constant-time compare).

    A malformed ``stored`` hash verifies nothing (False), never raises.
    """
    if not isinstance(secret, str) or not isinstance(stored, str):
        return False
    try:
        log2_n, r, p, salt, key = _parse_hash(stored)
    except ValueError:
        return False
    return hmac.compare_digest(_scrypt(secret, salt, log2_n, r, p), key)


#: Words guessers try first; a secret that contains one pays for it as for one symbol.
_COMMON_WORDS = (
    "password", "passwort", "passphrase", "secret", "admin", "administrator", "operator",
    "viewer", "valvewatch", "welcome", "letmein", "qwerty", "qwertz", "azerty", "changeme",
    "default", "monkey", "dragon", "master", "login", "plant", "valve", "token",
)  # fmt: skip
_CLASSES = (
    (str.islower, 26), (str.isupper, 26), (str.isdigit, 10), (lambda c: c.isascii(), 33),
)  # fmt: skip


def _alphabet(secret: str) -> int:
    """Size of the alphabet a guesser would try for ``secret``: the classes it uses."""
    size = 0
    rest = set(secret)
    for member, n in _CLASSES:
        found = {c for c in rest if member(c)}
        if found:
            size += n
            rest -= found
    return size + 100 * bool(rest)  # any non-ASCII letter: a large alphabet


def _pattern_bits(secret: str) -> float:
    """Bits of ``secret`` read as a guesser does: left to right, a common word, a run of
    consecutive characters (``abcd``, ``4321``) or a repeat of an earlier stretch (3 or
    more characters each) cost about as much as one character; any other character
    costs ``log2`` of the alphabet."""
    per_char = math.log2(max(_alphabet(secret), 2))
    low = secret.lower()
    n, i, bits = len(secret), 0, 0.0
    while i < n:
        word = max((w for w in _COMMON_WORDS if low.startswith(w, i)), key=len, default="")
        run = 1
        while (
            i + run < n
            and abs(ord(secret[i + run]) - ord(secret[i + run - 1])) == 1
            and (
                run < 2
                or ord(secret[i + run]) - ord(secret[i + run - 1])
                == ord(secret[i + 1]) - ord(secret[i])
            )
        ):
            run += 1
        rep = 0  # the longest match starting earlier (it may run into this stretch)
        for j in range(i):
            k = 0
            while i + k < n and secret[j + k] == secret[i + k]:
                k += 1
            rep = max(rep, k)
        step = max(len(word), run if run >= 3 else 0, rep)
        if step >= 3:
            bits += per_char + math.log2(step)
            i += step
        else:
            bits += per_char
            i += 1
    return bits


def secret_bits(secret: str) -> float:
    """Estimated entropy of ``secret``, bits: the least of its length times the Shannon
    entropy of its characters' frequencies (0 for a run of one character) and of its bits
    read as a guesser does (common words, runs such as ``abcd`` or ``1234``, and repeats
    cost about one character each).

    Examples
    --------
    >>> secret_bits("aaaaaaaaaaaaaaaa")
    0.0
    >>> [round(secret_bits(s)) for s in ("abcdefghijklmnopqrstuvwxyz", "passwordpassword1234")]
    [9, 24]
    """
    if not secret:
        return 0.0
    n = len(secret)
    h = -sum(c / n * math.log2(c / n) for c in Counter(secret).values())
    # the pattern reading of the first 128 characters (its search of repeats is cubic in
    # the length): a longer secret that has 64 bits there has them
    return max(0.0, min(n * h, _pattern_bits(secret[:128])))


def check_secret_strength(secret: str, name: str) -> None:
    """Raise :class:`ParameterError` naming ``name`` unless ``secret`` is at least
    :data:`MIN_SECRET_LENGTH` characters, not blank, and of at least
    :data:`MIN_SECRET_BITS` estimated bits (:func:`secret_bits`).

    Examples
    --------
    >>> check_secret_strength("aaaaaaaaaaaaaaaaaaaa", "--token")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    valvewatch._errors.ParameterError: --token is too easy to guess (20 characters but ...
    """
    hint = (
        f"use at least {MIN_SECRET_LENGTH} varied characters, for example from "
        '`python -c "import secrets; print(secrets.token_urlsafe(24))"`'
    )
    if not isinstance(secret, str) or not secret.strip():
        raise ParameterError(f"{name} is empty or blank; {hint}", params=(name,))
    if len(secret) < MIN_SECRET_LENGTH:
        raise ParameterError(
            f"{name} has {len(secret)} characters, fewer than {MIN_SECRET_LENGTH}; {hint}",
            params=(name,),
        )
    bits = secret_bits(secret)
    if bits < MIN_SECRET_BITS:
        raise ParameterError(
            f"{name} is too easy to guess ({len(secret)} characters but about "
            f"{bits:.0f} bits); {hint}",
            params=(name,),
        )


@dataclass(frozen=True)
class User:
    """One named user: ``name``, ``role`` and the hash of the user's secret."""

    name: str
    role: Role
    secret_hash: str

    def __repr__(self) -> str:  # the hash stays out of logs
        return f"User(name={self.name!r}, role={self.role.value!r})"

    def verify(self, secret: str) -> bool:
        """Whether ``secret`` is this user's."""
        return verify_secret(secret, self.secret_hash)


class Users:
    """The users of one service, by name.

    Successful checks are remembered for the life of the object under a keyed digest of
    the secret (never the secret itself), so a service that checks a token on every
    request pays scrypt's cost once per user.
    """

    def __init__(self, users: Iterable[User] = ()) -> None:
        self._by_name: dict[str, User] = {}
        for u in users:
            if u.name in self._by_name:
                raise ParameterError(f"user {u.name!r} is named twice")
            self._by_name[u.name] = u
        self._key = os.urandom(32)
        self._known: dict[bytes, str] = {}

    def __len__(self) -> int:
        return len(self._by_name)

    def __iter__(self) -> Iterator[User]:
        return iter(self._by_name.values())

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def get(self, name: str) -> User | None:
        """The user named ``name``, or None."""
        return self._by_name.get(name)

    def _digest(self, name: str, secret: str) -> bytes:
        return hmac.new(self._key, f"{name}\0{secret}".encode(), hashlib.sha256).digest()

    def authenticate(self, name: str, secret: str) -> User | None:
        """The user ``name`` if ``secret`` is theirs, else None."""
        user = self._by_name.get(name)
        if user is None or not isinstance(secret, str):
            return None
        d = self._digest(name, secret)
        if self._known.get(d) == name or user.verify(secret):
            self._known[d] = name
            return user
        return None

    def by_secret(self, secret: str) -> User | None:
        """The user whose secret (an access token) is ``secret``, else None."""
        for user in self._by_name.values():
            if self.authenticate(user.name, secret) is not None:
                return user
        return None


def _user_from_table(table: Any, where: str) -> tuple[User, bool]:
    """One user from its table, and whether its secret was given in plain text."""
    if not isinstance(table, Mapping):
        raise ParameterError(f"{where}: must be a table of name, role and password")
    unknown = sorted(set(table) - {"name", "role", "password", "password_hash"})
    if unknown:
        raise ParameterError(f"{where}: unknown key {unknown[0]!r}")
    name = table.get("name")
    if not isinstance(name, str) or not name.strip() or len(name) > 64 or "\0" in name:
        raise ParameterError(f"{where}.name: must be a name of 1..64 characters, got {name!r}")
    role_value = table.get("role")
    try:
        role = Role(role_value)
    except ValueError:
        raise ParameterError(
            f"{where}.role: must be 'operator' or 'viewer', got {role_value!r}"
        ) from None
    password, hashed = table.get("password"), table.get("password_hash")
    if (password is None) == (hashed is None):
        raise ParameterError(f"{where}: give exactly one of password and password_hash")
    if hashed is not None:
        if not is_secret_hash(hashed):
            raise ParameterError(
                f"{where}.password_hash: not a hash written by `valvewatch user hash`"
            )
        return User(name, role, hashed), False
    if not isinstance(password, str) or not password:
        raise ParameterError(f"{where}.password: must be a non-empty string")
    return User(name, role, hash_secret(password)), True


def users_from_tables(tables: Iterable[Any], *, source: str, key: str = "user") -> Users:
    """The users of a configuration's ``[[...user]]`` tables.

    Parameters
    ----------
    tables : iterable of mappings
        Each with ``name``, ``role`` (``'operator'`` or ``'viewer'``) and either
        ``password`` or ``password_hash``.
    source : str
        Names the file and table in errors (``'plant.toml [server]'``).
    key : str
        The tables' key, for errors (``user``: ``[server] user[1].role``).

    Raises
    ------
    ParameterError
        Naming the source, the table's index and the key of the first problem.
    """
    users = []
    for i, table in enumerate(tables):
        user, _ = _user_from_table(table, f"{source} {key}[{i}]")
        users.append(user)
    try:
        return Users(users)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
