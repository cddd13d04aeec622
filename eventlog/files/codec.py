"""Encoding events to JSON bytes and decoding them back, typed when the schema is known."""

from __future__ import annotations

from functools import cache
from typing import Any

import msgspec

from eventlog import plugins
from schemas import Event, lookup

_encoder = msgspec.json.Encoder()
_untyped = msgspec.json.Decoder()


def encode(event: Event) -> bytes:
    """The msgspec JSON bytes of an event."""
    return _encoder.encode(event)


def event_type(schema: str) -> type[Event] | None:
    """The Struct registered under a schema name, built-in or from a plugin, or None when unknown."""
    plugins.load_schemas()
    return lookup(schema)


@cache
def _decoder(schema: str) -> msgspec.json.Decoder | None:
    known = event_type(schema)
    return None if known is None else msgspec.json.Decoder(known)


def decode(schema: str, data: bytes) -> Event | dict[str, Any]:
    """Decode JSON bytes as the registered Struct of ``schema``, or as plain data when unknown.

    Raises ``msgspec.DecodeError`` (a ``ValueError``) when the bytes do not fit the schema, also
    for JSON nested more deeply than msgspec's recursion can follow.
    """
    decoder = _decoder(schema)
    try:
        return _untyped.decode(data) if decoder is None else decoder.decode(data)
    except RecursionError:
        raise msgspec.DecodeError("JSON nested too deeply to decode") from None
