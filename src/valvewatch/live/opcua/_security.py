"""OPC UA security both ways, with asyncua's own cryptography (needs asyncua).

**The monitor's client** (:func:`secure_client`): with ``[source] security =
"POLICY,MODE"`` it asks the plant's server for its endpoints, takes the one of that
policy and mode, and compares the certificate it presents with the trusted ones
(``server_certificate``): an unknown certificate is refused with one line naming it
(subject and SHA-256 thumbprint), after it is saved under ``rejected/`` beside the
monitor's own certificate, so that trusting it is naming that file. Then the secure
channel is asyncua's (``Client.set_security``: the monitor's application instance
certificate and key, the trusted server certificate), and the session's identity a
user name and password, an X.509 user certificate, or anonymous.

**The monitor's server and sim-plant** (:func:`secure_server`): the policies offered,
the server's certificate and key, the client certificates trusted (asyncua's
:class:`CertificateValidator` for validity and use, then the trust list), and the users.
Sessions are activated by :class:`UserManager` (a configured user with the right
password, or an anonymous session where that is allowed; asyncua's administrator role
is never given); :class:`Ruleset` lets every session browse, read and subscribe, and
only an operator call methods. asyncua accepts a session over an unsecured channel
even when it offers no such endpoint (a discovery channel, opened by hand), where no
ruleset is consulted; so a method acts only for the caller the ruleset vouched for in
the same request (:func:`operator_calling`), never otherwise.
"""

from __future__ import annotations

import contextvars
import hashlib
import hmac
import logging
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from asyncua import Client, Server, ua
from asyncua.common.utils import ServiceError
from asyncua.crypto import security_policies
from asyncua.crypto.permission_rules import PermissionRuleset, User, UserRole
from asyncua.crypto.validator import CertificateValidator, CertificateValidatorOptions
from asyncua.server.user_managers import UserManager as _AsyncuaUserManager
from cryptography import x509
from cryptography.hazmat.primitives.serialization import Encoding

from ..._atomic import atomic_path
from ..._errors import ValvewatchError
from ..._users import Users

__all__ = [
    "POLICY_CLASSES",
    "Ruleset",
    "UserManager",
    "load_certificate",
    "operator_calling",
    "policy_types",
    "secure_client",
    "secure_server",
    "thumbprint",
]

logger = logging.getLogger(__name__)

#: The policies of ``"POLICY,MODE"``: asyncua's classes.
POLICY_CLASSES: dict[str, type[security_policies.SecurityPolicy]] = {
    "Basic256Sha256": security_policies.SecurityPolicyBasic256Sha256,
    "Aes128_Sha256_RsaOaep": security_policies.SecurityPolicyAes128Sha256RsaOaep,
}
_TYPES = {
    ("Basic256Sha256", "Sign"): ua.SecurityPolicyType.Basic256Sha256_Sign,
    ("Basic256Sha256", "SignAndEncrypt"): ua.SecurityPolicyType.Basic256Sha256_SignAndEncrypt,
    ("Aes128_Sha256_RsaOaep", "Sign"): ua.SecurityPolicyType.Aes128Sha256RsaOaep_Sign,
    ("Aes128_Sha256_RsaOaep", "SignAndEncrypt"): (
        ua.SecurityPolicyType.Aes128Sha256RsaOaep_SignAndEncrypt
    ),
}

#: Who the ruleset vouched for in the request being served (None: nobody).
_caller: contextvars.ContextVar[str | None] = contextvars.ContextVar("caller", default=None)


def policy_types(security: Sequence[str]) -> list[ua.SecurityPolicyType]:
    """asyncua's policy types of ``"POLICY,MODE"`` texts (``"None"``: no security)."""
    out = []
    for s in security:
        if s == "None":
            out.append(ua.SecurityPolicyType.NoSecurity)
        else:
            policy, mode = s.split(",")
            out.append(_TYPES[policy, mode])
    return out


def load_certificate(path: str | os.PathLike[str]) -> x509.Certificate:
    """An X.509 certificate from a DER or PEM file (a :class:`ValvewatchError` naming it)."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise ValvewatchError(f"{path}: cannot read the certificate ({exc.strerror})") from None
    try:
        if data.lstrip().startswith(b"-----BEGIN"):
            return x509.load_pem_x509_certificate(data)
        return x509.load_der_x509_certificate(data)
    except ValueError:
        raise ValvewatchError(f"{path}: not an X.509 certificate (DER or PEM)") from None


def thumbprint(der: bytes) -> str:
    """The SHA-256 thumbprint of a certificate's DER bytes, as hex pairs."""
    h = hashlib.sha256(der).hexdigest()
    return ":".join(h[i : i + 2] for i in range(0, len(h), 2))


def _subject(der: bytes) -> str:
    try:
        return x509.load_der_x509_certificate(der).subject.rfc4514_string() or "no subject"
    except ValueError:
        return "a certificate chain, or not a certificate"


def application_uri(cert: x509.Certificate) -> str | None:
    """The application URI a certificate's subject alternative names carry, if any."""
    try:
        san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName)
    except x509.ExtensionNotFound:
        return None
    uris = san.value.get_values_for_type(x509.UniformResourceIdentifier)
    return uris[0] if uris else None


# --- the client ----------------------------------------------------------------------


async def secure_client(client: Client, source: Any) -> None:
    """Set up ``client`` for ``[source]`` (a :class:`SourceConfig`): its security, the
    trusted server certificate, and the session's identity. Call before connecting.

    Raises
    ------
    ValvewatchError
        The server presents no endpoint of the policy asked for, or a certificate that
        is not trusted (one line naming it and how to trust it).
    """
    if source.security != "None":
        policy_name, mode_name = source.security.split(",")
        policy = POLICY_CLASSES[policy_name]
        mode = getattr(ua.MessageSecurityMode, mode_name)
        trusted = await _trusted_server_certificate(client, source, policy, mode)
        own = load_certificate(source.certificate)
        uri = application_uri(own)
        if uri is not None:  # the URI the certificate is made out to
            client.application_uri = uri
        await client.set_security(policy, source.certificate, source.private_key, None, trusted,
                                  mode)  # fmt: skip
    if source.user is not None:
        client.set_user(source.user)
        if source.password is not None:
            client.set_password(source.password)
        else:
            await client.load_client_certificate(source.user_certificate)
            await client.load_private_key(source.user_private_key)


async def _trusted_server_certificate(
    client: Client, source: Any, policy: type[security_policies.SecurityPolicy], mode: Any
) -> str:
    """The trusted certificate file that the server's endpoint of ``policy`` and ``mode``
    presents; an untrusted one is saved under ``rejected/`` and refused."""
    endpoints = await client.connect_and_get_server_endpoints()
    chosen = [e for e in endpoints if e.SecurityPolicyUri == policy.URI and e.SecurityMode == mode]
    if not chosen:
        offered = sorted({f"{e.SecurityPolicyUri.rsplit('#', 1)[-1]},{e.SecurityMode.name}"
                          for e in endpoints})  # fmt: skip
        raise ValvewatchError(
            f"[source] {source.endpoint} offers no endpoint with security {source.security} "
            f"(it offers {', '.join(offered) or 'none'})"
        )
    presented = bytes(chosen[0].ServerCertificate or b"")  # a chain starts with its own
    for name in source.server_certificate:
        der = load_certificate(name).public_bytes(Encoding.DER)
        if presented[: len(der)] == der:
            return str(name)
    saved = _save_rejected(Path(source.certificate).parent / "rejected", presented)
    raise ValvewatchError(
        f"[source] {source.endpoint} presents a certificate that is not trusted "
        f"({_subject(presented)}, SHA-256 {thumbprint(presented)}); it was saved as {saved}: "
        "if it is the plant server's (compare the thumbprint with its administrator's), add "
        "that file to [source] server_certificate"
    )


def _save_rejected(folder: Path, der: bytes) -> Path:
    """Keep a refused certificate as ``folder/<thumbprint>.der`` (never overwriting)."""
    path = folder / f"{hashlib.sha256(der).hexdigest()[:16]}.der"
    if path.exists():
        return path
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            Path(tmp).write_bytes(der)
    except (OSError, ValvewatchError) as exc:
        logger.warning("monitor: cannot keep the refused certificate in %s: %s", folder, exc)
    return path


# --- the servers ---------------------------------------------------------------------


def operator_calling() -> str | None:
    """The operator the ruleset let call the method being run, or None: nobody (an
    anonymous or viewer session, or a request that bypassed the ruleset)."""
    return _caller.get()


class UserManager(_AsyncuaUserManager):
    """Sessions for the configured users (a user name and the right password), and
    anonymous sessions where ``anonymous``; asyncua's administrator role for nobody.
    X.509 user tokens are not offered (the server's identity tokens are anonymous and
    user name)."""

    #: Failed password checks per user name within :attr:`WINDOW_S` at most, after which
    #: the name is refused unchecked until they age: a check costs tens of milliseconds of
    #: the event loop (scrypt), so guessing is throttled per name.
    CHECKS = 5
    WINDOW_S = 10.0

    def __init__(self, users: Users, *, anonymous: bool) -> None:
        self.users = users
        self.anonymous = anonymous
        self._checks: dict[str, list[float]] = {}
        self._key = os.urandom(32)
        self._good: set[bytes] = set()  # keyed digests of logins that succeeded

    def _digest(self, name: str, secret: str) -> bytes:
        return hmac.new(self._key, f"{name}\0{secret}".encode(), hashlib.sha256).digest()

    def get_user(
        self,
        iserver: Any,
        username: str | None = None,
        password: str | None = None,
        certificate: Any = None,
    ) -> User | None:
        # ``certificate`` is the secure channel's client certificate (or an X.509 user
        # token's, which these servers do not offer): the session is anonymous unless it
        # names a user
        if username is None:
            return User(role=UserRole.Anonymous) if self.anonymous else None
        if not isinstance(password, str) or username not in self.users:
            return None  # an unknown name costs no check
        if self._digest(username, password) in self._good:  # a login that succeeded before
            return User(role=UserRole.User, name=username)
        now = time.monotonic()
        recent = [t for t in self._checks.get(username, []) if now - t < self.WINDOW_S]
        if len(recent) >= self.CHECKS:
            self._checks[username] = recent
            logger.warning("OPC UA: user %r refused unchecked (%d failed tries in %g s)",
                           username, len(recent), self.WINDOW_S)  # fmt: skip
            return None
        user = self.users.authenticate(username, password)
        if user is None:
            self._checks[username] = [*recent, now]  # failures only: a good one is cached
            logger.warning("OPC UA: user %r refused (unknown user or wrong password)", username)
            return None
        self._good.add(self._digest(username, password))
        return User(role=UserRole.User, name=user.name)


_READ_TYPES = {
    ua.NodeId(ua.Int32(getattr(ua.ObjectIds, f"{name}Request_Encoding_DefaultBinary")))
    for name in (
        "CreateSession", "CloseSession", "ActivateSession", "Read", "Browse", "BrowseNext",
        "GetEndpoints", "FindServers", "TranslateBrowsePathsToNodeIds", "CreateSubscription",
        "ModifySubscription", "DeleteSubscriptions", "TransferSubscriptions",
        "CreateMonitoredItems", "ModifyMonitoredItems", "DeleteMonitoredItems", "Publish",
        "Republish", "CloseSecureChannel", "SetMonitoringMode", "SetPublishingMode",
        "RegisterNodes", "UnregisterNodes",
    )
}  # fmt: skip
_CALL = ua.NodeId(ua.Int32(ua.ObjectIds.CallRequest_Encoding_DefaultBinary))


class Ruleset(PermissionRuleset):
    """Every session may browse, read and subscribe; only an operator may call a method
    (who it is is kept for the method, :func:`operator_calling`); nobody writes or
    changes the address space."""

    def __init__(self, users: Users) -> None:
        self.operators = {u.name for u in users if u.role.may_act}

    def check_validity(self, user: Any, action_type_id: Any, body: Any) -> bool:
        if action_type_id in _READ_TYPES:
            return True
        if action_type_id == _CALL:
            name = getattr(user, "name", None)
            ok = getattr(user, "role", None) == UserRole.User and name in self.operators
            _caller.set(name if ok else None)
            if not ok:
                logger.warning("OPC UA: a method call refused (%s is not an operator)",
                               name or "an anonymous session")  # fmt: skip
            return ok
        return False


async def secure_server(
    server: Server,
    *,
    security: Sequence[str],
    certificate: str | os.PathLike[str] | None,
    private_key: str | os.PathLike[str] | None,
    users: Users,
    anonymous: bool,
    trusted_clients: Sequence[str | os.PathLike[str]] = (),
) -> None:
    """Set up ``server`` (initialised, not started): the policies offered, its certificate
    and key, the users and roles, and the client certificates trusted (none: any)."""
    server.iserver.user_manager = UserManager(users, anonymous=anonymous)
    ruleset: Any = Ruleset(users)  # asyncua types it as its own simple ruleset
    server.set_security_policy(policy_types(security), permission_ruleset=ruleset)
    tokens: list[type] = [ua.AnonymousIdentityToken] if anonymous else []
    if len(users):
        tokens.append(ua.UserNameIdentityToken)
    server.set_identity_tokens(tokens or [ua.UserNameIdentityToken])
    if certificate is None or private_key is None:
        return
    await server.load_certificate(os.fspath(certificate))
    await server.load_private_key(os.fspath(private_key))
    uri = application_uri(load_certificate(certificate))
    if uri is not None:
        await server.set_application_uri(uri)
    if trusted_clients:
        server.set_certificate_validator(_TrustList(trusted_clients))


class _TrustList:
    """A client certificate must be valid for its use (asyncua's validator) and one of
    the trusted ones; a refused one is named in the log with how to trust it."""

    def __init__(self, files: Sequence[str | os.PathLike[str]]) -> None:
        self.files = [os.fspath(f) for f in files]
        self.trusted = {load_certificate(f).public_bytes(Encoding.DER) for f in files}
        self.basic = CertificateValidator(
            CertificateValidatorOptions.TIME_RANGE
            | CertificateValidatorOptions.KEY_USAGE
            | CertificateValidatorOptions.PEER_CLIENT
        )

    async def __call__(self, cert: x509.Certificate, app: ua.ApplicationDescription) -> None:
        der = cert.public_bytes(Encoding.DER)
        if der not in self.trusted:
            logger.warning(
                "OPC UA: a client certificate refused (%s, SHA-256 %s): to trust it, add its "
                "file to trusted_clients",
                _subject(der),
                thumbprint(der),
            )
            raise ServiceError(ua.StatusCodes.BadCertificateUntrusted)
        await self.basic.validate(cert, app)
