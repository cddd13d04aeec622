"""The MCAP conformance suite's files, as the tests read them: real when present, rebuilt otherwise.

``../shared/mcap-conformance`` beside the checkout (or ``$EVENTLOG_MCAP_CONFORMANCE``) holds, for each variant, a
``.json`` listing the records of the file and the ``.mcap`` beside it. Here those ``.mcap`` are
Git LFS pointers, so a case whose ``.mcap`` is not MCAP is rebuilt from its listing with the
low-level ``mcap.records`` classes, in the layout of the suite's writer: the listed records in
order; with ``ch`` the schemas, channels and messages of the data section go into one
uncompressed chunk, followed (``mx``) by its message indexes; with ``pad`` every record that may
be padded gets the suite's three padding bytes inside its length (chunk contents stay unpadded).
The summary, offsets and CRCs are the listing's own, so a faithful rebuild is byte for byte the
suite's file, which ``rebuild_checks`` verifies against those CRCs and offsets.
"""

from __future__ import annotations

import json
import os
import struct
import typing
import zlib
from collections import Counter
from dataclasses import dataclass, fields
from functools import cached_property
from pathlib import Path
from typing import Any

from mcap import records as mcap_records
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, DataEnd, Footer, McapRecord, Message, MessageIndex, Schema

CONFORMANCE_DIR = Path(os.environ.get("EVENTLOG_MCAP_CONFORMANCE",
                                      Path(__file__).resolve().parents[2] / "shared" / "mcap-conformance"))
MAGIC = b"\x89MCAP0\r\n"
PADDING = b"\x01\xff\xff"
"""What the suite's writer appends inside the length of a padded record."""
UNPADDED = (Footer, Message, Chunk, DataEnd)
"""Records the suite's writer never pads (fixed layout, or their content runs to the record's end)."""
CHUNKED = (Schema, Channel, Message)
"""Data-section records that go into the chunk with ``ch``."""


def _record_types() -> dict[str, type[McapRecord]]:
    return {name: cls for name, cls in vars(mcap_records).items()
            if isinstance(cls, type) and issubclass(cls, McapRecord) and cls is not McapRecord}


RECORD_TYPES = _record_types()


def _value(kind: Any, raw: Any) -> Any:
    """A listing's field value (numbers as strings, bytes as lists of strings) as ``kind``."""
    if kind is int:
        return int(raw)
    if kind is str:
        return raw
    if kind is bytes:
        return bytes(int(b) for b in raw)
    key, value = typing.get_args(kind)
    return {_value(key, k): _value(value, v) for k, v in raw.items()}


def parse_record(entry: dict[str, Any]) -> McapRecord:
    """One ``{"type": ..., "fields": [[name, value], ...]}`` entry as its ``mcap.records`` object."""
    cls = RECORD_TYPES[entry["type"]]
    hints = typing.get_type_hints(cls)
    values = dict(entry["fields"])
    return cls(**{f.name: _value(hints[f.name], values[f.name]) for f in fields(cls)})


@dataclass(frozen=True)
class Case:
    """One conformance variant: its listing, its records and the writer features in its name."""

    listing: Path

    @property
    def name(self) -> str:
        return self.listing.stem

    @property
    def features(self) -> frozenset[str]:
        return frozenset(self.name.split("-")[1:])

    @property
    def mcap(self) -> Path:
        return self.listing.with_suffix(".mcap")

    @cached_property
    def records(self) -> tuple[McapRecord, ...]:
        return tuple(parse_record(entry) for entry in json.loads(self.listing.read_text())["records"])

    def real(self) -> bool:
        """Whether the ``.mcap`` beside the listing is the real file (not a Git LFS pointer)."""
        with open(self.mcap, "rb") as f:
            return f.read(len(MAGIC)) == MAGIC

    def data_records(self) -> list[McapRecord]:
        """The listed records of the data section (between the header and DataEnd)."""
        end = next(i for i, r in enumerate(self.records) if isinstance(r, DataEnd))
        return list(self.records[1:end])

    def of_type(self, cls: type[McapRecord]) -> list[Any]:
        return [r for r in self.data_records() if isinstance(r, cls)]

    @property
    def topics(self) -> Counter[str]:
        """Messages per topic, from the data section's channels and messages."""
        topic_of = {c.id: c.topic for c in self.of_type(Channel)}
        return Counter(topic_of[m.channel_id] for m in self.of_type(Message))


def cases(directory: Path = CONFORMANCE_DIR) -> list[Case]:
    """Every variant with a listing, sorted by name."""
    return sorted((Case(p) for p in directory.glob("*/*.json")), key=lambda c: c.name)


def record_bytes(record: McapRecord, pad: bool) -> bytes:
    """One record serialised, with the suite's padding inside its length when ``pad``."""
    builder = RecordBuilder()
    record.write(builder)
    data = builder.end()
    if not pad or isinstance(record, UNPADDED):
        return data
    return data[:1] + struct.pack("<Q", len(data) - 9 + len(PADDING)) + data[9:] + PADDING


def _chunk(records: list[McapRecord], with_indexes: bool, pad: bool) -> bytes:
    """An uncompressed chunk of ``records`` and, when ``with_indexes``, its message index records."""
    body = bytearray()
    offsets: dict[int, list[tuple[int, int]]] = {}
    for record in records:
        if isinstance(record, Message):
            offsets.setdefault(record.channel_id, []).append((record.log_time, len(body)))
        body += record_bytes(record, pad=False)
    times = [r.log_time for r in records if isinstance(r, Message)]
    chunk = Chunk(compression="", data=bytes(body), message_start_time=min(times, default=0),
                  message_end_time=max(times, default=0), uncompressed_crc=zlib.crc32(body),
                  uncompressed_size=len(body))
    out = record_bytes(chunk, pad)
    if with_indexes:
        for channel_id, entries in offsets.items():
            out += record_bytes(MessageIndex(channel_id=channel_id, records=entries), pad)
    return out


def build(case: Case) -> bytes:
    """The bytes of the file ``case`` lists, laid out as the suite's writer lays them out."""
    pad, chunked = "pad" in case.features, "ch" in case.features
    out = bytearray(MAGIC)
    pending: list[McapRecord] = []
    in_data = True
    for record in case.records:
        if in_data and chunked and isinstance(record, CHUNKED):
            pending.append(record)
            continue
        if pending:
            out += _chunk(pending, "mx" in case.features, pad)
            pending = []
        if isinstance(record, DataEnd):
            in_data = False
        out += record_bytes(record, pad)
    return bytes(out + MAGIC)


def rebuild_checks(case: Case, data: bytes) -> dict[str, tuple[int, int]]:
    """(listed, rebuilt) for each CRC and offset of the listing; all equal when the rebuild is faithful."""
    footer = case.records[-1]
    data_end = next(r for r in case.records if isinstance(r, DataEnd))
    end = data.rindex(struct.pack("<BQ", Opcode.DATA_END, 4) + struct.pack("<I", data_end.data_section_crc))
    footer_at = len(data) - len(MAGIC) - 29
    checks = {"data_section_crc": (data_end.data_section_crc, zlib.crc32(data[:end])),
              "summary_start": (footer.summary_start, end + 13 if footer.summary_start else 0)}
    summary = footer.summary_start or footer_at  # no summary: the CRC covers the footer's own fields
    checks["summary_crc"] = (footer.summary_crc, zlib.crc32(data[summary:footer_at + 25]))
    return checks


def source(case: Case, workdir: Path) -> Path:
    """The case's real ``.mcap`` when it is one, else its rebuild written into ``workdir``."""
    if case.real():
        return case.mcap
    path = workdir / f"{case.name}.mcap"
    if not path.exists():
        path.write_bytes(build(case))
    return path
