"""Samples taken off zenoh: what decoding one needs, copied in the subscriber's callback, and its event."""

from __future__ import annotations

import zenoh

from eventlog.bus.session import schema_of, seq_of_sample
from eventlog.files.codec import PROTOBUF, decode
from schemas import Event

Received = tuple[str, str, str, int | None, bytes]
"""(topic, encoding, schema, seq, payload) of a sample; seq None for a protobuf sample without its attachment."""


def received(sample: zenoh.Sample) -> Received:
    """What decoding a sample needs, taken off it in the subscriber's callback."""
    encoding, schema = schema_of(sample.encoding)
    try:
        seq = seq_of_sample(sample) if encoding == PROTOBUF else 0
    except ValueError:
        seq = None
    return str(sample.key_expr), encoding, schema, seq, sample.payload.to_bytes()


def decoded(sample: Received) -> Event | None:
    """The event of a received sample, or None when it does not decode as one."""
    _, encoding, schema, seq, payload = sample
    try:
        event = None if seq is None else decode(schema, payload, encoding, seq)
    except ValueError:  # msgspec.DecodeError is one
        return None
    return event if isinstance(event, Event) else None
