"""JSON Schemas of the Structs in the form Foxglove's parser reads (Lichtblick's ``parseJsonSchema``).

An object at the root with every nested Struct inlined (no ``$ref``/``$defs``), a ``"type"`` on every
enum, no nullable field: a field that may be None must default to None in a Struct that omits
defaults, so None is absent from the JSON rather than null. ``required`` lists the fields always
present on the wire: all of them unless the Struct omits defaults.
"""

from __future__ import annotations

import inspect
from typing import Any

import msgspec
import msgspec.inspect as mi

_BOUNDS = {"ge": "minimum", "le": "maximum", "gt": "exclusiveMinimum", "lt": "exclusiveMaximum"}
_LENGTHS = {"min_length": "minLength", "max_length": "maxLength"}
_SCALARS = {mi.IntType: "integer", mi.FloatType: "number", mi.BoolType: "boolean", mi.StrType: "string"}


def json_schema(struct_type: type[msgspec.Struct]) -> dict[str, Any]:
    """The JSON Schema of a Struct, its nested Structs inlined."""
    info = mi.type_info(struct_type)
    if not isinstance(info, mi.StructType):
        raise TypeError(f"{struct_type!r} is not a msgspec Struct")
    return _struct(info)


def _struct(info: mi.StructType) -> dict[str, Any]:
    omits = info.cls.__struct_config__.omit_defaults
    properties: dict[str, Any] = {}
    required: list[str] = []
    for field in info.fields:
        where = f"{info.cls.__name__}.{field.name}"
        schema = _field(field, where, omits)
        if omits and field.default not in (msgspec.NODEFAULT, None):
            schema["default"] = msgspec.to_builtins(field.default)  # what an absent field means
        properties[field.encode_name] = schema
        if field.required or not omits:
            required.append(field.encode_name)
    schema = {"type": "object", "title": info.cls.__name__, "properties": properties, "required": required}
    if info.cls.__doc__:
        schema["description"] = inspect.cleandoc(info.cls.__doc__)
    if info.forbid_unknown_fields:
        schema["additionalProperties"] = False
    return schema


def _field(field: mi.Field, where: str, omits: bool) -> dict[str, Any]:
    kind = field.type
    if isinstance(kind, mi.UnionType) and any(isinstance(t, mi.NoneType) for t in kind.types):
        if not (omits and field.default is None):
            raise TypeError(f"{where} may be null, which Foxglove cannot read: give it the default None "
                            "in a Struct with omit_defaults=True so that None is left out")
        rest = tuple(t for t in kind.types if not isinstance(t, mi.NoneType))
        kind = rest[0] if len(rest) == 1 else mi.UnionType(rest)
    return _type(kind, where)


def _type(kind: mi.Type, where: str) -> dict[str, Any]:
    if isinstance(kind, mi.StructType):
        return _struct(kind)
    if type(kind) in _SCALARS:
        names = _BOUNDS if isinstance(kind, (mi.IntType, mi.FloatType)) else _LENGTHS if isinstance(kind, mi.StrType) \
            else {}
        return {"type": _SCALARS[type(kind)], **{key: getattr(kind, attr) for attr, key in names.items()
                                                 if getattr(kind, attr, None) is not None}}
    if isinstance(kind, mi.BytesType):
        return {"type": "string", "contentEncoding": "base64"}
    if isinstance(kind, (mi.LiteralType, mi.UnionType)):
        return _enum(kind, where)
    if isinstance(kind, mi.ListType):
        return {"type": "array", "items": _type(kind.item_type, where)}
    if isinstance(kind, mi.DictType):
        return {"type": "object", "properties": {}, "additionalProperties": _type(kind.value_type, where)}
    raise TypeError(f"{where}: no Foxglove JSON Schema for {kind!r}")


def _enum(kind: mi.LiteralType | mi.UnionType, where: str) -> dict[str, Any]:
    """A Literal, or a union of Literals, as one typed enum."""
    members = kind.types if isinstance(kind, mi.UnionType) else (kind,)
    if not all(isinstance(m, mi.LiteralType) for m in members):
        raise TypeError(f"{where}: a union other than of Literals has no Foxglove JSON Schema")
    values = [v for m in members if isinstance(m, mi.LiteralType) for v in m.values]
    types = {"string" if isinstance(v, str) else "integer" for v in values}
    if len(types) != 1:
        raise TypeError(f"{where}: a Literal mixing strings and integers has no Foxglove JSON Schema")
    return {"type": types.pop(), "enum": sorted(values)}
