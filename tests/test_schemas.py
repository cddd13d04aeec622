"""Every registered schema round-trips through the codec, and its MCAP schema is ``schemas.json_schema`` of it
(Foxglove's protobuf FileDescriptorSet for its types)."""

from __future__ import annotations

import json
from pathlib import Path

import foxglove.messages
import msgspec
import msgspec.inspect as mi
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from eventlog.files import protobuf
from eventlog.files.codec import decode, encode, message_encoding
from eventlog.files.writer import LogWriter
from schemas import SCHEMAS, json_schema

INT64_MIN, UINT64_MAX = -(2**63), 2**64 - 1
"""The integers msgspec's JSON encoder takes."""
UINT32_MAX = 2**32 - 1
"""Foxglove's protobuf fields (sizes, timestamp seconds) and the MCAP sequence are 32-bit unsigned."""


def _bounded(strategy_of: type, info: mi.IntType | mi.FloatType, low: float, high: float, **extra: object):
    lo = info.ge if info.ge is not None else (info.gt if info.gt is not None else low)
    hi = info.le if info.le is not None else (info.lt if info.lt is not None else high)
    if strategy_of is int:
        return st.integers(int(lo) + (info.gt is not None), int(hi) - (info.lt is not None))
    return st.floats(lo, hi, exclude_min=info.gt is not None, exclude_max=info.lt is not None, **extra)


def strategy(t: mi.Type, ints: tuple[int, int] = (INT64_MIN, UINT64_MAX)) -> st.SearchStrategy:
    """Values of a msgspec type: finite floats, any text and bytes, nested Structs, lists, dicts, Literals, unions;
    integers within ``ints``."""
    if isinstance(t, mi.StructType):
        return st.builds(t.cls, **{f.name: strategy(f.type, ints) for f in t.fields})
    if isinstance(t, mi.IntType):
        return _bounded(int, t, *ints)
    if isinstance(t, mi.FloatType):
        return _bounded(float, t, -1e300, 1e300, allow_nan=False, allow_infinity=False)
    if isinstance(t, mi.StrType):
        return st.text(min_size=t.min_length or 0, max_size=t.max_length or 12)
    if isinstance(t, mi.BytesType):
        return st.binary(min_size=t.min_length or 0, max_size=t.max_length or 48)
    if isinstance(t, mi.BoolType):
        return st.booleans()
    if isinstance(t, mi.NoneType):
        return st.none()
    if isinstance(t, mi.LiteralType):
        return st.sampled_from(t.values)
    if isinstance(t, mi.UnionType):
        return st.one_of([strategy(member, ints) for member in t.types])
    if isinstance(t, mi.ListType):
        return st.lists(strategy(t.item_type, ints), min_size=t.min_length or 0, max_size=t.max_length or 3)
    if isinstance(t, mi.DictType):
        return st.dictionaries(strategy(t.key_type, ints), strategy(t.value_type, ints), max_size=3)
    raise TypeError(f"no strategy for {t!r}: extend tests/test_schemas.py")


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_every_schema_round_trips_through_the_codec(name: str) -> None:
    event_type = SCHEMAS[name]
    encoding = message_encoding(name)
    ints = (0, UINT32_MAX) if encoding == "protobuf" else (INT64_MIN, UINT64_MAX)

    @settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(strategy(mi.type_info(event_type), ints))
    def round_trip(event: msgspec.Struct) -> None:
        data = encode(event)
        back = decode(name, data, encoding, event.header.seq)
        assert type(back) is event_type
        assert back == event
        assert encode(back) == data

    round_trip()


def test_the_strategies_reach_every_field_kind() -> None:
    kinds = set()

    def walk(t: mi.Type) -> None:
        kinds.add(type(t).__name__)
        for child in ([f.type for f in t.fields] if isinstance(t, mi.StructType) else
                      list(t.types) if isinstance(t, mi.UnionType) else
                      [t.item_type] if isinstance(t, mi.ListType) else
                      [t.key_type, t.value_type] if isinstance(t, mi.DictType) else []):
            walk(child)

    for event_type in SCHEMAS.values():
        walk(mi.type_info(event_type))
    assert {"StructType", "FloatType", "BytesType", "ListType", "LiteralType", "UnionType", "NoneType"} <= kinds


def test_each_mcap_schema_record_is_the_json_schema_of_its_struct(tmp_path: Path) -> None:
    path = tmp_path / "schemas.mcap"
    with LogWriter(path) as writer:
        for name in SCHEMAS:
            writer.channel(f"eventlog/test/{name}", name)
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    found = {s.name: s for s in summary.schemas.values()}
    assert sorted(found) == sorted(SCHEMAS)
    for name, event_type in SCHEMAS.items():
        if name in protobuf.SCHEMAS:
            assert found[name].encoding == "protobuf"
            assert found[name].data == getattr(foxglove.messages, name.removeprefix("foxglove.")).get_schema().data
            continue
        assert found[name].encoding == "jsonschema"
        assert found[name].data == json.dumps(json_schema(event_type), sort_keys=True, separators=(",", ":")).encode()
    assert {c.topic.removeprefix("eventlog/test/"): c.message_encoding for c in summary.channels.values()} == {
        name: "protobuf" if name in protobuf.SCHEMAS else "json" for name in SCHEMAS}
