"""Export: a log as one table per topic (Parquet or CSV) with ``log_time`` and the events' flattened fields.

Nested structs become dotted columns (``palm_position.x``); lists stay lists (JSON text in CSV);
bytes fields (image pixels) are left out unless asked for, inline (Parquet) or as files beside the
tables. Tables are written in batches of bounded rows and bytes, so memory stays bounded.
"""

from __future__ import annotations

import base64
import json
import re
from collections.abc import Iterable, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq

from eventlog.errors import EventlogError
from eventlog.files.output import atomic_output, check_output
from eventlog.files.reader import LogMessage, LogReader
from eventlog.files.storage import local_folder, local_path

FORMATS = ("parquet", "csv")
IMAGE_MODES = ("none", "inline", "files")
BATCH_ROWS = 4096
BATCH_BYTES = 16 * 1024 * 1024
"""A topic's pending rows are written once they reach this many rows or message bytes."""
INT64_MAX = 2**63 - 1
_UNSIGNED = re.compile(r"^log_time$|stamp_ns$|(^|\.)seq$")
EMPTY = pa.schema([("log_time", pa.uint64())])
"""The table of a topic without messages."""
_PIXELS = {"mono8": (np.uint8, 1), "8UC1": (np.uint8, 1), "rgb8": (np.uint8, 3), "bgr8": (np.uint8, 3),
           "rgba8": (np.uint8, 4), "mono16": (np.uint16, 1), "16UC1": (np.uint16, 1), "32FC1": (np.float32, 1)}


def flatten(value: Any, prefix: str = "", out: dict[str, Any] | None = None) -> dict[str, Any]:
    """Nested dicts -> one dict with dotted keys; lists and leaves are kept as they are."""
    out = {} if out is None else out
    for key, item in value.items():
        name = f"{prefix}{key}"
        if isinstance(item, dict):
            flatten(item, f"{name}.", out)
        else:
            out[name] = item
    return out


def plain(value: Any) -> Any:
    """Structs as dicts of every field (those at their default too, so every row has the same columns)."""
    if isinstance(value, msgspec.Struct):
        return {name: plain(getattr(value, name)) for name in value.__struct_fields__}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def row_of(message: LogMessage, images: str = "none", image_dir: Path | None = None) -> dict[str, Any]:
    """One table row: ``log_time`` and the message's flattened fields, bytes fields as ``images`` says."""
    event = message.event
    if event is None:  # an encoding this reader does not decode: the payload itself, whatever ``images`` says
        return {"log_time": message.log_time, "data": message.data}
    content = plain(event)
    if not isinstance(content, dict):
        content = {"value": content}
    row = {"log_time": message.log_time}
    for key, value in flatten(content).items():
        if isinstance(value, (bytes, bytearray)):
            if images == "none":
                continue
            if images == "files":
                value = _write_blob(image_dir, message, key, bytes(value))
        row[key] = value
    return row


def _write_blob(folder: Path | None, message: LogMessage, key: str, data: bytes) -> str:
    assert folder is not None
    name = f"{table_name(message.topic)}/{message.log_time}-{message.sequence}.{key}.bin"
    (folder / name).parent.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(data)
    return name


def table_name(topic: str) -> str:
    """A topic's file stem: ``eventlog/laser/sample`` -> ``eventlog.laser.sample``."""
    return topic.strip("/").replace("/", ".") or "_"


def table_of(messages: Iterable[LogMessage], *, images: bool = False) -> pa.Table:
    """The messages of one topic as one Arrow table (in memory)."""
    rows = [row_of(m, "inline" if images else "none") for m in messages]
    return pa.Table.from_pylist(rows, schema=schema_of(rows)) if rows else EMPTY.empty_table()


def schema_of(rows: Sequence[dict[str, Any]]) -> pa.Schema:
    """The columns of the first row, typed from every row as Arrow infers them, except integers: uint64 for
    MCAP's unsigned stamps and sequence numbers (``log_time``, ``*stamp_ns``, ``*seq``) unless one is negative,
    and for any column with a value past int64; int64 otherwise."""
    fields = []
    for key in rows[0]:
        values = [row.get(key) for row in rows]
        given = [v for v in values if v is not None]
        if given and all(type(v) is int for v in given):
            unsigned = min(given) >= 0 and (_UNSIGNED.search(key) is not None or max(given) > INT64_MAX)
            fields.append(pa.field(key, pa.uint64() if unsigned else pa.int64()))
        else:
            fields.append(pa.field(key, pa.array(values).type))
    return pa.schema(fields)


def image_array(event: Any, topic: str) -> np.ndarray:
    """The pixels of a ``foxglove.RawImage`` as a height x width (x channels) array."""
    encoding = getattr(event, "encoding", None)
    if encoding not in _PIXELS:
        raise EventlogError(f"{topic}: not a raw image of a known encoding ({encoding!r})")
    dtype, channels = _PIXELS[encoding]
    row_bytes = event.width * channels * np.dtype(dtype).itemsize
    if event.step < row_bytes or len(event.data) < event.step * event.height:
        raise EventlogError(f"{topic}: image {event.header.seq} holds fewer bytes than its size says")
    rows = np.frombuffer(event.data, np.uint8)[:event.step * event.height].reshape(event.height, event.step)
    pixels = rows[:, :row_bytes].copy().view(dtype)
    return pixels.reshape(event.height, event.width, channels) if channels > 1 else pixels


@dataclass
class _Table:
    """One topic's output: its writer, once the first batch fixed the columns, and the rows pending."""

    path: Path
    fmt: str
    rows: list[dict[str, Any]] = field(default_factory=list)
    pending_bytes: int = 0
    written: int = 0
    writer: Any = None
    schema: pa.Schema | None = None

    def add(self, row: dict[str, Any], size: int) -> None:
        self.rows.append(row)
        self.pending_bytes += size
        if len(self.rows) >= BATCH_ROWS or self.pending_bytes >= BATCH_BYTES:
            self.flush()

    def flush(self) -> None:
        if not self.rows:
            return
        rows = [_csv_cells(r) for r in self.rows] if self.fmt == "csv" else self.rows
        name = self.path.name.removeprefix('.').removesuffix('.partial')
        try:
            batch = pa.Table.from_pylist(rows, schema=self.schema or schema_of(rows))
        except (pa.ArrowInvalid, pa.ArrowTypeError, KeyError) as e:
            raise EventlogError(f"{name}: the fields' types change between messages ({e})") from None
        except OverflowError as e:
            raise EventlogError(f"{name}: an integer field does not fit its column (int64 or uint64, fixed by the "
                                f"first {BATCH_ROWS} messages): {e}") from None
        if self.writer is None:
            self._open(batch.schema)
        self.writer.write_table(batch)
        self.written += len(self.rows)
        self.rows, self.pending_bytes = [], 0

    def close(self) -> None:
        self.flush()
        if self.writer is None:  # a topic without messages still gets its (empty) table
            self._open(EMPTY)
        self.writer.close()

    def _open(self, schema: pa.Schema) -> None:
        self.schema = schema
        self.writer = pq.ParquetWriter(self.path, schema) if self.fmt == "parquet" else pa_csv.CSVWriter(self.path,
                                                                                                         schema)


def _csv_cells(row: dict[str, Any]) -> dict[str, Any]:
    """CSV has no lists nor binary cells: lists and dicts as JSON, bytes (a payload not decoded) as base64."""
    return {k: json.dumps(v) if isinstance(v, (list, dict)) else
            base64.b64encode(v).decode() if isinstance(v, (bytes, bytearray)) else v for k, v in row.items()}


@dataclass(frozen=True)
class Exported:
    """One table written: its topic, file and row count."""

    topic: str
    path: str
    rows: int


def export(source: str | Path, folder: str | Path, *, fmt: str = "parquet", topics: Sequence[str] | str | None = None,
           images: str = "none", force: bool = False) -> list[Exported]:
    """Write one table per topic of ``source`` (or of ``topics``: a list, or one topic) into ``folder`` (created if
    missing); return what was written."""
    topics = [topics] if isinstance(topics, str) else topics
    if fmt not in FORMATS:
        raise EventlogError(f"--format must be one of {', '.join(FORMATS)}, not {fmt!r}")
    if images not in IMAGE_MODES:
        raise EventlogError(f"--images must be one of {', '.join(IMAGE_MODES)}, not {images!r}")
    if fmt == "csv" and images == "inline":
        raise EventlogError("--images inline needs --format parquet (CSV has no binary cells); use --images files")
    if local_path(folder) is None:
        with local_folder(folder, force=force) as local:
            return [Exported(e.topic, f"{str(folder).rstrip('/')}/{Path(e.path).name}", e.rows)
                    for e in export(source, local, fmt=fmt, topics=topics, images=images)]
    folder = local_path(folder) or Path(folder)
    with LogReader(source) as reader:
        available = sorted({c.topic for c in reader.contents.channels.values()})
        unknown = sorted(set(topics or ()) - set(available))
        if unknown:
            raise EventlogError(f"{source}: no topic {', '.join(unknown)} (topics: {', '.join(available)})")
        if folder.exists() and not folder.is_dir():
            raise EventlogError(f"{folder}: is not a directory")
        if not folder.parent.exists():
            raise EventlogError(f"{folder.parent}: no such directory")
        chosen = list(topics) if topics else available
        by_name: dict[str, list[str]] = {}
        for t in chosen:
            by_name.setdefault(table_name(t), []).append(t)
        shared = [names for names in by_name.values() if len(names) > 1]
        if shared:
            raise EventlogError(f"{source}: topics {' and '.join(map(repr, shared[0]))} make one table name "
                                f"({table_name(shared[0][0])}): export them to separate folders with --topics")
        folder.mkdir(exist_ok=True)
        targets = {t: check_output(folder / f"{table_name(t)}.{fmt}", force=force, inputs=[source]) for t in chosen}
        with ExitStack() as stack:  # every table appears whole at the end, or none does
            tables = {t: _Table(stack.enter_context(atomic_output(path, force=force)), fmt)
                      for t, path in targets.items()}
            for message in reader.messages(chosen):
                tables[message.topic].add(row_of(message, images, folder), len(message.data))
            for table in tables.values():
                table.close()
        return [Exported(t, str(targets[t]), table.written) for t, table in tables.items()]

