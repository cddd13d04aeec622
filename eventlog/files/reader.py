"""Reading an MCAP log back: typed events in (log_time, topic, seq) order, or raw bytes.

Foxglove's types decode from protobuf, the header's seq being the message's sequence. Files from
other writers read too: channels of unknown schemas decode as plain data when their encoding is
JSON, and come raw (``event`` is None) when it is neither JSON nor protobuf of a Foxglove type.
"""

from __future__ import annotations

import io
import struct
from collections.abc import Iterable, Iterator
from contextlib import suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Attachment, Channel, Chunk, DataEnd, Message, Metadata, Schema, Statistics
from mcap.stream_reader import StreamReader
from mcap.summary import Summary

from eventlog.errors import EventlogError, warn
from eventlog.files.chunks import ChunkError, ChunkOverLimit, check_crc, chunk_records, decompress, split_records
from eventlog.files.codec import decodable, decode
from eventlog.files.handles import ThreadHandles
from eventlog.files.layout import (
    FOOTER,
    MAGIC,
    OP_FOOTER,
    Layout,
    Span,
    crc_of,
    read_footer,
    read_layout,
    summary_definitions,
)
from eventlog.files.merge import merged
from eventlog.files.storage import local_path, open_url, refuse_special
from eventlog.files.summary_check import summary_mismatch
from schemas import Event

CUT_SHORT = "the file is cut short (its writer did not finish it)"
_DATA_END = struct.Struct("<BQI")
_INDEX_HEAD = struct.Struct("<BQHI")
"""A message index record's opcode, length, channel id and records length."""
MAX_INDEX_BYTES = 1 << 30
"""A message index read for a channel's span is at most this long (a damaged length is not followed)."""
_DECODE_ERRORS = (ValueError, TypeError)
"""What decoding a message can raise; msgspec recurses into nesting, so deep JSON overflows it."""
_READ_ERRORS = Exception
"""A damaged file can make the mcap library fail in many ways (struct, zstd, lz4, key errors...)."""


_Row = tuple[Schema | None, Channel, int, int, int, bytes]
"""(schema, channel, log_time, sequence, publish_time, data)."""


def _order(row: _Row) -> tuple[int, str, int]:
    return row[2], row[1].topic, row[3]


@dataclass(frozen=True, slots=True)
class LogMessage:
    """One message of a log. ``event`` is the decoded event, None in raw mode or for foreign encodings."""

    topic: str
    schema: str
    log_time: int
    publish_time: int
    sequence: int
    data: bytes
    encoding: str = "json"
    """The channel's message encoding."""
    event: Event | dict[str, Any] | None = None


@dataclass
class LogContents:
    """What a log holds besides its messages, gathered in one pass over the file's records."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    statistics: Statistics = field(default_factory=lambda: Statistics(
        message_count=0, schema_count=0, channel_count=0, attachment_count=0, metadata_count=0, chunk_count=0,
        message_start_time=0, message_end_time=0, channel_message_counts={}))
    """Filled in by the scan; all zero until then."""
    chunk_compression: dict[str, int] = field(default_factory=dict)
    indexed: bool = False
    cut: str = ""
    """Why reading stopped before the end, or what it skipped ("" when the file is whole)."""
    skipped_chunks: int = 0
    """Damaged chunks a partial read of the messages skipped."""
    skipped_bytes: int = 0
    """Bytes of the data section a partial read of the messages could not use (damaged chunks and stretches)."""
    over_limit: int = 0
    """Of the skipped chunks, those refused for declaring more than ``--max-chunk-mb`` (maybe whole)."""
    orphans: int = 0
    """Messages of whole chunks a partial read dropped: their channel was defined only in a damaged part."""
    adopted: set[str] = field(default_factory=set)
    """Topics a partial read knows only from a damaged summary's record (their defining chunk is damaged)."""


class LogReader:
    """An MCAP file opened for reading.

    ``partial=True`` accepts a cut or damaged file: ``messages`` yields every message of every chunk
    that is whole, skipping damaged chunks and stretches (``contents.cut`` names the first damage,
    ``contents.skipped_*`` count what was skipped); otherwise damage raises ``EventlogError``.
    """

    def __init__(self, path: str | Path, *, partial: bool = False, quiet: bool = False):
        local = local_path(path)
        self.path = local or Path(path)
        """The file's path (a ``file://`` URL's local path; for a remote URL, ``source`` holds the URL as given)."""
        self.source = str(path)
        self.partial = partial
        self.quiet = quiet
        """No warning of a damaged summary (a first look at a file that is read again)."""
        if local is not None:
            refuse_special(local)

        def opener() -> IO[bytes]:
            return open(local, "rb") if local is not None else open_url(str(path), "rb")

        try:
            first = opener()
        except FileNotFoundError:
            raise EventlogError(f"{path}: no such file") from None
        except IsADirectoryError:
            raise EventlogError(f"{path}: is a directory, not an MCAP file") from None
        except OSError as e:
            raise EventlogError(f"{path}: cannot open: {e.strerror}") from None
        start = first.read(64)
        if not start.startswith(MAGIC):
            first.close()
            if start.startswith(b"version https://git-lfs"):
                raise EventlogError(f"{path}: not an MCAP file but a Git LFS pointer (fetch it with `git lfs pull`)")
            raise EventlogError(f"{path}: not an MCAP file")
        self._handles = ThreadHandles(opener, first, str(path))
        try:
            self.summary = self._read_summary()
        except BaseException:
            self.close()
            raise
        self._contents: LogContents | None = None
        self._skips = 0
        self._fallback: Layout | None = None
        """The summary's schema and channel records, parsed one by one when a partial read needs them."""
        """Damaged parts the message reads met so far."""

    @property
    def _file(self) -> IO[bytes]:
        """The file, on this thread's own handle (so readers in several threads do not move each other's)."""
        return self._handles.get()

    def close(self) -> None:
        self._handles.close()

    def __enter__(self) -> LogReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _read_summary(self) -> Summary | None:
        """The summary when the footer's CRC vouches for it; else None, so that the file is read linearly."""
        if not summary_crc_ok(self._file):
            self._warn("the summary fails its CRC check")
            return None
        try:
            self._file.seek(0)
            summary = _seeking(self._file).get_summary()
        except _READ_ERRORS:
            return None
        mismatch = summary_mismatch(self._file, summary) if summary is not None and \
            not summary_has_crc(self._file) else ""
        if mismatch:
            self._warn(f"the summary has no CRC and disagrees with the data section ({mismatch})")
            return None
        return summary

    def _warn(self, why: str) -> None:
        if not self.quiet:
            warn(f"{self.path}: {why}; reading the file linearly instead of by its index")

    @property
    def indexed(self) -> bool:
        """Whether the file has a summary with chunk indexes (it was closed cleanly)."""
        return self.summary is not None and bool(self.summary.chunk_indexes)

    @property
    def contents(self) -> LogContents:
        """Schemas, channels, metadata, attachments and statistics (one scan when not indexed)."""
        if self._contents is None:
            self._contents = self._scan_contents()
        return self._contents

    def _summary_is_complete(self) -> bool:
        """Whether the summary lists every schema, channel, chunk, metadata and attachment its statistics count.

        Other writers may repeat only some of them (or none) in the summary; then the file is scanned.
        """
        s = self.summary
        if s is None or s.statistics is None:
            return False
        st = s.statistics
        return (len(s.schemas), len(s.channels), len(s.chunk_indexes), len(s.metadata_indexes),
                len(s.attachment_indexes)) == (st.schema_count, st.channel_count, st.chunk_count, st.metadata_count,
                                               st.attachment_count)

    def _scan_contents(self) -> LogContents:
        contents = LogContents(indexed=self.indexed)
        if self._summary_is_complete():
            s = self.summary
            assert s is not None and s.statistics is not None  # _summary_is_complete checked both
            contents.schemas, contents.channels, contents.statistics = dict(s.schemas), dict(s.channels), s.statistics
            for index in s.chunk_indexes:
                contents.chunk_compression[index.compression or "none"] = (
                    contents.chunk_compression.get(index.compression or "none", 0) + 1)
            self._file.seek(0)
            reader = _seeking(self._file)
            try:
                contents.metadata = list(reader.iter_metadata())
                contents.attachments = list(reader.iter_attachments())
                return contents
            except _READ_ERRORS as e:
                self._damaged(contents, e)
                return contents
        counts: dict[int, int] = {}
        start = end = None
        for record in self._records(contents, chunks=True):
            if isinstance(record, Message):
                counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                start = record.log_time if start is None else min(start, record.log_time)
                end = record.log_time if end is None else max(end, record.log_time)
        contents.statistics = Statistics(
            message_count=sum(counts.values()), schema_count=len(contents.schemas),
            channel_count=len(contents.channels), attachment_count=len(contents.attachments),
            metadata_count=len(contents.metadata), chunk_count=sum(contents.chunk_compression.values()),
            message_start_time=start or 0, message_end_time=end or 0, channel_message_counts=counts)
        if self.partial and contents.cut:  # the records past the damage, found by a resynchronising scan
            layout = read_layout(self._file, resync=True)
            contents.metadata, contents.attachments = layout.metadata, layout.attachments
            for schema_id, schema in layout.schemas.items():
                contents.schemas.setdefault(schema_id, schema)
            for channel_id, channel in layout.channels.items():
                contents.channels.setdefault(channel_id, channel)
        return contents

    def _records(self, contents: LogContents, *, chunks: bool = False) -> Iterator[Any]:
        """Every record of the data section in file order, noting schemas, channels, metadata and attachments."""
        self._file.seek(0)
        stream = StreamReader(self._file, emit_chunks=True, validate_crcs=True,
                              record_size_limit=max(1, _file_size(self._file)))
        try:
            for record in stream.records:
                if isinstance(record, DataEnd):  # the summary only repeats the data section: not trusted here
                    if not ends_with_magic(self._file):
                        raise EndOfFile()
                    break
                inner = _chunk_contents(record) if isinstance(record, Chunk) else [record]
                if isinstance(record, Chunk) and chunks:
                    contents.chunk_compression[record.compression or "none"] = (
                        contents.chunk_compression.get(record.compression or "none", 0) + 1)
                for r in inner:
                    if isinstance(r, Schema):
                        contents.schemas[r.id] = r
                    elif isinstance(r, Channel):
                        contents.channels[r.id] = r
                    elif isinstance(r, Metadata):
                        contents.metadata.append(r)
                    elif isinstance(r, Attachment):
                        contents.attachments.append(r)
                    yield r
        except _READ_ERRORS as e:
            self._damaged(contents, e)

    def _damaged(self, contents: LogContents, error: BaseException) -> None:
        contents.cut = self._why(error)
        if not self.partial:
            raise EventlogError(f"{self.path}: {contents.cut}; `eventlog recover` keeps what is whole") from None

    def _why(self, error: BaseException) -> str:
        return _describe(error) if ends_with_magic(self._file) else CUT_SHORT

    def messages(self, topics: Iterable[str] | None = None, *, start_ns: int | None = None,
                 end_ns: int | None = None, raw: bool = False) -> Iterator[LogMessage]:
        """The messages in (log_time, topic, sequence) order, within ``[start_ns, end_ns)``.

        Typed events where the schema is known (JSON, or protobuf of Foxglove's types), plain data for
        other JSON channels, and only the bytes (``event`` None) in raw mode or for other encodings.
        """
        for schema, channel, log_time, sequence, publish_time, data in self.rows(topics, start_ns, end_ns):
            yield self._message(schema, channel, log_time, sequence, publish_time, data, raw)

    def rows(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
             end_ns: int | None = None) -> Iterator[_Row]:
        """``messages`` undecoded: (schema, channel, log_time, sequence, publish_time, data), by the index if any."""
        wanted = None if topics is None else set(topics)
        return self._indexed_rows(wanted, start_ns, end_ns) if self.indexed else \
            self._scanned_rows(wanted, start_ns, end_ns)

    def channel_spans(self) -> dict[int, tuple[int, int]]:
        """Each channel's first and last log time, from the message indexes of the first and last chunk that hold
        it (no chunk is decompressed); empty for a file without chunk indexes."""
        holding: dict[int, list[Any]] = {}
        for index in self.summary.chunk_indexes if self.indexed and self.summary else []:
            for channel_id, offset in index.message_index_offsets.items():
                holding.setdefault(channel_id, []).append((index.message_start_time, offset))
        spans = {}
        for channel_id, chunks in holding.items():
            chunks.sort()
            times = [t for _, offset in (chunks[0], chunks[-1]) for t in self._index_times(offset)]
            if times:
                spans[channel_id] = (min(times), max(times))
        return spans

    def _index_times(self, offset: int) -> list[int]:
        """The log times of the message index record at ``offset`` (none when it is not one)."""
        f = self._file
        f.seek(offset)
        head = f.read(_INDEX_HEAD.size)
        if len(head) < _INDEX_HEAD.size:
            return []
        opcode, _, _, length = _INDEX_HEAD.unpack(head)
        if opcode != Opcode.MESSAGE_INDEX or length % 16 or length > MAX_INDEX_BYTES:
            return []
        body = f.read(length)
        return [t for t, _ in struct.iter_unpack("<QQ", body[:len(body) - len(body) % 16])]

    def check_data_section(self) -> None:
        """Warn when the data section fails DataEnd's CRC (its metadata, outside any chunk, may be wrong)."""
        if not data_section_crc_ok(self._file):
            warn(f"{self.path}: the data section fails its CRC check")

    def data_section_damage(self) -> str:
        """What a reading of the data section's record headers finds damaged ("" when nothing): an index-guided
        read reaches past such damage, so it says nothing of it."""
        damage = read_layout(self._file, resync=True).damage
        return self._why(damage[0][2]) if damage else ""

    def _indexed_rows(self, topics: set[str] | None, start_ns: int | None, end_ns: int | None) -> Iterator[_Row]:
        summary = self.summary
        assert summary is not None  # only called for an indexed log
        channels, schemas = dict(summary.channels), dict(summary.schemas)
        candidates = sorted((i for i in summary.chunk_indexes
                             if (start_ns is None or i.message_end_time >= start_ns)
                             and (end_ns is None or i.message_start_time < end_ns)
                             and (topics is None or not i.message_index_offsets or any(
                                 c not in channels or channels[c].topic in topics for c in i.message_index_offsets))),
                            key=lambda i: (i.message_start_time, i.chunk_start_offset))
        spans = [Span(i.chunk_start_offset, i.chunk_length, i.message_start_time, i.message_end_time, True)
                 for i in candidates]
        skips = self._skips
        yield from self._merged(spans, channels, schemas, (topics, start_ns, end_ns))
        if topics is None and start_ns is None and end_ns is None and self._skips == skips and \
                not data_section_crc_ok(self._file):
            warn(f"{self.path}: the data section fails its CRC check (every chunk passes its own, so the messages "
                 "read are whole)")

    def _scanned_rows(self, topics: set[str] | None, start_ns: int | None, end_ns: int | None) -> Iterator[_Row]:
        """The messages of a log without a (trusted) index: its layout from record headers first, then the merge."""
        layout = read_layout(self._file, resync=self.partial)
        for _, length, error in layout.damage:
            self._skip(error, length)
        spans = sorted((s for s in layout.spans if (start_ns is None or s.end >= start_ns)
                        and (end_ns is None or s.start < end_ns)), key=lambda s: (s.start, s.offset))
        yield from self._merged(spans, layout.channels, layout.schemas, (topics, start_ns, end_ns),
                                earlier=[s for s in layout.spans if s.chunk])

    def _merged(self, spans: list[Span], channels: dict[int, Channel], schemas: dict[int, Schema],
                wanted: tuple[set[str] | None, int | None, int | None], earlier: list[Span] | None = None
                ) -> Iterator[_Row]:
        """The rows of ``spans`` (in start-time order) merged in (log_time, topic, sequence) order.

        A span whose message names a channel (or schema) not yet known has its definitions looked up
        in the ``earlier`` chunks of the file (a chunk read before its time may rely on one read after).
        """
        topics, start_ns, end_ns = wanted
        defined: set[int] = set()

        def rows(span: Span) -> list[_Row]:
            try:
                found = self._span_records(span, channels, schemas)
                if earlier is not None and any(self._undefined(m[1], channels, schemas) for m in found):
                    for other in earlier:
                        if other.offset < span.offset and other.offset not in defined:
                            defined.add(other.offset)
                            with suppress(_READ_ERRORS):  # a damaged chunk: counted when the merge reaches it
                                self._span_records(other, channels, schemas)
                if self.partial and any(m[1] not in channels for m in found):
                    self._adopt({m[1] for m in found if m[1] not in channels}, channels, schemas)
                unknown = next((m[1] for m in found if m[1] not in channels), None)
                if unknown is not None and not self.partial:
                    raise ChunkError(f"message on unknown channel {unknown}")
            except _READ_ERRORS as e:
                self._skip(e.with_traceback(None), span.length, chunks=1)  # its frames held the chunk's bytes
                return []
            defined.add(span.offset)
            kept = []
            for log_time, channel_id, sequence, publish_time, data in found:
                channel = channels.get(channel_id)
                if channel is None:  # partial: defined only in a damaged chunk, its topic is unknown
                    self.contents.orphans += 1
                    continue
                if (topics is None or channel.topic in topics) and (start_ns is None or log_time >= start_ns) and \
                        (end_ns is None or log_time < end_ns):
                    kept.append((schemas.get(channel.schema_id), channel, log_time, sequence, publish_time, data))
            return kept

        yield from merged(((s.start, lambda s=s: rows(s)) for s in spans), _order)

    def _adopt(self, unknown: set[int], channels: dict[int, Channel], schemas: dict[int, Schema]) -> None:
        """Partial reads: channels that no whole part of the data section defines, taken from the summary's own
        records when they parse (the summary failed its CRC, but its other records are likely whole)."""
        if self._fallback is None:
            self._fallback = summary_definitions(self._file)
        for channel_id in sorted(unknown):
            channel = self._fallback.channels.get(channel_id)
            if channel is not None:
                channels[channel_id] = channel
                if channel.schema_id in self._fallback.schemas:
                    schemas.setdefault(channel.schema_id, self._fallback.schemas[channel.schema_id])
                self.contents.adopted.add(channel.topic)

    @staticmethod
    def _undefined(channel_id: int, channels: dict[int, Channel], schemas: dict[int, Schema]) -> bool:
        channel = channels.get(channel_id)
        return channel is None or (channel.schema_id != 0 and channel.schema_id not in schemas)

    def _span_records(self, span: Span, channels: dict[int, Channel], schemas: dict[int, Schema]) -> list[Any]:
        if span.chunk:
            return split_records(chunk_records(self._file, span.offset, span.length), channels, schemas)
        self._file.seek(span.offset)
        return split_records(self._file.read(span.length), channels, schemas)

    def _skip(self, error: BaseException, length: int, chunks: int = 0) -> None:
        """Damage met while streaming messages: an error when strict; else counted, the first named in ``cut``."""
        self._skips += 1
        contents = self.contents if self.partial else LogContents()
        first = contents.cut
        self._damaged(contents, error)
        contents.cut = first or contents.cut
        contents.skipped_chunks += chunks
        contents.skipped_bytes += length
        contents.over_limit += isinstance(error, ChunkOverLimit)

    def _message(self, schema: Schema | None, channel: Channel, log_time: int, sequence: int, publish_time: int,
                 data: bytes, raw: bool) -> LogMessage:
        name = schema.name if schema is not None else ""
        event = None
        if not raw and decodable(name, channel.message_encoding):
            try:
                event = decode(name, data, channel.message_encoding, sequence)
            except _DECODE_ERRORS as e:
                raise EventlogError(f"{self.path}: message {sequence} on {channel.topic} does not match "
                                    f"schema {name}: {e}") from None
        return LogMessage(channel.topic, name, log_time, publish_time, sequence, data, channel.message_encoding, event)

    def events(self, topics: Iterable[str] | None = None, **filters: Any) -> Iterator[tuple[str, Event]]:
        """(topic, event) for each message of a registered schema, in log order."""
        for m in self.messages(topics, **filters):
            if isinstance(m.event, Event):
                yield m.topic, m.event


def _seeking(f: IO[bytes]) -> SeekingReader:
    """The mcap library's indexed reader, no record allowed to be longer than the file."""
    return SeekingReader(f, validate_crcs=True, record_size_limit=max(1, _file_size(f)))


def _chunk_contents(chunk: Chunk) -> Iterator[Any]:
    """The records of a chunk met in a linear scan (its schemas and channels first), decompressed within the
    chunk limit and checked against its CRC; each message made a record only as it is taken."""
    where = f"chunk of messages {chunk.message_start_time}-{chunk.message_end_time}"
    data = decompress(chunk.compression, chunk.data, chunk.uncompressed_size, where)
    check_crc(data, chunk.uncompressed_crc, where)
    channels: dict[int, Channel] = {}
    schemas: dict[int, Schema] = {}
    found = split_records(data, channels, schemas)
    del data
    yield from schemas.values()
    yield from channels.values()
    found.reverse()
    while found:  # popped, so that each message's row is freed once its record is made
        t, c, seq, p, d = found.pop()
        yield Message(channel_id=c, sequence=seq, log_time=t, publish_time=p, data=d)


def summary_crc_ok(f: IO[bytes]) -> bool:
    """Whether the summary section matches the footer's CRC (True when there is none, or no CRC to check).

    The CRC covers the summary from ``summary_start`` up to the footer's own CRC field.
    """
    footer = read_footer(f)
    if footer is None or footer.opcode != OP_FOOTER or footer.crc == 0 or footer.summary_start == 0:
        return True
    if not len(MAGIC) <= footer.summary_start <= footer.at:
        return False
    return crc_of(f, footer.summary_start, footer.at + FOOTER.size - 4) == footer.crc


def summary_has_crc(f: IO[bytes]) -> bool:
    """Whether the footer holds a summary CRC (0 is "not computed")."""
    footer = read_footer(f)
    return footer is not None and footer.crc != 0


def data_section_crc_ok(f: IO[bytes]) -> bool:
    """Whether the data section (file start to DataEnd) matches DataEnd's CRC (True when there is none to check)."""
    footer = read_footer(f)
    if footer is None:
        return True
    summary_start = footer.summary_start
    data_end = summary_start - _DATA_END.size
    if summary_start == 0 or data_end < len(MAGIC) or summary_start > footer.file_size or not ends_with_magic(f):
        return True
    f.seek(data_end)
    opcode, length, crc = _DATA_END.unpack(f.read(_DATA_END.size))
    return opcode != Opcode.DATA_END or length != 4 or crc == 0 or crc_of(f, 0, data_end) == crc


def _file_size(f: IO[bytes]) -> int:
    position = f.tell()
    size = f.seek(0, io.SEEK_END)
    f.seek(position)
    return size


def ends_with_magic(f: IO[bytes]) -> bool:
    """Whether the file ends as a finished MCAP does; one that does not was cut short, whatever broke first."""
    position = f.tell()
    size = f.seek(0, io.SEEK_END)
    f.seek(max(0, size - len(MAGIC)))
    whole = size >= 2 * len(MAGIC) and f.read(len(MAGIC)) == MAGIC
    f.seek(position)
    return whole


def _describe(error: BaseException) -> str:
    text = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    if isinstance(error, (EOFError, EndOfFile, RecordLengthLimitExceeded)) or "EOF" in text or \
            "unexpected end" in text.lower():
        return CUT_SHORT
    if "crc" in text.lower():
        return f"damaged data: {text}"
    return f"damaged file: {text}"
