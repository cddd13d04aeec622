"""Every registered JSON Schema is one Foxglove's parser takes, and the events written match their schema.

``lichtblick_parse`` ports the rules of Lichtblick's ``parseJsonSchema``
(lichtblick-suite/lichtblick, packages/mcap-support/src/parseJsonSchema.ts): where it throws, the port raises.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jsonschema
import msgspec
import msgspec.inspect as mi
import pytest
from hypothesis import HealthCheck, given, settings

from eventlog.files.codec import decode, encode_json
from eventlog.files.reader import LogReader
from schemas import SCHEMAS, Event, json_schema
from tests.test_schemas import strategy

RECORDINGS = Path(__file__).resolve().parents[1] / "recordings"
SAMPLES_PER_TOPIC = 20


class Unreadable(ValueError):
    """A schema Lichtblick's parser throws on."""


def _entries(schema: dict[str, Any], where: str) -> list[tuple[str, dict[str, Any]]]:
    if schema.get("type") != "object":
        raise Unreadable(f'Expected "type": "object" for schema {where}, got {schema.get("type")!r}')
    if not isinstance(schema.get("properties"), dict):
        raise Unreadable(f"{where}: no properties (Object.entries of undefined)")
    return list(schema["properties"].items())


def lichtblick_parse(schema: dict[str, Any], type_name: str) -> dict[str, list[tuple[str, str, bool]]]:
    """The datatypes Lichtblick reads from ``schema``: type name -> (field, type, is array) per field."""
    datatypes: dict[str, list[tuple[str, str, bool]]] = {}

    def add(node: dict[str, Any], name: str, path: str) -> None:
        fields: list[tuple[str, str, bool]] = []
        for field, sub in _entries(node, name):
            where = f"{path}{field}"
            if isinstance(sub.get("oneOf"), list):
                if not all(isinstance(alt.get("const"), (int, float)) and not isinstance(alt.get("const"), bool)
                           for alt in sub["oneOf"]):
                    raise Unreadable(f"Unsupported type for {where}: oneOf alternatives must have number values")
                fields += [(alt.get("title"), "uint32", False) for alt in sub["oneOf"]] + [(field, "uint32", False)]
                continue
            kind = sub.get("type")
            if kind == "boolean":
                fields.append((field, "bool", False))
            elif kind == "string":
                if sub.get("contentEncoding") not in (None, "base64"):
                    raise Unreadable(f"Unsupported contentEncoding {sub['contentEncoding']!r} in {where}")
                fields.append((field, "uint8" if "contentEncoding" in sub else "string", "contentEncoding" in sub))
            elif kind in ("number", "integer"):
                fields.append((field, "float64", False))
            elif kind == "object":
                add(sub, f"{name}.{field}", f"{where}.")
                fields.append((field, f"{name}.{field}", False))
            elif kind == "array":
                fields.append(array(sub["items"], field, name, where))
            else:
                raise Unreadable(f"Unsupported type {kind!r} for {where}")
        datatypes[name] = fields

    def array(items: dict[str, Any], field: str, name: str, where: str) -> tuple[str, str, bool]:
        kind = items.get("type")
        if kind == "string" and items.get("contentEncoding") is not None:
            raise Unreadable(f"Unsupported contentEncoding {items['contentEncoding']!r} for array item {where}")
        if kind in ("boolean", "string", "number", "integer"):
            return field, {"boolean": "bool", "string": "string"}.get(kind, "float64"), True
        if kind == "object":
            add(items, f"{name}.{field}", f"{where}.")
            return field, f"{name}.{field}", True
        raise Unreadable(f"Unsupported type {kind!r} for array item {where}")

    add(schema, type_name, "")
    return datatypes


def _walk(node: Any) -> list[dict[str, Any]]:
    """Every JSON object inside ``node``, itself included."""
    if isinstance(node, list):
        return [d for item in node for d in _walk(item)]
    if not isinstance(node, dict):
        return []
    return [node] + [d for value in node.values() for d in _walk(value)]


def _validator(event_type: type[Event]) -> jsonschema.Draft202012Validator:
    schema = json_schema(event_type)
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_lichtblick_reads_every_registered_schema(name: str) -> None:
    datatypes = lichtblick_parse(json_schema(SCHEMAS[name]), name)
    fields = {f.encode_name for f in mi.type_info(SCHEMAS[name]).fields}
    assert {field for field, _, _ in datatypes[name]} == fields


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_no_schema_has_a_reference_a_null_or_an_untyped_enum(name: str) -> None:
    schema = json_schema(SCHEMAS[name])
    assert schema["type"] == "object"
    for node in _walk(schema):
        assert not {"$ref", "$defs", "anyOf", "oneOf"} & node.keys(), node
        assert node.get("type") != "null" and not isinstance(node.get("type"), list), node
        if "enum" in node:
            assert node["type"] in ("string", "integer") and node["enum"], node


def test_the_port_refuses_what_lichtblick_refuses() -> None:
    grasp = SCHEMAS["eventlog.LaserGrasp"]
    with pytest.raises(Unreadable, match='Expected "type": "object"'):
        lichtblick_parse(msgspec.json.schema(grasp), "root $ref")
    for field in ({"enum": ["a"]}, {"anyOf": [{"type": "number"}, {"type": "null"}]}, {"type": ["number", "null"]},
                  {"type": "array", "items": {"type": "array", "items": {"type": "number"}}},
                  {"type": "object", "additionalProperties": {"type": "integer"}},
                  {"oneOf": [{"const": "a"}]}, {"type": "string", "contentEncoding": "base32"}):
        with pytest.raises(Unreadable):
            lichtblick_parse({"type": "object", "properties": {"f": field}}, "bad")


def test_a_nullable_field_without_an_absent_default_has_no_schema() -> None:
    class Nullable(msgspec.Struct):
        value: float | None = None

    class Mixed(msgspec.Struct):
        value: int | str

    for struct in (Nullable, Mixed):
        with pytest.raises(TypeError, match=f"{struct.__name__}.value"):
            json_schema(struct)


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_every_event_encoded_matches_its_schema(name: str) -> None:
    validator = _validator(SCHEMAS[name])

    @settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(strategy(mi.type_info(SCHEMAS[name])))
    def matches(event: Event) -> None:
        validator.validate(msgspec.json.decode(encode_json(event)))

    matches()


@pytest.mark.parametrize("recording", sorted(p.name for p in RECORDINGS.glob("*.mcap")))
def test_the_golden_events_match_their_schemas(recording: str) -> None:
    seen: dict[str, int] = {}
    validators: dict[str, jsonschema.Draft202012Validator] = {}
    with LogReader(RECORDINGS / recording) as reader:
        for message in reader.messages(raw=True):
            if message.schema not in SCHEMAS or seen.get(message.topic, 0) >= SAMPLES_PER_TOPIC:
                continue
            seen[message.topic] = seen.get(message.topic, 0) + 1
            if message.schema not in validators:
                validators[message.schema] = _validator(SCHEMAS[message.schema])
            event = decode(message.schema, message.data, message.encoding, message.sequence)
            validators[message.schema].validate(msgspec.json.decode(encode_json(event)))
    assert seen and all(n > 0 for n in seen.values())
