"""Diff: two logs or results files compared topic by topic, numbers within a tolerance.

For each topic: message counts, schema changes, the first differing message (seq and field path),
and the largest absolute and relative difference of every numeric field.
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec

from eventlog.files.codec import decodable, decode
from eventlog.files.reader import LogMessage, LogReader

_plain = msgspec.json.Decoder()


@dataclass
class FieldDiff:
    max_abs: float = 0.0
    max_rel: float = 0.0


@dataclass
class TopicDiff:
    topic: str
    count_a: int = 0
    count_b: int = 0
    schema_a: str = ""
    schema_b: str = ""
    schema_changed: bool = False
    differing: int = 0
    """Messages that differ beyond the tolerance."""
    first: dict[str, Any] | None = None
    """The first difference: seq, field path, value in A, value in B."""
    fields: dict[str, FieldDiff] = field(default_factory=dict)

    @property
    def same(self) -> bool:
        return not self.schema_changed and self.count_a == self.count_b and self.differing == 0


@dataclass(frozen=True)
class Tolerance:
    rtol: float = 0.0
    atol: float = 0.0

    def close(self, a: float, b: float) -> bool:
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return abs(a - b) <= self.atol + self.rtol * abs(b)


def diff_logs(path_a: str | Path, path_b: str | Path, *, topics: Sequence[str] | None = None,
              tolerance: Tolerance = Tolerance()) -> list[TopicDiff]:
    """Compare two files in one pass over each; one ``TopicDiff`` per topic found in either, sorted by topic.

    Both files are read once, in log-time order, side by side: the n-th message of a topic in A is
    compared with the n-th of that topic in B as soon as both have been read, so what is held in
    memory is only how far one file's topic runs ahead of the other's.
    """
    with LogReader(path_a) as a, LogReader(path_b) as b:
        schemas_a, schemas_b = _schemas(a), _schemas(b)
        names = sorted(set(schemas_a) | set(schemas_b))
        if topics:
            names = [t for t in names if t in set(topics)]
        diffs = {}
        for topic in names:
            d = TopicDiff(topic, schema_a=schemas_a.get(topic, ("", b""))[0],
                          schema_b=schemas_b.get(topic, ("", b""))[0])
            d.schema_changed = topic in schemas_a and topic in schemas_b and schemas_a[topic] != schemas_b[topic]
            diffs[topic] = d
        both = {t for t in names if t in schemas_a and t in schemas_b}
        waiting: dict[tuple[str, bool], deque[LogMessage]] = {}
        stream_a = a.messages([t for t in names if t in schemas_a], raw=True)
        stream_b = b.messages([t for t in names if t in schemas_b], raw=True)
        for in_a, m in heapq.merge(((True, m) for m in stream_a), ((False, m) for m in stream_b),
                                   key=lambda pair: pair[1].log_time):
            d = diffs[m.topic]
            if in_a:
                d.count_a += 1
            else:
                d.count_b += 1
            if m.topic not in both:
                continue
            other = waiting.get((m.topic, not in_a))
            if other:
                ma, mb = (m, other.popleft()) if in_a else (other.popleft(), m)
                _compare(d, ma, mb, tolerance)
            else:
                waiting.setdefault((m.topic, in_a), deque()).append(m)
        return list(diffs.values())


def _schemas(reader: LogReader) -> dict[str, tuple[str, bytes]]:
    contents = reader.contents
    found = {}
    for channel in contents.channels.values():
        schema = contents.schemas.get(channel.schema_id)
        found[channel.topic] = (schema.name, schema.data) if schema else ("", b"")
    return found


def _compare(d: TopicDiff, ma: LogMessage, mb: LogMessage, tol: Tolerance) -> None:
    """Compare the n-th message of a topic in A with the n-th in B."""
    if ma.data == mb.data and ma.log_time == mb.log_time:
        return
    first = None
    for path, va, vb in _differences(_content(ma), _content(mb), "", d.fields, tol):
        first = first or (path, va, vb)
    if first is not None:
        d.differing += 1
        if d.first is None:
            d.first = {"seq": ma.sequence, "log_time": ma.log_time,
                       "field": first[0].removeprefix("message.") or "(message)",
                       "a": _short(first[1]), "b": _short(first[2])}


def _content(m: LogMessage) -> Any:
    """A message as plain data: its JSON or Foxglove protobuf decoded (bytes fields as base64 text), plus its
    log time."""
    if m.encoding == "json":
        try:
            return {"log_time": m.log_time, "message": _plain.decode(m.data)}
        except (msgspec.DecodeError, RecursionError):  # deep nesting overflows msgspec: compare the bytes
            pass
    elif decodable(m.schema, m.encoding):
        try:
            return {"log_time": m.log_time, "message": msgspec.to_builtins(decode(m.schema, m.data, m.encoding,
                                                                                    m.sequence))}
        except ValueError:
            pass
    return {"log_time": m.log_time, "message": m.data.hex()}


def _differences(a: Any, b: Any, path: str, fields: dict[str, FieldDiff],
                 tol: Tolerance) -> Iterator[tuple[str, Any, Any]]:
    """Every leaf where ``a`` and ``b`` differ beyond ``tol``; numeric leaves update ``fields``."""
    if _is_number(a) and _is_number(b):
        stats = fields.setdefault(_field_name(path), FieldDiff())
        delta = abs(float(a) - float(b))
        if not math.isnan(delta):
            stats.max_abs = max(stats.max_abs, delta)
            if b != 0:
                stats.max_rel = max(stats.max_rel, delta / abs(float(b)))
        if not tol.close(float(a), float(b)):
            yield path, a, b
    elif isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            sub = f"{path}.{key}" if path else key
            if key not in a or key not in b:
                yield sub, a.get(key), b.get(key)
            else:
                yield from _differences(a[key], b[key], sub, fields, tol)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{path}.length", len(a), len(b)
        for i, (x, y) in enumerate(zip(a, b)):
            yield from _differences(x, y, f"{path}[{i}]", fields, tol)
    elif a != b:
        yield path, a, b


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _field_name(path: str) -> str:
    """``message.points[3].x`` -> ``message.points[].x``: one statistic per field, not per element."""
    out, depth = [], 0
    for ch in path:
        if ch == "[":
            depth += 1
            out.append("[]")
        elif ch == "]":
            depth -= 1
        elif depth == 0:
            out.append(ch)
    return "".join(out).removeprefix("message.")


def _short(value: Any) -> Any:
    text = repr(value)
    return value if len(text) <= 60 else text[:57] + "..."


def to_json(diffs: list[TopicDiff]) -> dict[str, Any]:
    """The diff as plain data (what ``diff --json`` prints)."""
    return {"same": all(d.same for d in diffs), "topics": [
        {"topic": d.topic, "same": d.same, "count_a": d.count_a, "count_b": d.count_b, "schema_a": d.schema_a,
         "schema_b": d.schema_b, "schema_changed": d.schema_changed, "differing_messages": d.differing,
         "first_difference": d.first,
         "fields": {k: {"max_abs": v.max_abs, "max_rel": v.max_rel} for k, v in sorted(d.fields.items())
                    if v.max_abs > 0}}
        for d in diffs]}
