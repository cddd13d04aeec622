"""An MCAP writer that takes messages in batches and compresses chunks on worker threads.

It writes the same bytes as ``mcap.Writer`` with every index, the summary, summary offsets and CRCs on
(the tests compare both byte for byte), but for DataEnd's data-section CRC, which mcap.Writer leaves at 0
and this one computes (a running CRC-32 of every byte before DataEnd): the same records in the same order, a
chunk closed once its records pass ``chunk_size``. What differs is the cost: a message is one ``struct`` call
into the chunk's ``bytearray``, its index entries are lists extended per batch, and the message indexes are packed by
numpy when the chunk closes. With a ``CompressionPool`` a closed chunk is compressed while the next fills;
chunks reach the file in the order they were closed, whole, so a cut file still ends at a record boundary.
"""

from __future__ import annotations

import struct
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import IO

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

from eventlog.files.compress import COMPRESSORS, CompressionPool, compress_and_check
from eventlog.files.crc import crc32
from eventlog.files.size import CHUNK_OVERHEAD, compressed_bound

_MESSAGE = struct.Struct("<BQHIQQ")
"""A message record's opcode, length, channel id, sequence, log time and publish time."""
MESSAGE_HEAD = _MESSAGE.size
_MESSAGE_FIELDS = MESSAGE_HEAD - 9
_CHUNK_HEAD = struct.Struct("<BQQQQI")
_INDEX_HEAD = struct.Struct("<BQHI")
_SEQUENCE_MASK = 0xFFFFFFFF


@dataclass
class _OpenChunk:
    """The records of the chunk being filled and its message index entries per channel (first message first)."""

    records: bytearray = field(default_factory=bytearray)
    times: dict[int, list[int]] = field(default_factory=dict)
    offsets: dict[int, list[int]] = field(default_factory=dict)
    messages: int = 0
    start: int = 0
    end: int = 0


@dataclass(frozen=True)
class _ClosedChunk:
    """What writing a compressed chunk needs besides its data."""

    start: int
    end: int
    indexes: list[tuple[int, bytes]]
    """(channel id, message index record) per channel, in the chunk's order."""
    bound: int
    """The most bytes the chunk and its indexes take once written (compressed at worst to ``compressed_bound``)."""


class McapWriter:
    """Writes an MCAP stream: chunked, every index, statistics, summary offsets, CRCs (mcap.Writer's ``ALL``)."""

    def __init__(self, stream: IO[bytes], *, chunk_size: int, compression: str,
                 pool: CompressionPool[_ClosedChunk] | None = None):
        self._stream = stream
        self._chunk_size = chunk_size
        self._compression = compression
        self._compress = COMPRESSORS[compression]
        self._pool = pool
        self.position = stream.tell()
        """Bytes written to the stream so far (the next record's offset)."""
        self._chunk = _OpenChunk()
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._channel_counts: defaultdict[int, int] = defaultdict(int)
        self.message_count = 0
        self._start_time = 0
        self._end_time = 0
        self._counts = {"attachments": 0, "metadata": 0, "chunks": 0}
        self._data_crc = 0
        """The CRC-32 of every byte written so far (the data section's until DataEnd)."""
        self.queued_bound = 0
        """The most bytes the chunks closed but not yet written (still compressing) add to the stream."""

    def _write(self, data: bytes | bytearray) -> None:
        self._stream.write(data)
        self._data_crc = crc32(data, self._data_crc)
        self.position += len(data)

    def _write_record(self, record: Header | Metadata | Attachment | DataEnd | Footer) -> int:
        """Write one record straight to the stream; returns its length."""
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._write(data)
        return len(data)

    def start(self, profile: str, library: str) -> None:
        self._write(MCAP0_MAGIC)
        self._write_record(Header(profile, library))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas[schema.id] = schema
        self._add_record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str] | None = None) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata=dict(metadata or {}))
        self._channels[channel.id] = channel
        self._add_record(channel)
        return channel.id

    def _add_record(self, record: Schema | Channel) -> None:
        builder = RecordBuilder()
        record.write(builder)
        self._chunk.records += builder.end()
        if len(self._chunk.records) > self._chunk_size:
            self._close_chunk()

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        """Add one message (``add_messages`` of one, without its batch set-up)."""
        chunk = self._chunk
        offset = len(chunk.records)
        chunk.records += _MESSAGE.pack(5, len(data) + _MESSAGE_FIELDS, channel_id, sequence & _SEQUENCE_MASK, log_time,
                                       publish_time)
        chunk.records += data
        self._stamp(chunk, log_time, log_time, 1)
        self._index(chunk, channel_id, (log_time,), (offset,))
        if len(chunk.records) > self._chunk_size:
            self._close_chunk()

    def add_messages(self, channels: list[int], datas: Sequence[bytes], log_times: Sequence[int],
                     publish_times: Sequence[int], sequences: Sequence[int]) -> None:
        """Add messages in this order (parallel sequences); a chunk closes after the message that takes its
        records past ``chunk_size``, as mcap.Writer's does."""
        total = len(datas)
        ends = np.zeros(total + 1, np.int64)
        np.cumsum(np.fromiter(map(len, datas), np.int64, total) + MESSAGE_HEAD, out=ends[1:])
        done = 0
        while done < total:
            chunk = self._chunk
            base = len(chunk.records) - int(ends[done])  # a message's offset in the chunk is base + ends[i]
            # the first message whose record ends past the chunk size closes the chunk
            stop = min(max(int(np.searchsorted(ends, self._chunk_size - base, side="right")), done + 1), total)
            self._append(chunk, channels[done:stop], datas[done:stop], log_times[done:stop],
                         publish_times[done:stop], sequences[done:stop], (ends[done:stop] + base).tolist())
            done = stop
            if len(chunk.records) > self._chunk_size:
                self._close_chunk()

    def _append(self, chunk: _OpenChunk, channels: list[int], datas: Sequence[bytes], log_times: Sequence[int],
                publish_times: Sequence[int], sequences: Sequence[int], offsets: list[int]) -> None:
        records, pack = chunk.records, _MESSAGE.pack
        for channel, data, log_time, publish_time, sequence in zip(channels, datas, log_times, publish_times,
                                                                    sequences):
            records += pack(5, len(data) + _MESSAGE_FIELDS, channel, sequence & _SEQUENCE_MASK, log_time,
                            publish_time)
            records += data
        self._stamp(chunk, min(log_times), max(log_times), len(datas))
        channel = channels[0]
        if channels.count(channel) == len(channels):
            self._index(chunk, channel, log_times, offsets)
            return
        for channel in dict.fromkeys(channels):
            picked = [i for i, c in enumerate(channels) if c == channel]
            self._index(chunk, channel, [log_times[i] for i in picked], [offsets[i] for i in picked])

    def _stamp(self, chunk: _OpenChunk, first: int, last: int, count: int) -> None:
        """Count ``count`` messages logged from ``first`` to ``last`` in the chunk and the file."""
        chunk.start = first if not chunk.messages else min(chunk.start, first)
        chunk.end = max(chunk.end, last)
        self._start_time = first if not self.message_count else min(self._start_time, first)
        self._end_time = max(self._end_time, last)
        chunk.messages += count
        self.message_count += count

    def _index(self, chunk: _OpenChunk, channel: int, log_times: Sequence[int], offsets: Sequence[int]) -> None:
        times = chunk.times.get(channel)
        if times is None:
            times = chunk.times[channel] = []
            chunk.offsets[channel] = []
        times.extend(log_times)
        chunk.offsets[channel].extend(offsets)
        self._channel_counts[channel] += len(log_times)

    def _close_chunk(self) -> None:
        """Hand the chunk in progress to compression (or compress it here) and start the next; a chunk
        without messages keeps its schema and channel records for the next, as mcap.Writer does."""
        chunk = self._chunk
        if not chunk.messages:
            return
        self._chunk = _OpenChunk()
        indexes = []
        for channel, times in chunk.times.items():
            entries = np.empty((len(times), 2), dtype="<u8")
            entries[:, 0] = times
            entries[:, 1] = chunk.offsets[channel]
            body = entries.tobytes()
            indexes.append((channel, _INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + len(body), channel, len(body)) + body))
        bound = compressed_bound(len(chunk.records)) + CHUNK_OVERHEAD + sum(len(index) for _, index in indexes)
        data, closed = chunk.records, _ClosedChunk(chunk.start, chunk.end, indexes, bound)  # no longer appended to
        self.queued_bound += bound
        if self._pool is None:
            self._write_chunk(data, *compress_and_check(self._compress, data), closed)
            return
        for taken in self._pool.submit(self._compress, data, closed):
            self._write_chunk(*taken)

    def _write_chunk(self, data: bytes | bytearray, compressed: bytes, crc: int, chunk: _ClosedChunk) -> None:
        name = self._compression.encode()
        head = _CHUNK_HEAD.pack(Opcode.CHUNK, 8 * 3 + 4 + 4 + len(name) + 8 + len(compressed), chunk.start, chunk.end,
                                len(data), crc)
        start = self.position
        for part in (head, struct.pack("<I", len(name)), name, struct.pack("<Q", len(compressed)), compressed):
            self._write(part)  # not joined: no copy of the compressed data
        length = self.position - start
        offsets = {}
        for channel, index in chunk.indexes:
            offsets[channel] = self.position
            self._write(index)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=chunk.start, message_end_time=chunk.end, chunk_start_offset=start,
            chunk_length=length, message_index_offsets=offsets, message_index_length=self.position - start - length,
            compression=self._compression, compressed_size=len(compressed),
            uncompressed_size=len(data)))
        self._counts["chunks"] += 1
        self.queued_bound -= chunk.bound

    def _settle(self) -> None:
        """Close the chunk in progress and write every chunk still compressing."""
        self._close_chunk()
        self._write_closed()

    @property
    def pending_chunks(self) -> int:
        """Chunks closed but not yet in the stream."""
        return 0 if self._pool is None else len(self._pool)

    def flush(self) -> None:
        """Close the chunk in progress, write every chunk and flush the stream (not fsync)."""
        self._settle()
        self._stream.flush()

    def close_chunk(self) -> None:
        """Close the chunk in progress without waiting for chunks still compressing: those finished are written
        and flushed, the others when they are (at the latest by the next ``flush``)."""
        self._close_chunk()
        if self._pool is not None:
            for taken in self._pool.done():
                self._write_chunk(*taken)
        self._stream.flush()

    def _write_closed(self) -> None:
        """Write every chunk still compressing (the chunk in progress stays open, as in mcap.Writer)."""
        if self._pool is not None:
            for taken in self._pool.drain():
                self._write_chunk(*taken)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._write_closed()
        offset = self.position
        length = self._write_record(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))
        self._counts["metadata"] += 1

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str, data: bytes) -> None:
        self._write_closed()
        offset = self.position
        length = self._write_record(Attachment(create_time=create_time, log_time=log_time, name=name,
                                               media_type=media_type, data=data))
        self._attachment_indexes.append(AttachmentIndex(offset=offset, length=length, create_time=create_time,
                                                        log_time=log_time, data_size=len(data), name=name,
                                                        media_type=media_type))
        self._counts["attachments"] += 1

    def finish(self) -> None:
        """Write the last chunk, the data end, the summary, its offsets, the footer and the closing magic."""
        self._settle()
        self._write_record(DataEnd(self._data_crc))
        summary_start = self.position
        builder = RecordBuilder()
        statistics = Statistics(
            attachment_count=self._counts["attachments"], channel_count=len(self._channels),
            channel_message_counts=self._channel_counts, chunk_count=self._counts["chunks"],
            message_count=self.message_count, message_end_time=self._end_time, message_start_time=self._start_time,
            metadata_count=self._counts["metadata"], schema_count=len(self._schemas))
        groups: list[tuple[Opcode, Sequence[Schema | Channel | Statistics | ChunkIndex | AttachmentIndex
                                            | MetadataIndex]]] = [
            (Opcode.SCHEMA, list(self._schemas.values())), (Opcode.CHANNEL, list(self._channels.values())),
            (Opcode.STATISTICS, [statistics]), (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.ATTACHMENT_INDEX, self._attachment_indexes), (Opcode.METADATA_INDEX, self._metadata_indexes)]
        offsets = []
        for opcode, records in groups:
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + group_start,
                                         group_length=builder.count - group_start))
        offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start), crc32(summary))
        self._write(summary)
        self._write_record(Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc))
        self._write(MCAP0_MAGIC)
