"""Rewriting logs: filter (topics, time window), merge (log-time order, schemas deduplicated), convert
(compression, chunk size). Every one keeps the inputs' metadata and attachments and reports what it kept."""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel

from eventlog.errors import EventlogError
from eventlog.files.output import atomic_output
from eventlog.files.reader import LogMessage, LogReader
from eventlog.files.writer import CHUNK_BYTES, RECORDING_METADATA, LogWriter


@dataclass
class Rewritten:
    """What a rewrite read and kept."""

    messages_in: int = 0
    messages: int = 0
    topics: set[str] = field(default_factory=set)
    schemas: set[tuple[str, str, bytes]] = field(default_factory=set)
    metadata: int = 0
    attachments: int = 0

    def summary(self, output: Path) -> str:
        """One line: ``kept N of M messages on T topics, S schemas, D metadata, A attachments into OUT``."""
        return (f"kept {self.messages} of {self.messages_in} messages on {len(self.topics)} topics, "
                f"{len(self.schemas)} schemas, {self.metadata} metadata, {self.attachments} attachments into {output}")


def _window(reader: LogReader, start_s: float | None, end_s: float | None) -> tuple[int | None, int | None]:
    """Seconds after the first message -> log-time bounds in ns."""
    stats = reader.contents.statistics
    first = stats.message_start_time if stats and stats.message_count else 0
    return (None if start_s is None else first + int(start_s * 1e9),
            None if end_s is None else first + int(end_s * 1e9))


def rewrite(inputs: Sequence[Path], output: Path, *, topics: Iterable[str] | None = None,
            start_s: float | None = None, end_s: float | None = None, compression: str = "zstd",
            chunk_bytes: int = CHUNK_BYTES, force: bool = False) -> Rewritten:
    """Write the messages of ``inputs`` (in log-time order across them) that fall on ``topics`` and in
    ``[start_s, end_s)`` seconds after each input's first message into ``output``, with every metadata record
    and attachment of the inputs. A topic must keep one schema and encoding across inputs."""
    if start_s is not None and end_s is not None and end_s <= start_s:
        raise EventlogError(f"--end ({end_s:g} s) must come after --start ({start_s:g} s)")
    wanted = None if topics is None else set(topics)
    readers = [LogReader(path) for path in inputs]
    result = Rewritten()
    try:
        for reader in readers:
            result.messages_in += reader.contents.statistics.message_count if reader.contents.statistics else 0
        missing = sorted((wanted or set()) - {c.topic for r in readers for c in r.contents.channels.values()})
        if missing:
            raise EventlogError(f"no input has topic {missing[0]}")
        with atomic_output(output, force=force, inputs=inputs) as tmp:
            writer = LogWriter(tmp, compression=compression, chunk_bytes=chunk_bytes, overwrite=True)
            try:
                streams = [_messages(r, wanted, *_window(r, start_s, end_s)) for r in readers]
                for reader, channels, message in heapq.merge(*streams, key=lambda rm: (
                        rm[2].log_time, rm[2].topic, rm[2].sequence)):
                    _copy(writer, reader, channels[message.topic], message, result)
                for reader in readers:
                    for m in reader.contents.metadata:
                        values = m.metadata
                        if m.name == RECORDING_METADATA and wanted is not None:  # the kept topics' accounts only
                            values = {t: v for t, v in values.items() if t in wanted}
                        writer.metadata(m.name, values)
                        result.metadata += 1
                    for a in reader.contents.attachments:
                        writer.attachment(a.name, a.data, a.media_type, a.log_time, a.create_time)
                        result.attachments += 1
            finally:
                writer.close()
    finally:
        for reader in readers:
            reader.close()
    return result


def _messages(reader: LogReader, topics: set[str] | None, start_ns: int | None,
              end_ns: int | None) -> Iterator[tuple[LogReader, dict[str, Channel], LogMessage]]:
    channels = {c.topic: c for c in reader.contents.channels.values()}
    for message in reader.messages(topics, start_ns=start_ns, end_ns=end_ns, raw=True):
        yield reader, channels, message


def _copy(writer: LogWriter, reader: LogReader, channel: Channel, m: LogMessage, result: Rewritten) -> None:
    """One message into ``writer``, on a channel (and schema) like its own; identical schemas are one."""
    schema = reader.contents.schemas.get(channel.schema_id)
    key = (schema.name, schema.encoding, schema.data) if schema is not None else ("", "", b"")
    if writer.encoding(m.topic) not in (None, channel.message_encoding):
        raise EventlogError(f"topic {m.topic} is {writer.encoding(m.topic)} in one input and "
                            f"{channel.message_encoding} in {reader.path}")
    channel_id = writer.channel(m.topic, key[0], schema_encoding=key[1], schema_data=key[2],
                                message_encoding=channel.message_encoding, metadata=channel.metadata)
    writer.write_bytes(channel_id, m.data, m.log_time, m.publish_time, m.sequence)
    result.messages += 1
    result.topics.add(m.topic)
    if schema is not None:
        result.schemas.add(key)
