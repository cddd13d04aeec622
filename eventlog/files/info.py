"""Info: what a log holds: duration, topics with counts and rates, schemas, size, metadata, losses."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from eventlog import plugins
from eventlog.files.reader import LogReader
from eventlog.files.storage import size_of
from eventlog.files.writer import RECORDER_METADATA, RECORDING_METADATA

LOSS_FIELDS = ("dropped", "gaps", "restarts", "invalid", "oversized")


def describe(path: str | Path) -> dict[str, Any]:
    """A plain-data description of the log at ``path`` (also what ``info --json`` prints)."""
    plugins.load_schemas()
    with LogReader(path, partial=True) as reader:
        contents = reader.contents
        reader.check_data_section()
        stats = contents.statistics
        start, end = (stats.message_start_time, stats.message_end_time) if stats and stats.message_count else (0, 0)
        duration = (end - start) / 1e9
        counts = stats.channel_message_counts if stats else {}
        recording = _recording_accounts([json_values(m.metadata) for m in contents.metadata
                                         if m.name == RECORDING_METADATA])
        losses = {topic: {k: v for k, v in values.items() if k in LOSS_FIELDS and v}
                  for topic, values in recording.items()}
        spans = reader.channel_spans()
        topics = []
        for channel in sorted(contents.channels.values(), key=lambda c: c.topic):
            schema = contents.schemas.get(channel.schema_id)
            count = counts.get(channel.id, 0)
            first, last = spans.get(channel.id, (start, end))  # the topic's own span (the file's when unindexed)
            topics.append({"topic": channel.topic, "schema": schema.name if schema else "",
                           "schema_encoding": schema.encoding if schema else "",
                           "message_encoding": channel.message_encoding, "messages": count,
                           "rate_hz": round((count - 1) * 1e9 / (last - first), 2) if count > 1 and last > first
                           else None,
                           "losses": losses.get(channel.topic, {}),
                           "plugin": str(plugins.SCHEMA_ORIGIN.get(schema.name, "")) if schema else ""})
        for topic in sorted(set(losses) - {t["topic"] for t in topics}):  # nothing written: all lost or invalid
            topics.append({"topic": topic, "schema": recording[topic].get("schema", ""), "schema_encoding": "",
                           "message_encoding": "", "messages": 0, "rate_hz": None, "losses": losses[topic],
                           "plugin": ""})
        for t in topics:  # whether losses at the end can be known: only when the publisher announced its last seq
            t["tail_known"] = recording.get(t["topic"], {}).get("tail_known") if t["topic"] in recording else None
        topics.sort(key=lambda t: str(t["topic"]))
        recorder = next((dict(m.metadata) for m in contents.metadata if m.name == RECORDER_METADATA), {})
        return {
            "path": str(path),
            "size_bytes": size_of(path),
            "indexed": contents.indexed,
            "cut": contents.cut,
            "messages": stats.message_count if stats else 0,
            "start_ns": start,
            "end_ns": end,
            "duration_s": duration,
            "chunks": dict(sorted(contents.chunk_compression.items())),
            "topics": topics,
            "refused": {kind: _count(recorder.get(f"refused_{kind}")) for kind in ("channels", "schemas")},
            "metadata": {m.name: dict(m.metadata) for m in contents.metadata if m.name != RECORDING_METADATA},
            "attachments": [{"name": a.name, "media_type": a.media_type, "bytes": len(a.data)}
                            for a in contents.attachments],
        }


def _recording_accounts(records: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Each topic's account over every ``recording`` record (a merged file has one of each input): losses summed,
    the first schema named, the tail known only when every record that has the topic knew it."""
    accounts: dict[str, dict[str, Any]] = {}
    for record in records:
        for topic, values in record.items():
            if not isinstance(values, dict):
                continue
            account = accounts.setdefault(topic, {"schema": values.get("schema", ""), "tail_known": True})
            for field in LOSS_FIELDS:
                value = values.get(field)
                if isinstance(value, int) and not isinstance(value, bool):
                    account[field] = account.get(field, 0) + value
            account["tail_known"] = account["tail_known"] and bool(values.get("tail_known"))
    return accounts


def json_values(values: dict[str, str]) -> dict[str, Any]:
    """A metadata record whose values are JSON texts, decoded."""
    decoded = {}
    for key, text in values.items():
        try:
            decoded[key] = json.loads(text)
        except ValueError:
            decoded[key] = text
    return decoded


def _count(text: str | None) -> int:
    """A count in a metadata record (0 when absent or not a count)."""
    return int(text) if text is not None and text.isdigit() else 0
