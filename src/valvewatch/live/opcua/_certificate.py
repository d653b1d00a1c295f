"""``valvewatch certificate create``: an OPC UA application instance certificate and key.

Made with asyncua's own certificate helpers (``asyncua.crypto.cert_gen``: an RSA 2048
key, a self-signed certificate as OPC 10000-6 asks of an application's: its
application URI and host names as subject alternative names, signed with SHA-256,
usable by a client and a server). Written as ``DIR/NAME.der`` (the certificate, to give
the other side to trust) and ``DIR/NAME.pem`` (the private key, readable by its owner
only), atomically; existing files are refused without ``force``.
"""

from __future__ import annotations

import ipaddress
import os
import socket
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..._atomic import atomic_path
from ..._errors import OutputError, ParameterError
from ..store import check_valve_name

__all__ = ["CreatedCertificate", "create_certificate"]


@dataclass(frozen=True)
class CreatedCertificate:
    """What :func:`create_certificate` wrote."""

    certificate: Path
    private_key: Path
    application_uri: str
    thumbprint: str
    days: int


def create_certificate(
    out: str | os.PathLike[str],
    name: str,
    *,
    hosts: Sequence[str] = (),
    days: int = 730,
    force: bool = False,
) -> CreatedCertificate:
    """Make an application instance certificate and its key in folder ``out``.

    Parameters
    ----------
    out : path-like
        The folder (made if missing).
    name : str
        The application's name: the certificate's common name, its URI
        ``urn:valvewatch:NAME`` and the files' names (letters, digits, ``_ . -``).
    hosts : sequence of str
        Host names and IP addresses the application is reached at (default: this
        machine's name, ``localhost`` and 127.0.0.1).
    days : int
        How long the certificate is valid, 1..3650 days.
    force : bool
        Replace existing files of that name.
    """
    from asyncua.crypto.cert_gen import (
        dump_private_key_as_pem,
        generate_private_key,
        generate_self_signed_app_certificate,
    )
    from cryptography import x509
    from cryptography.hazmat.primitives.serialization import Encoding
    from cryptography.x509.oid import ExtendedKeyUsageOID

    from ._security import thumbprint

    try:
        check_valve_name(name)
    except ParameterError:
        raise ParameterError(
            parameter="name", expected="1..64 letters, digits, '_', '.' or '-'", given=name
        ) from None
    if not (isinstance(days, int) and 1 <= days <= 3650):
        raise ParameterError(parameter="days", expected="an integer 1..3650", given=days)
    folder = Path(out)
    cert_path, key_path = folder / f"{name}.der", folder / f"{name}.pem"
    for p in (cert_path, key_path):
        if p.exists() and not force:
            raise OutputError(f"{p}: exists; give --force to replace it (the other side then "
                              "trusts the old certificate no longer)")  # fmt: skip
    uri = f"urn:valvewatch:{name}"
    sans: list[x509.GeneralName] = [x509.UniformResourceIdentifier(uri)]
    for h in hosts or (socket.gethostname(), "localhost", "127.0.0.1"):
        try:
            sans.append(x509.IPAddress(ipaddress.ip_address(h)))
        except ValueError:
            sans.append(x509.DNSName(h))
    key = generate_private_key()
    cert = generate_self_signed_app_certificate(
        key, name, {}, sans,
        extended=[ExtendedKeyUsageOID.CLIENT_AUTH, ExtendedKeyUsageOID.SERVER_AUTH], days=days,
    )  # fmt: skip
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{folder}: cannot be made ({exc.strerror})") from None
    der = cert.public_bytes(Encoding.DER)
    mask = os.umask(0o077)  # the key is its owner's only, from its first byte on
    try:
        with atomic_path(key_path) as tmp:
            Path(tmp).write_bytes(dump_private_key_as_pem(key))
    finally:
        os.umask(mask)
    with atomic_path(cert_path) as tmp:
        Path(tmp).write_bytes(der)
    return CreatedCertificate(cert_path, key_path, uri, thumbprint(der), days)
