"""Writing events into an MCAP log: protobuf (Foxglove's types) or JSON messages with their schemas, zstd chunks,
full indexes (``eventlog.files.mcap_writer``: mcap.Writer's bytes, batches, chunks compressed on worker threads)."""

from __future__ import annotations

import fcntl
import functools
import json
import os
import stat
import subprocess
import threading
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import IO, Concatenate, ParamSpec, TypeVar

import msgspec
from mcap.records import Channel, Schema

from eventlog import __version__
from eventlog.errors import EventlogError
from eventlog.files import protobuf
from eventlog.files.codec import JSON, PROTOBUF, encode, encode_json, event_type
from eventlog.files.codec import message_encoding as message_encoding_of
from eventlog.files.compress import CompressionPool
from eventlog.files.mcap_writer import McapWriter
from eventlog.files.size import SizeBudget, SizeLimitReached
from eventlog.files.storage import is_url, open_url
from schemas import Event, json_schema

PROFILE = "eventlog"
LIBRARY = f"eventlog {__version__}"
CHUNK_SPAN_NS = 1_000_000_000
"""A chunk is closed once it spans this much log time, so a killed writer loses at most that."""
CHUNK_BYTES = 4 * 1024 * 1024
SESSION_METADATA = "session"
COMPRESSIONS = {"zstd": "zstd", "lz4": "lz4", "none": ""}
"""Chunk compressions by the name the options take: their names in the chunk records."""
RECORDING_METADATA = "recording"
"""Per topic: what the recorder received, wrote and lost (the losses ``info`` shows)."""
RECORDER_METADATA = "recorder"
"""The recorder's own figures: write latency percentiles, peak queue fill."""
P = ParamSpec("P")
R = TypeVar("R")


def _open_and_locked(method: Callable[Concatenate[LogWriter, P], R]) -> Callable[Concatenate[LogWriter, P], R]:
    """One writer call at a time (threads may share a writer), refused once the writer is closed."""
    @functools.wraps(method)
    def locked(self: LogWriter, *args: P.args, **kwargs: P.kwargs) -> R:
        with self._lock:
            if self._closed:
                raise EventlogError(f"{self.name}: the writer is closed")
            return method(self, *args, **kwargs)
    return locked


MAX_TIME_NS = 2**64 - 1
"""The latest log or publish time an MCAP record holds (uint64 ns)."""


def _check_time(name: str, value: object) -> None:
    if not isinstance(value, int) or not 0 <= value <= MAX_TIME_NS:
        raise EventlogError(f"{name} {value!r} is not a time in ns from 0 to 2^64 - 1")


class LogWriter:
    """An MCAP file being written: one channel per topic, one schema per event type.

    Every option that changes the bytes is fixed, so the same events give the same file. With a
    ``size_limit``, a message that would leave too little room to close the file within it (keeping
    ``reserve`` bytes for the caller's last records) raises ``SizeLimitReached`` instead. With
    ``compress_threads``, closed chunks are compressed on that many threads while the next fills (the same bytes).
    Threads may share a writer (one call at a time); a call it refuses (``EventlogError``) writes nothing, and
    once closed it refuses every write. An existing file is not replaced unless ``overwrite`` says so.
    """

    def __init__(self, output: str | Path | IO[bytes], *, chunk_bytes: int = CHUNK_BYTES,
                 compression: str = "zstd", size_limit: int | None = None, compress_threads: int = 0,
                 overwrite: bool = False):
        if compression not in COMPRESSIONS:
            raise EventlogError(f"compression {compression!r}: not one of {', '.join(COMPRESSIONS)}")
        for name, value, low in (("chunk_bytes", chunk_bytes, 1), ("compress_threads", compress_threads, 0)):
            if not isinstance(value, int) or value < low:
                raise EventlogError(f"{name} must be a whole number >= {low}, not {value!r}")
        if not isinstance(output, (str, Path)) and not hasattr(output, "write"):
            raise EventlogError(f"{output!r}: not a path, URL or binary file to write")
        self.name = str(output) if isinstance(output, (str, Path)) else getattr(output, "name", "stream")
        """What is written: the path or URL as given (a stream's name)."""
        self._local = isinstance(output, (str, Path)) and not is_url(output)
        """Whether the file is on the local disk (``abandon`` can cut it back)."""
        if self._local and not overwrite and Path(output).is_file():  # type: ignore[arg-type]
            raise EventlogError(f"{output}: already exists (overwrite=True replaces it)")
        try:
            self._file: IO[bytes] | None = (open_url(output, "wb") if is_url(output) else _open_alone(output)) \
                if isinstance(output, (str, Path)) else None
        except IsADirectoryError:
            raise EventlogError(f"{output}: is a directory") from None
        except OSError as e:
            raise EventlogError(f"{output}: cannot write: {e.strerror or e}") from None
        self._stream: IO[bytes] = self._file or output  # type: ignore[assignment]
        self._lock = threading.RLock()
        self._closed = False
        self.size_limit = size_limit
        self.reserve = 0
        self._budget = SizeBudget(chunk_bytes)
        self._flushed_at = 0
        self._pool: CompressionPool | None = CompressionPool(compress_threads) if compress_threads else None
        self._writer = McapWriter(self._stream, chunk_size=chunk_bytes, compression=COMPRESSIONS[compression],
                                  pool=self._pool)
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._schemas: dict[tuple[str, str, bytes], int] = {}
        self._channels: dict[str, tuple[int, str, str]] = {}
        self._channel_ids: set[int] = set()
        self._chunk_start_ns: int | None = None
        self.message_count = 0

    @_open_and_locked
    def channel(self, topic: str, schema: str, *, schema_encoding: str = "jsonschema",
                schema_data: bytes | None = None, message_encoding: str | None = None,
                metadata: Mapping[str, str] | None = None) -> int:
        """The channel id of ``topic``, registering it (and its schema) on first use.

        A registered event type gets its own schema record for ``message_encoding`` (by default its
        schema's: protobuf for Foxglove's types, JSON for the rest); a foreign one is copied as given
        (JSON unless told). A topic keeps the schema and encoding it was first registered with.
        """
        for name, value in (("topic", topic), ("schema", schema), ("schema encoding", schema_encoding)):
            if not isinstance(value, str) or (name == "topic" and not value):
                raise EventlogError(f"{name} {value!r}: not a{' non-empty' if name == 'topic' else ''} string")
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in (metadata or {}).items()):
            raise EventlogError(f"{topic}: channel metadata must map strings to strings, not {metadata!r}")
        known = self._channels.get(topic)
        if known is not None:
            if known[1:] != (schema, message_encoding or known[2]):
                raise EventlogError(f"topic {topic} is written as {known[1]} ({known[2]}) and {schema} "
                                    f"({message_encoding})")
            return known[0]
        if schema_data is None:
            event_class = event_type(schema)
            if event_class is None:
                schema_encoding, schema_data = "", b""
            else:
                message_encoding = message_encoding or message_encoding_of(schema)
                schema_encoding, schema_data = schema_record(event_class, message_encoding)
        message_encoding = message_encoding or JSON
        key = (schema, schema_encoding, schema_data)
        schema_id = self._schemas.get(key)
        if schema_id is None and (schema or schema_data):
            schema_id = self._writer.register_schema(schema, schema_encoding, schema_data)
            self._schemas[key] = schema_id
            self._budget.registered(Schema(id=schema_id, name=schema, encoding=schema_encoding, data=schema_data))
        channel_id = self._writer.register_channel(topic, message_encoding, schema_id or 0, dict(metadata or {}))
        self._budget.registered(Channel(id=channel_id, topic=topic, message_encoding=message_encoding,
                                        metadata=dict(metadata or {}), schema_id=schema_id or 0))
        self._channels[topic] = (channel_id, schema, message_encoding)
        self._channel_ids.add(channel_id)
        return channel_id

    def encoding(self, topic: str) -> str | None:
        """The message encoding ``topic`` is written in, None before its channel is registered."""
        known = self._channels.get(topic)
        return None if known is None else known[2]

    @_open_and_locked
    def write(self, topic: str, event: Event, *, publish_time: int | None = None,
              message_encoding: str | None = None) -> None:
        """Write one event (in its schema's encoding unless told: JSON for a Foxglove type written as before);
        its header stamp is the log time, its seq the MCAP sequence (a JSON event's seq past 2^32 - 1 is kept
        whole in its payload, the MCAP sequence wraps). An event that does not fit its schema (a NaN, a field of
        the wrong type) is refused before anything is written."""
        if not isinstance(topic, str) or not topic:
            raise EventlogError(f"{topic!r}: not a topic")
        if not isinstance(event, Event):
            raise EventlogError(f"{topic}: a {type(event).__name__} is not an event (a schemas.Event)")
        schema = type(event).__schema__
        encoding = self.encoding(topic) or message_encoding or message_encoding_of(schema)
        try:
            data = encode_json(event) if encoding == JSON else encode(event)
        except ValueError as e:
            raise EventlogError(f"{topic}: {e}") from None
        header = event.header
        publish = header.stamp_ns if publish_time is None else publish_time
        _check_time(f"{topic}: header stamp_ns", header.stamp_ns)
        _check_time(f"{topic}: publish time", publish)
        if header.seq < 0 or (encoding != JSON and header.seq > protobuf.MAX_SEQ):
            raise EventlogError(f"{topic}: seq {header.seq} does not fit the MCAP sequence that carries it "
                                f"(0 to {protobuf.MAX_SEQ})")
        self._add(self.channel(topic, schema, message_encoding=message_encoding), data, header.stamp_ns, publish,
                  header.seq)

    @_open_and_locked
    def write_bytes(self, channel_id: int, data: bytes, log_time: int, publish_time: int, sequence: int) -> None:
        """Write one already encoded message on a channel from ``channel``."""
        self._check_messages([channel_id], [log_time], [publish_time])
        if not isinstance(data, (bytes, bytearray, memoryview)) or not isinstance(sequence, int):
            raise EventlogError(f"a message is bytes with a whole-number sequence, not {type(data).__name__} and "
                                f"{sequence!r}")
        self._add(channel_id, data, log_time, publish_time, sequence)

    def _add(self, channel_id: int, data: bytes, log_time: int, publish_time: int, sequence: int) -> None:
        """``write_bytes`` of a message already checked."""
        if self._chunk_start_ns is None:
            self._chunk_start_ns = log_time
        elif abs(log_time - self._chunk_start_ns) >= CHUNK_SPAN_NS:
            self._close_chunk()
            self._chunk_start_ns = log_time
        if self.size_limit is not None and self.size_bound(len(data)) > self.size_limit:
            raise SizeLimitReached(self.size_limit)
        self._writer.add_message(channel_id, log_time, data, publish_time, sequence)
        self._budget.message(len(data))
        self.message_count += 1

    @_open_and_locked
    def write_batch(self, channels: list[int], datas: Sequence[bytes], log_times: Sequence[int],
                    publish_times: Sequence[int], sequences: Sequence[int]) -> None:
        """Write already encoded messages in this order, as ``write_bytes`` one by one would (the same chunks,
        closed at the same span): in pieces within a chunk's span when they fit the size limit whole, else
        message by message (the first that does not fit raises)."""
        if not len(channels) == len(datas) == len(log_times) == len(publish_times) == len(sequences):
            raise EventlogError("a batch's channels, data, times and sequences differ in length")
        if not datas:
            return
        self._check_messages(channels, log_times, publish_times)
        if self.size_limit is not None and self.size_bound(sum(map(len, datas)), len(datas)) > self.size_limit:
            for message in zip(channels, datas, log_times, publish_times, sequences):
                self._add(*message)
            return
        done = 0
        while done < len(datas):
            start = log_times[done] if self._chunk_start_ns is None else self._chunk_start_ns
            rest = log_times[done:]
            end = len(datas) if max(rest) - start < CHUNK_SPAN_NS and start - min(rest) < CHUNK_SPAN_NS else \
                next(i for i in range(done, len(datas)) if abs(log_times[i] - start) >= CHUNK_SPAN_NS)
            if end == done:  # the first message is past the chunk's span: it starts the next chunk
                self._close_chunk()
                continue
            self._chunk_start_ns = start
            self._writer.add_messages(channels[done:end], datas[done:end], log_times[done:end],
                                      publish_times[done:end], sequences[done:end])
            self._budget.messages(end - done, sum(map(len, datas[done:end])))
            self.message_count += end - done
            done = end

    def _check_messages(self, channels: Sequence[int], log_times: Sequence[int],
                        publish_times: Sequence[int]) -> None:
        """Refuse messages on a channel not registered here, or at a time outside [0, 2^64 - 1] ns."""
        unknown = set(channels) - self._channel_ids
        if unknown:
            raise EventlogError(f"{self.name}: no channel {min(unknown, key=str)!r} registered (``channel`` gives "
                                "the ids)")
        for name, times in (("log time", log_times), ("publish time", publish_times)):
            low, high = min(times), max(times)
            _check_time(name, low)
            _check_time(name, high)

    def size_bound(self, payload_bytes: int = 0, messages: int | None = None) -> int:
        """The most bytes the file can take once closed after ``messages`` more messages (one when
        ``payload_bytes`` is not 0) of ``payload_bytes`` in all."""
        return (self._writer.position + self._writer.queued_bound + self.reserve
                + self._budget.to_close(payload_bytes, messages))

    def _close_chunk(self) -> None:
        """Close the chunk in progress at its span, not waiting for the chunks still compressing (``flush`` does)."""
        self._writer.close_chunk()
        self._chunk_start_ns = None
        self._budget.chunk_closed()

    @_open_and_locked
    def flush(self) -> None:
        """Close the chunk in progress and push everything written so far to the file."""
        self._writer.flush()
        self._chunk_start_ns = None
        self._budget.chunk_closed()
        self._flushed_at = self._writer.position

    @_open_and_locked
    def metadata(self, name: str, values: Mapping[str, str]) -> None:
        """Add a metadata record (string keys and values)."""
        self._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})
        self._budget.metadata(name)

    @_open_and_locked
    def attachment(self, name: str, data: bytes, media_type: str, log_time: int = 0,
                   create_time: int | None = None) -> None:
        """Add an attachment record (created at ``log_time`` unless ``create_time`` says otherwise)."""
        self._writer.add_attachment(log_time if create_time is None else create_time, log_time, name, media_type,
                                    data)
        self._budget.attachment(name, media_type)

    def close(self) -> None:
        """Write the summary and footer and close the file (once: closing again does nothing)."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                self._writer.finish()
            finally:
                try:
                    self._stop_pool()
                finally:
                    if self._file is not None:
                        self._file.close()

    def _stop_pool(self) -> None:
        if self._pool is not None:
            self._pool.close()

    def abandon(self) -> int:
        """After a failed write: close the file and cut it back to the end of its last flush, where it
        stops at a record boundary (``eventlog recover`` gives it a summary). Returns the bytes kept."""
        with self._lock:
            self._closed = True
        self._stop_pool()
        if self._file is None or not self._local:
            return self._flushed_at
        try:
            self._file.close()
        except OSError:
            pass  # the buffered rest failed again; the cut below drops it
        os.truncate(self.name, self._flushed_at)  # a local file: name is its path
        return self._flushed_at

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _schema_bytes(event_type: type[Event]) -> bytes:
    return json.dumps(json_schema(event_type), sort_keys=True, separators=(",", ":")).encode()


def _open_alone(path: str | Path) -> IO[bytes]:
    """``path`` opened to be written from its start once no other writer has it: a second recorder given the same
    path (``--force``) would otherwise empty the file under the first and interleave their bytes. The lock is
    advisory (flock), held until the file is closed."""
    f = open(os.open(path, os.O_WRONLY | os.O_CREAT, 0o666), "wb")  # not emptied before it is ours
    try:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        f.close()
        raise EventlogError(f"{path}: another writer has it open (a recorder writing it?)") from None
    except OSError:  # a file system without locks
        pass
    if stat.S_ISREG(os.fstat(f.fileno()).st_mode):
        f.truncate(0)
    return f


def schema_record(event_type: type[Event], message_encoding: str | None = None) -> tuple[str, bytes]:
    """(schema encoding, schema data) of an event type in a message encoding (by default its schema's):
    Foxglove's FileDescriptorSet for protobuf, our JSON Schema for JSON."""
    name = event_type.__schema__
    message_encoding = message_encoding or message_encoding_of(name)
    if message_encoding == JSON:
        return "jsonschema", _schema_bytes(event_type)
    if message_encoding == PROTOBUF and name in protobuf.SCHEMAS:
        return PROTOBUF, protobuf.schema_data(name)
    raise EventlogError(f"{name} has no schema for {message_encoding} messages")


def session_metadata(scenario: str, seed: int | None, extra: Mapping[str, object] | None = None) -> dict[str, str]:
    """The ``session`` metadata record: scenario, seed, eventlog version, git revision and extras."""
    values = {"scenario": scenario, "seed": "" if seed is None else str(seed),
              "eventlog_version": __version__, "git_revision": git_revision()}
    values.update({str(k): v if isinstance(v, str) else msgspec.json.encode(v).decode()
                   for k, v in (extra or {}).items()})
    return values


def git_revision() -> str:
    """The git revision of the eventlog source tree, or "" when it is not a checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5, env={**os.environ, "GIT_OPTIONAL_LOCKS": "0"})
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip() if out.returncode == 0 else ""
