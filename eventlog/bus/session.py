"""The zenoh side of eventlog: sessions in peer mode on loopback, and typed publishing."""

from __future__ import annotations

import json
import socket
from collections.abc import Sequence

import zenoh

from eventlog.errors import EventlogError
from eventlog.files.codec import JSON, PROTOBUF, encode, message_encoding
from eventlog.files.protobuf import seq_attachment, seq_of
from schemas import Event

DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
KEY_ROOT = "eventlog/**"
_ZENOH = {JSON: zenoh.Encoding.APPLICATION_JSON, PROTOBUF: zenoh.Encoding.APPLICATION_PROTOBUF}
_MESSAGE = {str(v): k for k, v in _ZENOH.items()}
"""zenoh's encoding of each MCAP message encoding, and back."""


def free_endpoint(host: str = "127.0.0.1") -> str:
    """A TCP endpoint on a port that is free right now (for tests and in-process sessions)."""
    with socket.socket() as s:
        s.bind((host, 0))
        return f"tcp/{host}:{s.getsockname()[1]}"


def open_session(listen: Sequence[str] = (), connect: Sequence[str] = (), *,
                 connect_timeout_s: float | None = None) -> zenoh.Session:
    """A zenoh peer with multicast scouting off, listening and connecting only where told.

    With ``connect_timeout_s``, opening fails when none of ``connect`` answers within that time (instead of
    retrying in the background)."""
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("scouting/gossip/enabled", "false")
    config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    if connect_timeout_s is not None and connect:
        config.insert_json5("connect/exit_on_failure", "true")
        config.insert_json5("connect/timeout_ms", str(round(connect_timeout_s * 1000)))
    try:
        return zenoh.open(config)
    except zenoh.ZError as e:
        if connect_timeout_s is not None and "Unable to connect" in str(e):
            raise EventlogError(f"nothing answers on {', '.join(connect)} (waited {connect_timeout_s:g} s)") from None
        where = ", ".join([*listen, *connect]) or "no endpoint"
        raise EventlogError(f"cannot open a zenoh session on {where}: {e}") from None


def open_peer_session(listen: Sequence[str], connect: Sequence[str], *, listens: bool,
                      connect_timeout_s: float | None = None) -> zenoh.Session:
    """A peer where told, else listening (recorders) or connecting (publishers, players, live consumers)
    on the default loopback endpoint (``connect_timeout_s``: as for ``open_session``)."""
    if not listen and not connect:
        listen, connect = ([DEFAULT_LISTEN], []) if listens else ([], [DEFAULT_LISTEN])
    return open_session(listen, connect, connect_timeout_s=connect_timeout_s)


def encoding_for(schema: str, message_encoding: str = JSON) -> zenoh.Encoding:
    """The zenoh encoding that carries a schema name: ``application/json;<schema>``,
    ``application/protobuf;<schema>``, or the message encoding itself for others."""
    base = _ZENOH.get(message_encoding) or zenoh.Encoding(message_encoding)
    return base.with_schema(schema) if schema else base


def schema_of(encoding: zenoh.Encoding) -> tuple[str, str]:
    """(message encoding, schema name) of a received sample's zenoh encoding."""
    text = str(encoding)
    base, _, schema = text.partition(";")
    return _MESSAGE.get(base, base), schema


def seq_of_sample(sample: zenoh.Sample) -> int:
    """The header ``seq`` a sample carries in its attachment; ``ValueError`` when it has none."""
    attachment = sample.attachment
    return seq_of(None if attachment is None else attachment.to_bytes())


class EventPublisher:
    """Publishes events on their topics, declaring one zenoh publisher per topic.

    Reliable and blocking under congestion, so the bus itself never drops what is put.
    """

    def __init__(self, session: zenoh.Session):
        self._session = session
        self._publishers: dict[str, zenoh.Publisher] = {}

    def _publisher(self, topic: str) -> zenoh.Publisher:
        publisher = self._publishers.get(topic)
        if publisher is None:
            publisher = self._session.declare_publisher(
                topic, congestion_control=zenoh.CongestionControl.BLOCK, reliability=zenoh.Reliability.RELIABLE)
            self._publishers[topic] = publisher
        return publisher

    def matching(self, topic: str) -> bool:
        """Whether some subscriber (a recorder, a live consumer) now receives what is put on ``topic``."""
        return self._publisher(topic).matching_status.matching

    def publish(self, topic: str, event: Event) -> int:
        """Put one event in its schema's encoding, its ``seq`` attached; return the number of payload bytes sent."""
        schema = type(event).__schema__
        return self.publish_bytes(topic, encode(event), schema, message_encoding(schema), event.header.seq)

    def publish_bytes(self, topic: str, payload: bytes, schema: str, message_encoding: str = JSON,
                      seq: int | None = None) -> int:
        """Put already encoded bytes with their schema name in the encoding and, when given, ``seq`` attached
        (protobuf payloads do not hold it)."""
        attachment = None if seq is None else seq_attachment(seq)
        self._publisher(topic).put(payload, encoding=encoding_for(schema, message_encoding), attachment=attachment)
        return len(payload)

    def close(self) -> None:
        for publisher in self._publishers.values():
            publisher.undeclare()
        self._publishers.clear()
