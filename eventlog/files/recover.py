"""Recover: rewrite a cut or damaged log, keeping every complete message before the damage.

A linear scan stops at the first damaged record. When the file still has a summary its CRC vouches
for, the index-guided read may reach further (past one bad record, into every chunk the index
lists): recover then keeps what the index reads, so it never keeps less than the other verbs read.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from mcap.records import Channel, Schema

from eventlog.files.output import atomic_output
from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter

_Row = tuple[Schema | None, Channel, int, int, int, bytes]
"""(schema, channel, log_time, sequence, publish_time, data)."""


@dataclass
class Recovered:
    messages: int
    topics: int
    metadata: int
    attachments: int
    cut: str
    """Why the input stopped being readable ("" when it was whole)."""


def _linear(reader: LogReader) -> Iterator[_Row]:
    for schema, channel, m in reader.in_file_order():
        yield schema, channel, m.log_time, m.sequence, m.publish_time, m.data


def _copy(reader: LogReader, rows: Iterator[_Row], path: Path) -> tuple[int, set[str]]:
    """Write ``rows``, then the metadata and attachments of ``reader``, into a new log at ``path``."""
    with LogWriter(path) as writer:
        count, topics = 0, set()
        for schema, channel, log_time, sequence, publish_time, data in rows:
            channel_id = writer.channel(
                channel.topic, schema.name if schema else "", schema_encoding=schema.encoding if schema else "",
                schema_data=schema.data if schema else b"", message_encoding=channel.message_encoding,
                metadata=channel.metadata)
            writer.write_bytes(channel_id, data, log_time, publish_time, sequence)
            topics.add(channel.topic)
            count += 1
        for record in reader.contents.metadata:
            writer.metadata(record.name, record.metadata)
        for a in reader.contents.attachments:
            writer.attachment(a.name, a.data, a.media_type, a.log_time, a.create_time)
    return count, topics


def recover(source: str | Path, output: str | Path, *, force: bool = False) -> Recovered:
    """Copy every readable message, channel, schema, metadata and attachment of ``source`` to ``output``."""
    with LogReader(source, partial=True) as reader, atomic_output(output, force=force, inputs=[source]) as tmp:
        count, topics = _copy(reader, _linear(reader), tmp)
        cut = reader.contents.cut
        if cut and reader.indexed:
            with LogReader(source, partial=True) as indexed:
                reached = sum(1 for _ in indexed.messages(raw=True))
                if reached > count:
                    count, topics = _copy(indexed, indexed.index_rows(), tmp)
                    cut = f"read by its index, past a linear scan that stopped: {cut}"
        contents = reader.contents
    return Recovered(count, len(topics), len(contents.metadata), len(contents.attachments), cut)
