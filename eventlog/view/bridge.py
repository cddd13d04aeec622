"""The Foxglove bridge: live zenoh topics republished by the ``foxglove-sdk`` WebSocket server.

Each topic becomes a channel on its first sample, advertised with the schema its events are written
with in a log (our JSON Schema, or Foxglove's own protobuf schema for ``foxglove.*`` types sent as
protobuf), so Foxglove connected to ``ws://HOST:PORT`` decodes them as it decodes the file.
Messages keep their header stamp as log time (the receive time when it cannot be read).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import foxglove
import zenoh

from eventlog.bus.session import KEY_ROOT, schema_of
from eventlog.errors import EventlogError
from eventlog.files.codec import JSON, decodable, decode, event_type, json_header
from eventlog.files.writer import schema_record
from eventlog.view.drawing import selected
from schemas import Event

SERVER_NAME = "eventlog"


@dataclass
class BridgeStats:
    """What the bridge republished, per topic."""

    messages: dict[str, int] = field(default_factory=dict)


def channel_schema(encoding: str, schema: str) -> foxglove.Schema | None:
    """The schema a topic is advertised with: the one a log of its events holds (our JSON Schema, or Foxglove's
    FileDescriptorSet for protobuf); None for a schema or encoding nothing here knows."""
    known = event_type(schema)
    if known is None or not decodable(schema, encoding):
        return None
    try:
        schema_encoding, data = schema_record(known, encoding)
    except EventlogError:  # a JSON-only type sent as protobuf
        return None
    return foxglove.Schema(name=schema, encoding=schema_encoding, data=data)


def log_time(encoding: str, schema: str, payload: bytes) -> int:
    """The header stamp of an event (UTC ns), else the time it was received."""
    try:
        if encoding == JSON:
            return json_header(payload).stamp_ns
        if decodable(schema, encoding):
            event = decode(schema, payload, encoding)
            if isinstance(event, Event):
                return event.header.stamp_ns
    except (ValueError, OverflowError):
        pass
    return time.time_ns()


class Bridge:
    """A Foxglove WebSocket server on ``host:port`` fed by every sample under ``eventlog/**`` (or ``topics``)."""

    def __init__(self, session: zenoh.Session, host: str, port: int, topics: Sequence[str] | None = None):
        self._context = foxglove.Context()
        try:
            self.server = foxglove.start_server(name=SERVER_NAME, host=host, port=port, context=self._context)
        except RuntimeError as e:
            raise EventlogError(f"cannot serve Foxglove on {host}:{port}: {str(e).removeprefix('FoxgloveError: ')}"
                                ) from None
        self.stats = BridgeStats()
        self._topics = topics
        self._channels: dict[str, foxglove.Channel] = {}
        self._lock = threading.Lock()
        self._subscriber = session.declare_subscriber(KEY_ROOT, self._take)

    @property
    def port(self) -> int:
        return self.server.port

    def subscribed(self, topic: str) -> bool:
        """Whether a client is subscribed to the topic's channel."""
        with self._lock:
            channel = self._channels.get(topic)
        return channel is not None and channel.has_sinks()

    def _take(self, sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr)
        if not selected(topic, self._topics):
            return
        encoding, schema = schema_of(sample.encoding)
        payload = sample.payload.to_bytes()
        with self._lock:
            self.stats.messages[topic] = self.stats.messages.get(topic, 0) + 1
            channel = self._channels.get(topic)
            if channel is None:
                channel = self._channels[topic] = foxglove.Channel(
                    topic, schema=channel_schema(encoding, schema), message_encoding=encoding, context=self._context)
        channel.log(payload, log_time=log_time(encoding, schema, payload))

    def serve(self, stop: threading.Event, on_ready: Callable[[], None] | None = None) -> BridgeStats:
        """Republish until ``stop``, then close the subscription, the channels and the server."""
        if on_ready is not None:
            on_ready()
        try:
            while not stop.wait(0.25):  # a timed wait runs the signal handler whichever thread took the signal
                pass
        finally:
            self.close()
        return self.stats

    def close(self) -> None:
        self._subscriber.undeclare()
        with self._lock:
            for channel in self._channels.values():
                channel.close()
            self._channels.clear()
        self.server.stop()
