"""Fast reading of an indexed MCAP's chunks: decompress, check, and split into message tuples.

The ``mcap`` library parses every record into a Python object and merges messages one by one
through a heap; for replay that is most of the reading time. Here a chunk is decompressed once,
its message headers are read with one ``struct`` call each, and each chunk is sorted at C speed
(``eventlog.files.merge`` merges the chunks whose time ranges overlap).

Decompression is bounded: a chunk declaring more than ``chunk_limit()`` bytes is refused before
anything is allocated, and no chunk yields more than it declares (a decompression bomb stops there).
Splitting is bounded too: a message costs ``MESSAGE_BYTES`` of Python objects beside its bytes, so a
chunk whose uncompressed size plus its messages' cost passes the limit is refused as it is split.
"""

from __future__ import annotations

import io
import struct
from typing import IO

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Schema

from eventlog.files.compress import per_thread
from eventlog.files.crc import crc32

_RECORD = struct.Struct("<BQ")
_MESSAGE = struct.Struct("<HIQQ")
_CHUNK_HEAD = struct.Struct("<QQQI")
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = (int(o) for o in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE,
                                                                   Opcode.CHUNK))
"""mcap's opcodes as plain ints for the per-record loop."""
_zstd = per_thread(zstandard.ZstdDecompressor)
DEFAULT_CHUNK_LIMIT_MB = 512
_limit_mb = {"mb": float(DEFAULT_CHUNK_LIMIT_MB)}

MESSAGE_BYTES = 256
"""What one message split out of a chunk holds in Python objects beside its data: the tuple (80 B), three
large ints (96 B), the bytes object's header (33 B) and its list slot (8 B), rounded up (measured ~220 B)."""
_CHECK_EVERY = 4096
RawMessage = tuple[int, int, int, int, bytes]
"""(log_time, channel_id, sequence, publish_time, data)."""


class ChunkError(ValueError):
    """A chunk that cannot be read: bad CRC, unknown compression, or broken records."""


class ChunkOverLimit(ChunkError):
    """A chunk declaring more uncompressed bytes than ``--max-chunk-mb`` allows: not read, whether whole or not."""


def set_chunk_limit(megabytes: float) -> None:
    """The most bytes one chunk may declare uncompressed (``eventlog --max-chunk-mb``)."""
    _limit_mb["mb"] = megabytes


def chunk_limit() -> int:
    """The limit in bytes."""
    return int(_limit_mb["mb"] * (1 << 20))


def chunk_limit_mb() -> float:
    """The limit as it was given, in MB."""
    return _limit_mb["mb"]


def decompress(compression: str, data: bytes, size: int, where: str) -> bytes:
    """A chunk's ``data`` uncompressed; refused when it declares over the limit or holds more than ``size``."""
    if size > chunk_limit():
        raise ChunkOverLimit(f"{where} declares {size} bytes uncompressed, over the limit of "
                             f"{chunk_limit_mb():g} MB (eventlog --max-chunk-mb raises it)")
    try:
        if compression == "zstd":
            with _zstd().stream_reader(data, read_across_frames=True) as stream:
                out = stream.read(size + 1)
        elif compression == "lz4":
            out = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size + 1)
        elif compression:
            raise ChunkError(f"{where} uses unknown compression {compression!r}")
        else:
            out = data
    except (zstandard.ZstdError, RuntimeError) as e:
        raise ChunkError(f"{where} does not decompress: {e}") from None
    if len(out) != size:
        raise ChunkError(f"{where} decompresses to {'more' if len(out) > size else len(out)} bytes, "
                         f"not the {size} it declares")
    return out


def chunk_records(f: IO[bytes], offset: int, length: int, validate_crc: bool = True) -> bytes:
    """The uncompressed records of the chunk record of ``length`` bytes at ``offset``."""
    end = f.seek(0, io.SEEK_END)
    if offset + length > end:
        raise ChunkError(f"no chunk at offset {offset} (the index points past the end)")
    f.seek(offset)
    raw = f.read(length)
    if len(raw) < length or length < 9 + _CHUNK_HEAD.size + 12 or raw[0] != _OP_CHUNK:
        raise ChunkError(f"no chunk at offset {offset}")
    _, _, size, crc = _CHUNK_HEAD.unpack_from(raw, 9)
    pos = 9 + _CHUNK_HEAD.size
    (name_len,) = struct.unpack_from("<I", raw, pos)
    if pos + 4 + name_len + 8 > length:
        raise ChunkError(f"chunk at offset {offset} has a broken header")
    compression = raw[pos + 4:pos + 4 + name_len].decode(errors="replace")
    pos += 4 + name_len
    (data_len,) = struct.unpack_from("<Q", raw, pos)
    data = decompress(compression, raw[pos + 8:pos + 8 + data_len], size, f"chunk at offset {offset}")
    if validate_crc:
        check_crc(data, crc, f"chunk at offset {offset}")
    return data


def check_crc(data: bytes, crc: int, where: str) -> None:
    """Refuse a chunk whose uncompressed records do not match its CRC (0: none to check)."""
    if crc and crc32(data) != crc:
        raise ChunkError(f"{where} fails its CRC check")


def split_records(data: bytes, channels: dict[int, Channel], schemas: dict[int, Schema]) -> list[RawMessage]:
    """The messages of an uncompressed chunk; schema and channel records in it are added to the maps."""
    found: list[RawMessage] = []
    pos, end = 0, len(data)
    most = (chunk_limit() - end) // MESSAGE_BYTES
    """The messages whose cost, with the chunk's bytes, stays within the limit."""
    counting = end // (_RECORD.size + _MESSAGE.size) > most  # else even records of empty messages cannot pass it
    while pos < end:
        if counting and len(found) % _CHECK_EVERY == 0 and len(found) > most:
            raise ChunkError(f"a chunk of {end} bytes holds over {most} messages: its messages would take over the "
                             f"limit of {chunk_limit() >> 20} MB to hold (eventlog --max-chunk-mb raises it)")
        opcode, length = _RECORD.unpack_from(data, pos)
        body = pos + _RECORD.size
        pos = body + length
        if pos > end:
            raise ChunkError("a record runs past the end of its chunk")
        if opcode == 0:  # reserved: what a chunk of zeros holds, millions of empty records to no end
            raise ChunkError("a record has the reserved opcode 0")
        if opcode == _OP_MESSAGE:
            channel_id, sequence, log_time, publish_time = _MESSAGE.unpack_from(data, body)
            found.append((log_time, channel_id, sequence, publish_time, data[body + _MESSAGE.size:pos]))
        elif opcode == _OP_CHANNEL:
            channel = Channel.read(ReadDataStream(io.BytesIO(data[body:pos])))
            channels.setdefault(channel.id, channel)
        elif opcode == _OP_SCHEMA:
            schema = Schema.read(ReadDataStream(io.BytesIO(data[body:pos])))
            schemas.setdefault(schema.id, schema)
    return found
