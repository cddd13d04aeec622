"""Recover: rewrite a cut or damaged log, keeping every message of every chunk that is whole.

The messages are read as ``LogReader(partial=True)`` reads them: by the index when the summary's CRC
vouches for it (past any damage between the chunks it lists), else by a scan that skips a damaged
chunk or stretch and resumes at the next chunk that passes its checks. What was skipped is counted.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from mcap.records import Channel, Schema

from eventlog.files.chunks import chunk_limit_mb
from eventlog.files.output import atomic_output
from eventlog.files.reader import LogReader
from eventlog.files.writer import RECORDING_METADATA, LogWriter

_Row = tuple[Schema | None, Channel, int, int, int, bytes]
"""(schema, channel, log_time, sequence, publish_time, data)."""


@dataclass
class Recovered:
    messages: int
    topics: int
    metadata: int
    attachments: int
    cut: str
    """The first damage met ("" when the input was whole)."""
    skipped_chunks: int = 0
    skipped_bytes: int = 0
    """Bytes of the data section left out: damaged chunks and stretches, a cut tail."""
    lost: int | None = None
    """Messages the input's statistics count that were not recovered, None when it has none to trust."""
    orphans: int = 0
    """Messages of whole chunks left out: their channel was defined only in a damaged part (topic unknown)."""
    adopted: tuple[str, ...] = ()
    """Topics known only from a damaged summary's record, their defining chunk being damaged."""
    over_limit: int = 0
    """Of the skipped chunks, those that declare more than ``--max-chunk-mb`` (not read: whole or not)."""

    def summary(self, output: str | Path) -> str:
        """The one line ``eventlog recover`` prints."""
        line = (f"recovered {self.messages} messages on {self.topics} topics, {self.metadata} metadata, "
                f"{self.attachments} attachments into {output}")
        if not self.cut:
            return line + " (input was whole)"
        damaged = self.skipped_chunks - self.over_limit
        skipped = [f"{damaged} damaged chunk{'s' * (damaged != 1)}"] if damaged else []
        skipped += [f"{self.over_limit} chunk{'s' * (self.over_limit != 1)} over the limit of {chunk_limit_mb():g} "
                    "MB uncompressed, whole or not (eventlog --max-chunk-mb raises it)"] if self.over_limit else []
        skipped += [f"{self.skipped_bytes} bytes"] if self.skipped_bytes else []
        skipped += [f"{self.lost} messages lost"] if self.lost else []
        skipped += [f"{self.orphans} messages whose channel only a damaged chunk defined"] if self.orphans else []
        adopted = f"; topics known only from the damaged summary: {', '.join(self.adopted)}" if self.adopted else ""
        return line + f" ({self.cut})" + (f"; skipped {', '.join(skipped)}" if skipped else "") + adopted


def _copy(reader: LogReader, rows: Iterator[_Row], path: Path) -> tuple[int, set[str]]:
    """Write ``rows``, then the metadata and attachments of ``reader``, into a new log at ``path``."""
    with LogWriter(path, overwrite=True) as writer:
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
        if reader.contents.cut and all(m.name != RECORDING_METADATA for m in reader.contents.metadata):
            # a recorder killed before it wrote its accounting: what it lost past the cut is not known
            writer.metadata(RECORDING_METADATA, {t: json.dumps({"tail_known": False}) for t in sorted(topics)})
        for a in reader.contents.attachments:
            writer.attachment(a.name, a.data, a.media_type, a.log_time, a.create_time)
    return count, topics


def recover(source: str | Path, output: str | Path, *, force: bool = False) -> Recovered:
    """Copy every readable message, channel, schema, metadata and attachment of ``source`` to ``output``."""
    with LogReader(source, partial=True) as reader, atomic_output(output, force=force, inputs=[source]) as tmp:
        count, topics = _copy(reader, reader.rows(), tmp)
        contents = reader.contents
        cut = contents.cut
        if reader.indexed and not cut:
            damage = reader.data_section_damage()
            cut = f"read by its index, past damage in the data section: {damage}" if damage else ""
        statistics = reader.summary.statistics if reader.indexed and reader.summary else None
        lost = None if statistics is None else statistics.message_count - count
    return Recovered(count, len(topics), len(contents.metadata), len(contents.attachments), cut,
                     contents.skipped_chunks, contents.skipped_bytes, lost, contents.orphans,
                     tuple(sorted(contents.adopted)), contents.over_limit)
