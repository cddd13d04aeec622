"""The zenoh side of eventlog: sessions in peer mode on loopback, and typed publishing."""

from __future__ import annotations

import json
import re
import socket
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import zenoh

from eventlog.bus.endpoints import check_endpoint
from eventlog.bus.keys import CONTROL_ROOT, topic_to_key
from eventlog.bus.security import Security
from eventlog.errors import EventlogError
from eventlog.files.codec import JSON, PROTOBUF, encode, message_encoding
from eventlog.files.protobuf import seq_attachment, seq_of
from schemas import Event

DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
KEY_ROOT = "eventlog/**"
_ZENOH = {JSON: zenoh.Encoding.APPLICATION_JSON, PROTOBUF: zenoh.Encoding.APPLICATION_PROTOBUF,
          "cdr": zenoh.Encoding.APPLICATION_CDR, "cbor": zenoh.Encoding.APPLICATION_CBOR}
_MESSAGE = {str(v): k for k, v in _ZENOH.items()}
"""zenoh's encoding of each MCAP message encoding, and back."""
LAST_SEQ_ROOT = f"{CONTROL_ROOT}/last_seq"
"""``_eventlog/last_seq/<key>``: the last seq an eventlog publisher sent on ``<key>`` (every second and at close),
so a recorder counts the losses at a topic's tail."""
SCHEMA_ROOT = f"{CONTROL_ROOT}/schema"
"""``_eventlog/schema/<name as a key>``: where a player or an ``eventlog.Publisher`` announces, and serves, the
schemas it publishes that a recorder may not know (payload: the schema data; attachment: its MCAP schema
encoding)."""
LAST_SEQ_PERIOD_S = 1.0


def schema_key(name: str) -> str:
    """The key under ``SCHEMA_ROOT`` a schema named ``name`` is announced and served on."""
    return f"{SCHEMA_ROOT}/{topic_to_key(name)}"


def announce_schema(session: zenoh.Session, name: str, encoding: str, data: bytes) -> None:
    """Put a schema on its key before the first message that uses it (a recorder queues it in order with them)."""
    session.put(schema_key(name), data, attachment=encoding.encode(), congestion_control=zenoh.CongestionControl.BLOCK)


def free_endpoint(host: str = "127.0.0.1") -> str:
    """A TCP endpoint on a port that is free right now (for tests and in-process sessions)."""
    with socket.socket() as s:
        s.bind((host, 0))
        return f"tcp/{host}:{s.getsockname()[1]}"


MODES = ("peer", "client", "router")


def zenoh_config(listen: Sequence[str] = (), connect: Sequence[str] = (), *, mode: str | None = None,
                 config_file: str | Path | None = None, multicast_scouting: bool = False,
                 connect_timeout_s: float | None = None, security: Security | None = None) -> zenoh.Config:
    """A zenoh configuration as zenoh's own tools build it: a JSON5 file if given, then the mode and endpoints
    given override it. Multicast scouting is off unless asked for; gossip scouting is off without a file.

    With ``connect_timeout_s``, opening fails when none of ``connect`` answers within that time (instead of
    retrying in the background). ``security`` adds TLS certificates and user/password authentication."""
    if config_file is not None:
        try:
            config = zenoh.Config.from_file(str(config_file))
        except zenoh.ZError as e:
            raise EventlogError(f"{config_file}: zenoh refuses this configuration: {_first_line(e)}") from None
    else:
        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("scouting/gossip/enabled", "false")
    if mode is not None:
        if mode not in MODES:
            raise EventlogError(f"--mode must be one of {', '.join(MODES)}, not {mode!r}")
        config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("scouting/multicast/enabled", json.dumps(multicast_scouting))
    for name, endpoints in (("listen", listen), ("connect", connect)):
        for endpoint in endpoints:
            check_endpoint(f"--{name}", endpoint)
        if endpoints or config_file is None:
            try:
                config.insert_json5(f"{name}/endpoints", json.dumps(list(endpoints)))
            except zenoh.ZError as e:
                raise EventlogError(f"invalid --{name} endpoint in {', '.join(endpoints)}: {_first_line(e)}") from None
    if connect_timeout_s is not None and connect:
        config.insert_json5("connect/exit_on_failure", "true")
        config.insert_json5("connect/timeout_ms", str(round(connect_timeout_s * 1000)))
    if security is not None:
        security.apply(config)
    return config


def open_session(listen: Sequence[str] = (), connect: Sequence[str] = (), **options: Any) -> zenoh.Session:
    """A zenoh session (by default a peer with multicast scouting off), listening and connecting only where told;
    ``options`` are those of ``zenoh_config``."""
    config = zenoh_config(listen, connect, **options)
    try:
        return zenoh.open(config)
    except zenoh.ZError as e:
        waited = options.get("connect_timeout_s")
        if waited is not None and "Unable to connect" in str(e):
            raise EventlogError(f"nothing answers on {', '.join(connect)} (waited {waited:g} s)") from None
        where = ", ".join([*listen, *connect]) or "no endpoint"
        raise EventlogError(f"cannot open a zenoh session on {where}: {_first_line(e)}") from None


@dataclass(frozen=True)
class ZenohArgs:
    """The zenoh options of a verb that opens a session (``-c``, ``-m``, ``-l``, ``-e``, multicast scouting)."""

    listen: list[str] = field(default_factory=list)
    connect: list[str] = field(default_factory=list)
    mode: str | None = None
    config: Path | None = None
    multicast_scouting: bool = False
    security: Security | None = None

    def endpoints(self, *, listens: bool) -> tuple[list[str], list[str]]:
        """(listen, connect): where told, else (without a config file) listening (``record``) or connecting
        (``play``, ``run``) on the default loopback endpoint."""
        if self.listen or self.connect or self.config is not None:
            return self.listen, self.connect
        return ([DEFAULT_LISTEN], []) if listens else ([], [DEFAULT_LISTEN])

    def open(self, *, listens: bool, connect_timeout_s: float | None = None) -> zenoh.Session:
        """The verb's zenoh session (``connect_timeout_s``: as for ``zenoh_config``)."""
        listen, connect = self.endpoints(listens=listens)
        return open_session(listen, connect, connect_timeout_s=connect_timeout_s, **self.options())

    def options(self) -> dict[str, Any]:
        """The ``zenoh_config`` options besides the endpoints."""
        return {"mode": self.mode, "config_file": self.config, "multicast_scouting": self.multicast_scouting,
                "security": self.security}


def _first_line(error: BaseException) -> str:
    text = " ".join(str(error).split())
    message = re.search(r'msg: "([^"]*)"', text)  # zenoh's Rust debug text (Json5Err(Message { msg: "..." }))
    text = message.group(1) if message else text
    return text.split(" at /")[0] if " at /" in text else text


def open_peer_session(listen: Sequence[str], connect: Sequence[str], *, listens: bool,
                      connect_timeout_s: float | None = None) -> zenoh.Session:
    """A peer where told, else listening (recorders) or connecting (publishers, players, live consumers)
    on the default loopback endpoint (``connect_timeout_s``: as for ``zenoh_config``)."""
    return ZenohArgs(list(listen), list(connect)).open(listens=listens, connect_timeout_s=connect_timeout_s)


def encoding_for(schema: str, message_encoding: str = JSON) -> zenoh.Encoding:
    """The zenoh encoding that carries a schema name: ``application/json;<schema>``,
    ``application/protobuf;<schema>``, or the message encoding itself for others."""
    base = _ZENOH.get(message_encoding) or zenoh.Encoding(message_encoding)
    return base.with_schema(schema) if schema else base


def schema_of(encoding: zenoh.Encoding) -> tuple[str, str]:
    """(message encoding, schema name) of a received sample's zenoh encoding."""
    return _parse_encoding(str(encoding))


@lru_cache(maxsize=4096)
def _parse_encoding(text: str) -> tuple[str, str]:
    base, _, schema = text.partition(";")
    return _MESSAGE.get(base, base), schema


def seq_of_sample(sample: zenoh.Sample) -> int:
    """The header ``seq`` a sample carries in its attachment; ``ValueError`` when it has none."""
    attachment = sample.attachment
    return seq_of(None if attachment is None else attachment.to_bytes())


class EventPublisher:
    """Publishes events on their topics (keys mapped by ``eventlog.bus.keys``), one zenoh publisher per topic.

    Reliable and blocking under congestion, so the bus itself never drops what is put. The last seq put on
    each topic is announced on ``LAST_SEQ_ROOT`` every ``LAST_SEQ_PERIOD_S`` and at ``close``.
    """

    def __init__(self, session: zenoh.Session):
        self._session = session
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._last_seq: dict[str, int] = {}
        self._announced_at = time.monotonic()

    def _publisher(self, topic: str) -> zenoh.Publisher:
        publisher = self._publishers.get(topic)
        if publisher is None:
            publisher = self._session.declare_publisher(
                topic_to_key(topic), congestion_control=zenoh.CongestionControl.BLOCK,
                reliability=zenoh.Reliability.RELIABLE)
            self._publishers[topic] = publisher
        return publisher

    def matching(self, topic: str) -> bool:
        """Whether some subscriber (a recorder, a live consumer) now receives what is put on ``topic``."""
        return self._publisher(topic).matching_status.matching  # type: ignore[attr-defined]  # stub says bool

    @property
    def publishers(self) -> dict[str, zenoh.Publisher]:
        """The zenoh publisher of each topic published so far."""
        return self._publishers

    def publish(self, topic: str, event: Event) -> int:
        """Put one event in its schema's encoding, its ``seq`` attached; return the number of payload bytes sent."""
        schema = type(event).__schema__
        return self.publish_bytes(topic, encode(event), schema, message_encoding(schema), event.header.seq)

    def publish_bytes(self, topic: str, payload: bytes, schema: str, message_encoding: str = JSON,
                      seq: int | None = None) -> int:
        """Put already encoded bytes with their schema name in the encoding and, when given, ``seq`` attached
        (protobuf payloads do not hold it); the last ``seq`` of each topic is announced."""
        attachment = None if seq is None else seq_attachment(seq)
        self._publisher(topic).put(payload, encoding=encoding_for(schema, message_encoding), attachment=attachment)
        if seq is not None:
            self._last_seq[topic] = seq
            if time.monotonic() - self._announced_at >= LAST_SEQ_PERIOD_S:
                self.announce()
        return len(payload)

    def announce(self) -> None:
        """Put the last seq of every topic on ``LAST_SEQ_ROOT``."""
        self._announced_at = time.monotonic()
        for topic, seq in self._last_seq.items():
            self._session.put(f"{LAST_SEQ_ROOT}/{topic_to_key(topic)}", str(seq).encode(),
                              congestion_control=zenoh.CongestionControl.BLOCK)

    def close(self) -> None:
        """Announce the last seqs (the end of the stream) and undeclare the publishers."""
        self.announce()
        for publisher in self._publishers.values():
            publisher.undeclare()
        self._publishers.clear()
        self._last_seq.clear()
