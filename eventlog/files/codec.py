"""Encoding events to bytes and decoding them back, typed when the schema is known.

Events of a Foxglove schema travel as protobuf (``eventlog.files.protobuf``), every other one as
msgspec JSON. Protobuf payloads do not hold the header's ``seq``: it is passed beside them.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import msgspec

from eventlog import plugins
from eventlog.files import protobuf
from schemas import MAX_STAMP_NS, Event, Header, lookup

JSON = "json"
PROTOBUF = protobuf.ENCODING
_encoder = msgspec.json.Encoder()
_untyped = msgspec.json.Decoder()


def message_encoding(schema: str) -> str:
    """The encoding events of ``schema`` are written and published in: protobuf for Foxglove's types, else JSON."""
    return PROTOBUF if schema in protobuf.SCHEMAS else JSON


def decodable(schema: str, encoding: str) -> bool:
    """Whether ``decode`` reads a message of ``schema`` in ``encoding`` (any JSON; protobuf of Foxglove's types)."""
    return encoding == JSON or (encoding == PROTOBUF and schema in protobuf.SCHEMAS)


def encode(event: Event) -> bytes:
    """The bytes of an event in its schema's ``message_encoding``; ``ValueError`` when they would not decode back
    as its type (see ``encode_json``; protobuf's own checks for Foxglove's types)."""
    if type(event).__schema__ in protobuf.SCHEMAS:
        return protobuf.encode(event)
    return encode_json(event)


def encode_json(event: Event) -> bytes:
    """The msgspec JSON bytes of an event, whatever its schema's message encoding.

    ``ValueError`` when they do not decode back as its type: a Struct does not check its fields when built, so a
    NaN or infinite float (which JSON writes as null), a string for a number or a value outside a Literal would
    otherwise make a message that no reader can decode.
    """
    name = type(event).__schema__ or type(event).__name__
    try:
        data = _encoder.encode(event)
    except TypeError as e:  # a numpy scalar or array, a set, ...: no JSON type
        raise ValueError(f"{name} does not fit its schema: {e} (numpy values go in as float(x), int(x) or "
                         "x.tolist())") from None
    try:
        _typed_decoder(type(event)).decode(data)
    except msgspec.ValidationError as e:
        hint = " (a NaN or infinite float: JSON writes it as null)" if "got `null`" in str(e) else ""
        raise ValueError(f"{name} does not fit its schema: {e}{hint}") from None
    return data


@cache
def _typed_decoder(event_class: type[Event]) -> msgspec.json.Decoder:
    return msgspec.json.Decoder(event_class)


def event_type(schema: str) -> type[Event] | None:
    """The Struct registered under a schema name, built-in or from a plugin, or None when unknown."""
    plugins.load_schemas()
    return lookup(schema)


@cache
def json_decoder(schema: str) -> msgspec.json.Decoder | None:
    """The JSON decoder of a registered schema's Struct (None for an unknown schema)."""
    known = event_type(schema)
    return None if known is None else msgspec.json.Decoder(known)


def decode(schema: str, data: bytes, encoding: str = JSON, seq: int = 0) -> Event | dict[str, Any]:
    """Decode bytes as the registered Struct of ``schema``, or JSON as plain data when the schema is unknown.

    ``seq`` is the header's sequence number of a protobuf message (JSON carries its own). Raises a
    ``ValueError`` (``msgspec.DecodeError`` for JSON) when the bytes do not fit the schema, also for
    JSON nested more deeply than msgspec's recursion can follow, or for an encoding it cannot read.
    """
    if encoding == PROTOBUF and schema in protobuf.SCHEMAS:
        return protobuf.decode(schema, data, seq)
    if encoding != JSON:
        raise ValueError(f"cannot decode {schema or 'a message'} encoded as {encoding}")
    decoder = json_decoder(schema)
    try:
        return _untyped.decode(data) if decoder is None else decoder.decode(data)
    except RecursionError:
        raise msgspec.DecodeError("JSON nested too deeply to decode") from None


class _Stamped(msgspec.Struct):
    header: Header


_stamped = msgspec.json.Decoder(_Stamped)


def json_header(data: bytes) -> Header:
    """The header of a JSON event of any schema, registered or not (the rest of it checked as JSON only);
    ``ValueError`` when it is not JSON or has no valid header."""
    return _stamped.decode(data).header


def header_problem(header: Header) -> str:
    """Why a recording refuses a header ("" when it takes it): a seq below 0, a stamp outside [0, 2^63)."""
    if 0 <= header.stamp_ns <= MAX_STAMP_NS and header.seq >= 0:
        return ""
    return (f"header out of range (seq {header.seq}, stamp_ns {header.stamp_ns}): seq must be >= 0 and stamp_ns in "
            "[0, 2^63)")


def decode_header(schema: str, data: bytes, encoding: str = JSON, seq: int = 0) -> Header:
    """The header of a message of a registered schema, the message checked as ``decode`` checks it (JSON decoded
    whole as its Struct; protobuf parsed whole, its other fields left unread). Raises ``ValueError`` as ``decode``
    does, also for a schema that is not registered."""
    if encoding == PROTOBUF and schema in protobuf.SCHEMAS:
        return protobuf.decode_header(schema, data, seq)
    event = decode(schema, data, encoding, seq)
    if not isinstance(event, Event):
        raise ValueError(f"unknown schema {schema!r}")
    return event.header
