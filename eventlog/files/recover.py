"""Recover: rewrite a cut or damaged log, keeping every complete message before the damage."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from eventlog.files.output import atomic_output
from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter


@dataclass
class Recovered:
    messages: int
    topics: int
    metadata: int
    attachments: int
    cut: str
    """Why the input stopped being readable ("" when it was whole)."""


def recover(source: str | Path, output: str | Path, *, force: bool = False) -> Recovered:
    """Copy every readable message, channel, schema, metadata and attachment of ``source`` to ``output``."""
    with LogReader(source, partial=True) as reader, atomic_output(output, force=force, inputs=[source]) as tmp:
        writer = LogWriter(tmp)
        count = 0
        topics = set()
        for schema, channel, message in reader.in_file_order():
            channel_id = writer.channel(
                channel.topic, schema.name if schema else "", schema_encoding=schema.encoding if schema else "",
                schema_data=schema.data if schema else b"", message_encoding=channel.message_encoding,
                metadata=channel.metadata)
            writer.write_bytes(channel_id, message.data, message.log_time, message.publish_time, message.sequence)
            topics.add(channel.topic)
            count += 1
        contents = reader.contents
        for record in contents.metadata:
            writer.metadata(record.name, record.metadata)
        for a in contents.attachments:
            writer.attachment(a.name, a.data, a.media_type, a.log_time, a.create_time)
        writer.close()
    return Recovered(count, len(topics), len(contents.metadata), len(contents.attachments), contents.cut)
