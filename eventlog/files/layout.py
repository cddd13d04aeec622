"""The layout of an MCAP data section from its record headers alone: where its chunks and loose messages lie
and the times they span, learnt without decompressing anything (a chunk record's header holds its times).

Loose schema, channel, metadata and attachment records are parsed on the way. With ``resync``, a damaged
stretch (a record running past the end, a broken chunk header) is skipped up to the next chunk record that passes its
checks (plausible length and header, decompresses to its declared size, its CRC): the stretch is noted
in ``damage`` and reading resumes there, so no whole chunk after the damage is lost.
"""

from __future__ import annotations

import io
import re
import struct
from dataclasses import dataclass, field
from typing import IO, NamedTuple

from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Metadata, Schema
from mcap.writer import MCAP0_MAGIC

from eventlog.files.chunks import ChunkError, chunk_records, split_records
from eventlog.files.crc import crc32

MAGIC = MCAP0_MAGIC
_RECORD = struct.Struct("<BQ")
_CHUNK_HEAD = struct.Struct("<QQQII")
"""Chunk: message start and end time, uncompressed size and CRC, compression name length."""
_MESSAGE_HEAD = struct.Struct("<HIQ")
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_DATA_END, _OP_ATTACHMENT, _OP_METADATA, OP_FOOTER = (
    int(o) for o in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE, Opcode.CHUNK, Opcode.DATA_END, Opcode.ATTACHMENT,
                     Opcode.METADATA, Opcode.FOOTER))
"""mcap's opcodes as plain ints for the record-by-record scan."""
FOOTER = struct.Struct("<BQQQI")
"""Footer record: opcode, length, summary_start, summary_offset_start, summary_crc."""
SEGMENT_BYTES = 4 << 20
"""Loose messages are read back in runs of about this many bytes, as if they were chunks."""
_SCAN_BLOCK = 1 << 20
_RESUME = re.compile(b"[" + bytes((_OP_CHUNK, _OP_METADATA)) + b"]")
"""The opcodes a resynchronising scan may resume at: chunk and metadata."""
_MAX_METADATA = 1 << 20
_CHECK_ERRORS = Exception
"""A damaged record can make parsing fail in many ways (struct, unicode, zstd, lz4...)."""


@dataclass(frozen=True, slots=True)
class Span:
    """A chunk record, or a run of loose records, and the log times of its messages."""

    offset: int
    length: int
    start: int
    end: int
    chunk: bool


@dataclass
class Layout:
    spans: list[Span] = field(default_factory=list)
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    damage: list[tuple[int, int, Exception]] = field(default_factory=list)
    """(offset, bytes skipped, why) of each stretch that could not be read, in file order."""


def read_layout(f: IO[bytes], *, resync: bool) -> Layout:
    """The spans of the data section of ``f`` in file order, up to DataEnd or the end of the file."""
    size = f.seek(0, io.SEEK_END)
    layout, run = Layout(), _Run()
    at: int | None = len(MAGIC)
    floor = len(MAGIC)
    """Where the content of the last whole chunk ends: a damaged length may have sent the scan past it."""
    while at is not None and at < size:
        pos = at
        try:
            at = _next_record(f, pos, size, layout, run)
            last = layout.spans[-1] if layout.spans else None
            if last is not None and last.chunk and last.offset + last.length == at:
                floor = _chunk_end(f, last.offset)
        except _CHECK_ERRORS as error:
            run.close(layout)
            after = _next_chunk(f, floor if floor < pos else pos + 1, size, pos) if resync else None
            if after is not None and after < pos:  # the records read since the floor were not what they seemed
                layout.spans = [s for s in layout.spans if s.chunk or s.offset < after]
            start = pos if after is None or after > pos else floor
            layout.damage.append((start, (size if after is None else after) - start, error))
            at = after
    run.close(layout)
    return layout


class Footer(NamedTuple):
    """The footer record where a finished file has it (its fields as read: the file may be damaged)."""

    at: int
    """Offset of the footer record."""
    opcode: int
    summary_start: int
    crc: int
    """The summary's CRC (0: not computed)."""

    @property
    def file_size(self) -> int:
        return self.at + FOOTER.size + len(MAGIC)


def read_footer(f: IO[bytes]) -> Footer | None:
    """The footer of ``f``, None when the file is too short to hold one."""
    at = f.seek(0, io.SEEK_END) - len(MAGIC) - FOOTER.size
    if at < len(MAGIC):
        return None
    f.seek(at)
    opcode, _, summary_start, _, crc = FOOTER.unpack(f.read(FOOTER.size))
    return Footer(at, opcode, summary_start, crc)


def summary_definitions(f: IO[bytes]) -> Layout:
    """The schema and channel records of the summary section that parse, one by one: for a summary that fails
    its CRC, the only definition left of a channel whose one defining chunk is damaged."""
    layout = Layout()
    footer = read_footer(f)
    if footer is None:
        return layout
    footer_at, at = footer.at, footer.summary_start
    while footer.opcode == OP_FOOTER and len(MAGIC) <= at and at + _RECORD.size <= footer_at:
        f.seek(at)
        kind, length = _RECORD.unpack(f.read(_RECORD.size))
        if at + _RECORD.size + length > footer_at:
            break
        if kind in (_OP_SCHEMA, _OP_CHANNEL):
            try:
                _define(f.read(length), kind, layout)
            except _CHECK_ERRORS:
                pass  # a damaged record: the others may still be whole
        at += _RECORD.size + length
    return layout


def _next_record(f: IO[bytes], pos: int, size: int, layout: Layout, run: _Run) -> int | None:
    """Note the record at ``pos``; the offset of the next one, None after DataEnd. Raises on damage."""
    f.seek(pos)
    head = f.read(_RECORD.size)
    if len(head) < _RECORD.size:
        raise EndOfFile()
    opcode, length = _RECORD.unpack(head)
    end = pos + _RECORD.size + length
    if end > size:
        raise EndOfFile()
    if opcode == _OP_CHUNK:
        times = _chunk_times(f, pos, length)
        if times is None:
            raise ChunkError(f"chunk at offset {pos} has a broken header")
        run.close(layout)
        layout.spans.append(Span(pos, end - pos, times[0], times[1], True))
    elif opcode == _OP_MESSAGE and length >= _MESSAGE_HEAD.size + 8:
        run.add(layout, pos, end, _MESSAGE_HEAD.unpack(f.read(_MESSAGE_HEAD.size))[2])
    elif opcode in (_OP_SCHEMA, _OP_CHANNEL):
        _define(f.read(length), opcode, layout)
    elif opcode in (_OP_METADATA, _OP_ATTACHMENT):
        run.close(layout)
        _keep(f.read(length), opcode, layout)
    elif opcode == _OP_DATA_END:
        run.close(layout)
        _check_data_end(f, pos, end, size, layout)
        return None
    else:
        run.close(layout)
    return end


@dataclass
class _Run:
    """Loose messages being gathered into one span."""

    offset: int = -1
    end: int = 0
    start_time: int = 0
    end_time: int = 0

    def add(self, layout: Layout, offset: int, end: int, log_time: int) -> None:
        if self.offset >= 0 and end - self.offset > SEGMENT_BYTES:
            self.close(layout)
        if self.offset < 0:
            self.offset, self.start_time, self.end_time = offset, log_time, log_time
        self.end = end
        self.start_time, self.end_time = min(self.start_time, log_time), max(self.end_time, log_time)

    def close(self, layout: Layout) -> None:
        if self.offset >= 0:
            layout.spans.append(Span(self.offset, self.end - self.offset, self.start_time, self.end_time, False))
            self.offset = -1


def _define(body: bytes, opcode: int, layout: Layout) -> None:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == _OP_SCHEMA:
        schema = Schema.read(stream)
        layout.schemas.setdefault(schema.id, schema)
    else:
        channel = Channel.read(stream)
        layout.channels.setdefault(channel.id, channel)


def _keep(body: bytes, opcode: int, layout: Layout) -> None:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == _OP_METADATA:
        layout.metadata.append(Metadata.read(stream))
    else:
        layout.attachments.append(Attachment.read(stream))


def _chunk_times(f: IO[bytes], pos: int, length: int) -> tuple[int, int] | None:
    """(message start, end time) of the chunk record at ``pos`` when its header is consistent, else None."""
    f.seek(pos + _RECORD.size)
    head = f.read(_CHUNK_HEAD.size)
    if len(head) < _CHUNK_HEAD.size:
        return None
    start, end, _, _, name_len = _CHUNK_HEAD.unpack(head)
    if name_len > 64 or _CHUNK_HEAD.size + name_len + 8 > length or start > end:
        return None
    f.seek(name_len, io.SEEK_CUR)
    (records,) = struct.unpack("<Q", f.read(8))
    return (start, end) if _CHUNK_HEAD.size + name_len + 8 + records <= length else None


def _chunk_end(f: IO[bytes], pos: int) -> int:
    """Where the content of the chunk record at ``pos`` ends (its header and records, without padding)."""
    f.seek(pos + _RECORD.size + _CHUNK_HEAD.size - 4)
    (name_len,) = struct.unpack("<I", f.read(4))
    f.seek(name_len, io.SEEK_CUR)
    (records,) = struct.unpack("<Q", f.read(8))
    return pos + _RECORD.size + _CHUNK_HEAD.size + name_len + 8 + records


def _next_chunk(f: IO[bytes], pos: int, size: int, damaged: int) -> int | None:
    """The offset of the next chunk record at or after ``pos``, or metadata record after ``damaged``, that passes
    every check, None when there is none (the recorder's metadata follow its last chunk: a damaged last chunk
    must not take them; a chunk before the damage may be where the records stopped being what they seemed)."""
    while pos < size:
        f.seek(pos)
        block = f.read(_SCAN_BLOCK)
        for found in _RESUME.finditer(block):
            at = pos + found.start()
            if _whole_chunk(f, at, size) if block[found.start()] == _OP_CHUNK else \
                    at > damaged and _whole_metadata(f, at, size):
                return at
        pos += len(block)
    return None


def _whole_metadata(f: IO[bytes], pos: int, size: int) -> bool:
    """Whether a metadata record at ``pos`` parses to exactly its length and is followed by a plausible record."""
    f.seek(pos)
    opcode, length = _RECORD.unpack(f.read(_RECORD.size).ljust(_RECORD.size, b"\0"))
    end = pos + _RECORD.size + length
    if opcode != _OP_METADATA or end + _RECORD.size > size or length > _MAX_METADATA:
        return False
    f.seek(end)  # the cheap test first: a plausible record must follow
    following, following_length = _RECORD.unpack(f.read(_RECORD.size))
    if not 0 < following <= _OP_DATA_END or end + _RECORD.size + following_length > size:
        return False
    f.seek(pos + _RECORD.size)
    stream = ReadDataStream(io.BytesIO(f.read(length)))
    try:
        Metadata.read(stream)
    except _CHECK_ERRORS:
        return False
    return stream.count == length


def _whole_chunk(f: IO[bytes], pos: int, size: int) -> bool:
    f.seek(pos)
    opcode, length = _RECORD.unpack(f.read(_RECORD.size).ljust(_RECORD.size, b"\0"))
    if opcode != _OP_CHUNK or pos + _RECORD.size + length > size or _chunk_times(f, pos, length) is None:
        return False
    try:
        split_records(chunk_records(f, pos, _RECORD.size + length), {}, {})
    except _CHECK_ERRORS:
        return False
    return True


def _check_data_end(f: IO[bytes], pos: int, end: int, size: int, layout: Layout) -> None:
    """DataEnd's CRC of the data section, when it has one; and a file that stops there was cut short."""
    f.seek(pos + _RECORD.size)
    body = f.read(4)
    crc = struct.unpack("<I", body)[0] if len(body) == 4 else 0
    if crc and crc_of(f, 0, pos) != crc:
        layout.damage.append((0, 0, ChunkError("the data section fails its CRC check")))
    f.seek(max(0, size - len(MAGIC)))
    if size < end + len(MAGIC) or f.read(len(MAGIC)) != MAGIC:
        layout.damage.append((end, size - end, EndOfFile()))


def crc_of(f: IO[bytes], start: int, end: int) -> int | None:
    """The CRC-32 of bytes ``[start, end)`` of ``f``, read in blocks; None when the file ends first."""
    f.seek(start)
    left, running = end - start, 0
    while left > 0:
        block = f.read(min(left, 1 << 20))
        if not block:
            return None
        running, left = crc32(block, running), left - len(block)
    return running
