"""The secrets of a secured deployment: a local certificate authority, one certificate, key
and password per role, a certificate for the router, and the router's users file.

Everything lives in one folder readable by its owner only. `ensure_secrets` is idempotent:
what exists and is sound is reused; a missing, unreadable or unfit piece is made anew, with a
line saying which and why (a new CA means new certificates for everyone)."""

from __future__ import annotations

import datetime
import ipaddress
import os
import re
import secrets
import stat
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from common.files import write_atomically

#: Names every router certificate answers to, so that `tls/localhost:P` and
#: `tls/127.0.0.1:P` both verify.
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
#: The router's own certificate; not a role (no password, no ACL subject).
ROUTER = "router"
CA_DAYS = 3650
LEAF_DAYS = 397
#: A certificate this close to its end is renewed rather than reused.
RENEW_BEFORE = datetime.timedelta(days=30)
#: A role name is also a username, a certificate CN and a file name.
ROLE_NAME = re.compile(r"[a-z][a-z0-9_]{0,31}\Z")
PASSWORD = re.compile(r"[A-Za-z0-9_-]{24,}\Z")

Say = Callable[[str], None]
E = TypeVar("E", bound=x509.ExtensionType)


class SecretsError(Exception):
    """A secrets folder that cannot be used (not ours, or not a folder)."""


@dataclass(frozen=True)
class Identity:
    """What one role (or the router) presents: its certificate and key files, and for a
    role its password (the username is the role's name)."""

    name: str
    cert: Path
    key: Path
    password: str | None = None


@dataclass(frozen=True)
class Secrets:
    folder: Path
    ca_cert: Path
    ca_key: Path
    router: Identity
    roles: dict[str, Identity]
    users_file: Path


def ensure_secrets(
    folder: Path, roles: Sequence[str], hosts: Iterable[str] = (), say: Say | None = None
) -> Secrets:
    """The secrets under `folder` for `roles`, made where missing or unfit. `hosts` are extra
    DNS names or IP addresses the router's certificate must carry (another machine's view of
    the router)."""
    tell: Say = say or (lambda _line: None)
    for role in roles:
        if not ROLE_NAME.match(role) or role == ROUTER:
            raise SecretsError(
                f"role name {role!r}: use 1-32 of a-z 0-9 _, starting with a letter (not 'router')"
            )
    names = _names(hosts)
    _private_folder(folder, tell)
    ca_cert_path, ca_key_path = folder / "ca.pem", folder / "ca.key"
    ca = _load_ca(ca_cert_path, ca_key_path, tell)
    if ca is None:
        ca = _new_ca()
        write_private(ca_key_path, _key_pem(ca[1]))
        write_private(ca_cert_path, ca[0].public_bytes(serialization.Encoding.PEM))
        tell(f"secure: made a certificate authority ({ca_cert_path})")
    router = _ensure_leaf(folder, ROUTER, ca, names, server=True, tell=tell)
    identities = {}
    for role in roles:
        leaf = _ensure_leaf(folder, role, ca, (), server=False, tell=tell)
        identities[role] = Identity(role, leaf.cert, leaf.key, _ensure_password(folder, role, tell))
    users = folder / "users.txt"
    wanted = "".join(f"{role}:{who.password}\n" for role, who in identities.items())
    if _read_text(users) != wanted:
        write_private(users, wanted.encode())
        tell(f"secure: wrote the router's users file ({users})")
    for path in sorted(folder.iterdir()):
        _owner_only(path, 0o600 if path.is_file() else 0o700, tell)
    return Secrets(folder, ca_cert_path, ca_key_path, router, identities, users)


def _names(hosts: Iterable[str]) -> list[str]:
    out = list(LOOPBACK_NAMES)
    for host in hosts:
        host = host.strip()
        if not host or (any(c in host for c in "/:#; ") and not _is_ip(host)):
            raise SecretsError(f"host {host!r}: give a DNS name or an IP address")
        if host not in out:
            out.append(host)
    return out


def _is_ip(text: str) -> bool:
    try:
        ipaddress.ip_address(text)
    except ValueError:
        return False
    return True


def _private_folder(folder: Path, tell: Say) -> None:
    if folder.exists() and not folder.is_dir():
        raise SecretsError(f"{folder}: exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    if folder.stat().st_uid != os.getuid():
        raise SecretsError(f"{folder}: belongs to another user; secrets must be yours alone")
    _owner_only(folder, 0o700, tell)


def _owner_only(path: Path, mode: int, tell: Say) -> None:
    current = stat.S_IMODE(path.stat().st_mode)
    if current != mode:
        os.chmod(path, mode)
        tell(f"secure: {path} was {current:04o}, now {mode:04o}")


def write_private(path: Path, data: bytes) -> None:
    """Write `data` so that no other user can ever read it, replacing `path` atomically."""
    write_atomically(path, data, mode=0o600)


def _read_text(path: Path) -> str | None:
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError):
        return None


def _key_pem(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )


def _now() -> datetime.datetime:
    return datetime.datetime.now(datetime.UTC)


CA = tuple[x509.Certificate, ec.EllipticCurvePrivateKey]


def _key_usage(*, signs_certificates: bool) -> x509.KeyUsage:
    """Signatures only (ECDSA keys encipher nothing); a CA also signs certificates."""
    return x509.KeyUsage(
        digital_signature=True,
        content_commitment=False,
        key_encipherment=False,
        data_encipherment=False,
        key_agreement=False,
        key_cert_sign=signs_certificates,
        crl_sign=signs_certificates,
        encipher_only=False,
        decipher_only=False,
    )


def _new_ca() -> CA:
    key = ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "whynav local CA")])
    now = _now()
    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=CA_DAYS))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(_key_usage(signs_certificates=True), critical=True)
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    return cert, key


def _load_key(path: Path) -> tuple[ec.EllipticCurvePrivateKey | None, str]:
    if not path.exists():
        return None, "is missing"
    try:
        key = serialization.load_pem_private_key(path.read_bytes(), password=None)
    except (ValueError, TypeError, OSError) as e:
        return None, f"is unreadable ({e})"
    if not isinstance(key, ec.EllipticCurvePrivateKey):
        return None, "is not an EC private key"
    return key, ""


def _load_cert(path: Path) -> tuple[x509.Certificate | None, str]:
    if not path.exists():
        return None, "is missing"
    try:
        return x509.load_pem_x509_certificate(path.read_bytes()), ""
    except (ValueError, OSError) as e:
        return None, f"is unreadable ({e})"


def _same_key(cert: x509.Certificate, key: ec.EllipticCurvePrivateKey) -> bool:
    raw = serialization.Encoding.DER, serialization.PublicFormat.SubjectPublicKeyInfo
    return bool(cert.public_key().public_bytes(*raw) == key.public_key().public_bytes(*raw))


def _expiry_problem(cert: x509.Certificate) -> str:
    now = _now()
    if cert.not_valid_before_utc > now + datetime.timedelta(minutes=5):
        return "is not valid yet"
    if cert.not_valid_after_utc - now < RENEW_BEFORE:
        return f"expires {cert.not_valid_after_utc:%Y-%m-%d}"
    return ""


def _load_ca(cert_path: Path, key_path: Path, tell: Say) -> CA | None:
    cert, why = _load_cert(cert_path)
    key, key_why = _load_key(key_path)
    problem = f"{cert_path.name} {why}" if cert is None else ""
    if not problem and key is None:
        problem = f"{key_path.name} {key_why}"
    if cert is not None and key is not None:
        basic = _extension(cert, x509.BasicConstraints)
        if not _same_key(cert, key):
            problem = f"{key_path.name} does not belong to {cert_path.name}"
        elif basic is None or not basic.ca:
            problem = f"{cert_path.name} is not a CA certificate"
        elif why := _expiry_problem(cert):
            problem = f"{cert_path.name} {why}"
    if problem:
        if cert_path.exists() or key_path.exists():
            tell(
                f"secure: {problem}: making a new certificate authority, and with it new "
                "certificates for the router and every role (copy them again to other machines)"
            )
        return None
    assert cert is not None and key is not None
    return cert, key


def _extension(cert: x509.Certificate, kind: type[E]) -> E | None:
    try:
        return cert.extensions.get_extension_for_class(kind).value
    except x509.ExtensionNotFound:
        return None


def _common_name(cert: x509.Certificate) -> str:
    values = cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)
    return str(values[0].value) if values else ""


def _san(names: Sequence[str]) -> x509.SubjectAlternativeName:
    general: list[x509.GeneralName] = []
    for name in names:
        if _is_ip(name):
            general.append(x509.IPAddress(ipaddress.ip_address(name)))
        else:
            general.append(x509.DNSName(name))
    return x509.SubjectAlternativeName(general)


def _san_names(cert: x509.Certificate) -> set[str]:
    san = _extension(cert, x509.SubjectAlternativeName)
    if san is None:
        return set()
    ips = {str(ip) for ip in san.get_values_for_type(x509.IPAddress)}
    return ips | set(san.get_values_for_type(x509.DNSName))


def _leaf_problem(
    cert: x509.Certificate, key: ec.EllipticCurvePrivateKey, ca: CA, name: str, names: Sequence[str]
) -> str:
    try:
        cert.verify_directly_issued_by(ca[0])
    except (ValueError, TypeError, InvalidSignature):
        return "was not issued by this certificate authority"
    if not _same_key(cert, key):
        return "does not match its key"
    if _common_name(cert) != name:
        return f"has common name {_common_name(cert)!r}, not {name!r}"
    missing = [n for n in names if n not in _san_names(cert)]
    if missing:
        return f"does not cover {', '.join(missing)}"
    return _expiry_problem(cert)


def _ensure_leaf(
    folder: Path, name: str, ca: CA, names: Sequence[str], *, server: bool, tell: Say
) -> Identity:
    cert_path, key_path = folder / f"{name}.pem", folder / f"{name}.key"
    cert, why = _load_cert(cert_path)
    key, key_why = _load_key(key_path)
    if cert is not None and key is not None:
        why = _leaf_problem(cert, key, ca, name, names)
        if not why:
            return Identity(name, cert_path, key_path)
        problem = f"{cert_path.name} {why}"
    else:
        problem = f"{cert_path.name} {why}" if cert is None else f"{key_path.name} {key_why}"
    if cert_path.exists() or key_path.exists():
        tell(f"secure: {problem}: issuing a new one for {name}")
    key = ec.generate_private_key(ec.SECP256R1())
    write_private(key_path, _key_pem(key))
    cert = _issue(ca, key, name, names, server)
    write_private(cert_path, cert.public_bytes(serialization.Encoding.PEM))
    return Identity(name, cert_path, key_path)


def _issue(
    ca: CA, key: ec.EllipticCurvePrivateKey, name: str, names: Sequence[str], server: bool
) -> x509.Certificate:
    """A certificate with CN = `name`; a server one also carries `names` and may serve TLS
    (and connect, for a router that joins another router)."""
    now = _now()
    usages = [ExtendedKeyUsageOID.CLIENT_AUTH]
    if server:
        usages.insert(0, ExtendedKeyUsageOID.SERVER_AUTH)
    builder = (
        x509.CertificateBuilder()
        .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)]))
        .issuer_name(ca[0].subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=LEAF_DAYS))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(_key_usage(signs_certificates=False), critical=True)
        .add_extension(x509.ExtendedKeyUsage(usages), critical=False)
        .add_extension(_san(list(names) or [name]), critical=False)
        .add_extension(
            x509.AuthorityKeyIdentifier.from_issuer_public_key(ca[1].public_key()), critical=False
        )
    )
    return builder.sign(ca[1], hashes.SHA256())


def _ensure_password(folder: Path, role: str, tell: Say) -> str:
    path = folder / f"{role}.password"
    text = _read_text(path)
    if text is not None and PASSWORD.match(text.strip()):
        return text.strip()
    if text is not None:
        tell(f"secure: {path.name} is not a usable password: making a new one for {role}")
    password = secrets.token_urlsafe(24)
    write_private(path, (password + "\n").encode())
    return password
