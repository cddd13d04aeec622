"""Secured links: TLS certificates and zenoh's user/password authentication, as zenoh config entries.

A process that listens on a ``tls/`` endpoint presents ``cert``/``key``; one that connects checks the
other side against ``ca``. With ``mtls`` both sides present a certificate signed by ``ca``. A
connecting process authenticates with ``user``/``password``; a listening one (the recorder, a
router) checks them against ``credentials``, a file of ``user:password`` lines. These are zenoh's
own keys (``transport/link/tls``, ``transport/auth/usrpwd``), so a zenoh config file (``-c``) can
say the same.
"""

from __future__ import annotations

import ipaddress
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from eventlog.errors import EventlogError

if TYPE_CHECKING:
    import zenoh

LOOPBACK_NAMES = frozenset({"localhost", "localhost.localdomain"})


@dataclass(frozen=True)
class Security:
    """What secures a session's links; every field optional."""

    ca: Path | None = None
    """Root CA certificate (PEM) the other side's certificate must chain to."""
    cert: Path | None = None
    """This process's certificate (PEM): presented when listening on tls/, and when connecting with ``mtls``."""
    key: Path | None = None
    """The private key (PEM) of ``cert``."""
    mtls: bool = False
    """Mutual TLS: listeners require, and connectors present, a certificate signed by ``ca``."""
    user: str | None = None
    password: str | None = None
    credentials: Path | None = None
    """``user:password`` lines a listener accepts."""

    @property
    def tls(self) -> bool:
        return self.ca is not None or self.cert is not None

    @property
    def authenticates(self) -> bool:
        return self.credentials is not None or self.user is not None

    def check(self) -> None:
        """One-line errors for missing files and half-given pairs."""
        for name, path in (("--tls-ca", self.ca), ("--tls-cert", self.cert), ("--tls-key", self.key),
                           ("--credentials", self.credentials)):
            if path is not None and not Path(path).is_file():
                raise EventlogError(f"{name} {path}: no such file")
        if (self.cert is None) != (self.key is None):
            raise EventlogError("--tls-cert and --tls-key go together")
        if self.mtls and (self.ca is None or self.cert is None):
            raise EventlogError("--mtls needs --tls-ca, --tls-cert and --tls-key")
        if (self.user is None) != (self.password is None):
            raise EventlogError("--user and --password go together")
        for name, value in (("--user", self.user), ("--password", self.password)):
            if value is not None and not value:
                raise EventlogError(f"{name} is empty")

    def apply(self, config: zenoh.Config) -> None:
        """Write these settings into a zenoh config."""
        self.check()
        tls = "transport/link/tls"
        if self.ca is not None:
            config.insert_json5(f"{tls}/root_ca_certificate", json.dumps(str(self.ca)))
        if self.cert is not None and self.key is not None:
            for side in ("listen", "connect"):
                config.insert_json5(f"{tls}/{side}_certificate", json.dumps(str(self.cert)))
                config.insert_json5(f"{tls}/{side}_private_key", json.dumps(str(self.key)))
        if self.mtls:
            config.insert_json5(f"{tls}/enable_mtls", "true")
        if self.tls:
            # certificates name hosts, but tests and labs address each other by IP: trust the CA, not the name
            config.insert_json5(f"{tls}/verify_name_on_connect", "false")
        auth = "transport/auth/usrpwd"
        if self.user is not None and self.password is not None:
            config.insert_json5(f"{auth}/user", json.dumps(self.user))
            config.insert_json5(f"{auth}/password", json.dumps(self.password))
        if self.credentials is not None:
            config.insert_json5(f"{auth}/dictionary_file", json.dumps(str(self.credentials)))


def exposure_warning(listen: Sequence[str], security: Security | None) -> str | None:
    """A warning when a session listens beyond loopback over plain links or without authentication."""
    exposed = [e for e in listen if not _is_loopback(e)]
    if not exposed:
        return None
    plain = [e for e in exposed if not e.startswith(("tls/", "quic/"))]
    missing = []
    if plain:
        missing.append(f"without TLS on {', '.join(plain)}")
    if security is None or security.credentials is None:
        missing.append("without authentication (--credentials)")
    if not missing:
        return None
    return f"listening beyond loopback {' and '.join(missing)}: anyone on the network can publish into it"


def _is_loopback(endpoint: str) -> bool:
    _, _, address = endpoint.partition("/")
    host = address.split("#", 1)[0].rsplit(":", 1)[0].strip("[]")
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
