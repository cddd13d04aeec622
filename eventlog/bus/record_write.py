"""How the recorder writes its messages: each validated against its schema and counted in its topic's stats.

A message of an eventlog topic must decode as its schema (JSON, or protobuf of Foxglove's types with the header's
seq in the sample's attachment) with an in-range header, on a topic that keeps one schema and encoding; anything
else is kept whole on ``eventlog/_invalid``, its loss counted once. A JSON event of a schema this recorder has no
plugin for is written as it came, its header checked, with the schema its publisher serves (``eventlog.Publisher``
and players do). A foreign topic's samples are written as they come with the schema a player serves. Runs of one
topic's messages are checked and written as one batch (``write_run``); one that needs a look of its own goes one by
one (``write``), which finds what is wrong.
"""

from __future__ import annotations

from collections.abc import Callable

import zenoh

from eventlog.bus.record_queue import Queued, TopicStats
from eventlog.bus.record_runs import count_run, count_seqs, count_written, run_end, run_headers
from eventlog.bus.session import schema_key
from eventlog.files.codec import (
    JSON,
    PROTOBUF,
    decodable,
    decode_header,
    encode,
    event_type,
    header_problem,
    json_header,
)
from eventlog.files.protobuf import seq_of
from eventlog.files.writer import LogWriter
from schemas import MAX_STAMP_NS, Header, InvalidMessage, topics

SCHEMA_QUERY_S = 0.5
"""How long the writer waits for a player to serve a foreign schema."""
EVENTLOG_PREFIX = "eventlog/"
"""Topics under this prefix carry eventlog events only; others are foreign."""


class MessageWriter:
    """Writes messages into the open file (``writer``, None between snapshot files), counting each in the stats
    ``stats_of`` gives (None: the topic is refused, counted there); ``split_due(file bytes, first, last receive
    time)`` says when a run must go one by one so the file splits where it is full."""

    def __init__(self, session: zenoh.Session, stats_of: Callable[[str], TopicStats | None],
                 split_due: Callable[[int, int, int], bool], refused: dict[str, int], max_schemas: int,
                 schema_bytes: int):
        self.writer: LogWriter | None = None
        self._session = session
        self._stats_of = stats_of
        self._split_due = split_due
        self.refused = refused
        """Shared with the recorder: ``schemas`` counts samples refused past ``max_schemas`` and announcements
        past ``schema_bytes``."""
        self.max_schemas = max_schemas
        self.schema_bytes = schema_bytes
        """At most this much announced schema data is kept (for the files that may still use it)."""
        self._kept_bytes = 0
        self.schemas: dict[str, tuple[str, bytes]] = {}
        """Foreign schema name -> (schema encoding, data), as served by a player (or unknown: "", b"")."""
        self.last_seq: dict[str, int] = {}
        """Each eventlog topic's last seq written (a snapshot file starts it again)."""
        self._clock_offset_ns: int | None = None
        """Header stamp minus receive time of the first message written: maps a receive time onto the session's
        clock."""

    def schema_announced(self, name: str, encoding: str, data: bytes) -> None:
        """A player's schema, before the first message that uses it (the first announcement of a name counts)."""
        if name in self.schemas or len(self.schemas) >= self.max_schemas:
            return
        if self._kept_bytes + len(data) > self.schema_bytes:
            self.refused["schemas"] += 1  # its messages are recorded as of an unknown schema
            return
        self.schemas[name] = (encoding, data)
        self._kept_bytes += len(data)

    def _file(self) -> LogWriter:
        """The open file's writer (samples are only written while a file is open)."""
        assert self.writer is not None, "no file open"
        return self.writer

    def write_runs(self, samples: list[Queued]) -> None:
        """Write messages in order: each run as one batch when it can be, else one by one (a snapshot's ring)."""
        i = 0
        while i < len(samples):
            end = run_end(samples, i)
            if end - i == 1 or not self.write_run(samples[i:end]):
                for sample in samples[i:end]:
                    self.write(sample)
            i = end

    def write_run(self, run: list[Queued]) -> bool:
        """Write a run as one batch when nothing in it needs a look of its own: each decodes with an in-range
        header, the topic is known and takes them, the file neither splits nor reaches its size limit. False when
        something does (nothing written)."""
        writer = self.writer
        first = run[0]
        key, schema, encoding = first.key, first.schema, first.encoding
        stats = self._stats_of(key)
        if writer is None or stats is None or key == topics.INVALID or \
                not key.startswith(EVENTLOG_PREFIX) or not decodable(schema, encoding) or \
                event_type(schema) is None or stats.schema not in ("", schema) or \
                writer.encoding(key) not in (None, encoding):
            return False
        payloads = [s.payload for s in run]
        payload_bytes = sum(map(len, payloads))
        bound = writer.size_bound(payload_bytes, len(run))
        # a run that would fill the file goes one by one, so the split falls where the limit is (an empty file too:
        # a whole run queued before the writer woke would otherwise make one file past --max-bytes)
        if (writer.size_limit is not None and bound > writer.size_limit) or \
                self._split_due(bound - writer.reserve, first.received_ns, run[-1].received_ns):
            return False
        checked = run_headers(run, payloads)
        if checked is None:
            return False
        stamps, seqs = checked
        received = [s.received_ns for s in run]
        channel = writer.channel(key, schema, message_encoding=encoding)
        writer.write_batch([channel] * len(run), payloads, stamps, received, seqs)
        count_run(stats, run, stamps, seqs, self.last_seq.get(key), payload_bytes)
        self.last_seq[key] = seqs[-1]
        if self._clock_offset_ns is None:
            self._clock_offset_ns = stamps[0] - received[0]
        return True

    def write(self, sample: Queued) -> None:
        stats = self._stats_of(sample.key)
        if stats is None:
            return
        if sample.key == topics.INVALID:
            self._write_invalid(sample, stats,
                                f"{topics.INVALID} is the recorder's own channel; nothing may publish on it")
            return
        if not sample.key.startswith(EVENTLOG_PREFIX):
            self._write_foreign(sample, stats)
            return
        registered = decodable(sample.schema, sample.encoding) and event_type(sample.schema) is not None
        if not registered and not (sample.encoding == JSON and sample.schema):
            reason = "no schema name" if sample.encoding == JSON else \
                f"unsupported encoding {sample.encoding!r} for schema {sample.schema!r}"
            self._write_invalid(sample, stats, reason)
            return
        try:
            seq = seq_of(sample.attachment) if sample.encoding == PROTOBUF else 0
            # a schema this recorder has no plugin for is kept as it came, its header checked (a lab's sensor
            # recorded on a machine without the lab's package)
            header = decode_header(sample.schema, sample.payload, sample.encoding, seq) if registered else \
                json_header(sample.payload)
        except (ValueError, RecursionError) as e:  # msgspec.DecodeError is a ValueError; JSON nested too deeply
            unknown = "" if registered else f" (schema {sample.schema!r} has no plugin here: its header is checked)"
            self._write_invalid(sample, stats, f"{e}{unknown}")
            return
        problem = header_problem(header)
        if problem:
            self._write_invalid(sample, stats, problem, header.seq)
            return
        if stats.schema and stats.schema != sample.schema:
            self._write_invalid(sample, stats, f"schema {sample.schema} on a topic recorded as {stats.schema}",
                                header.seq)
            return
        if self._file().encoding(sample.key) not in (None, sample.encoding):
            self._write_invalid(sample, stats, f"{sample.encoding} message on a topic recorded as "
                                f"{self._file().encoding(sample.key)}", header.seq)
            return
        if registered:
            channel = self._file().channel(sample.key, sample.schema, message_encoding=sample.encoding)
        else:
            known = self._foreign_schema(sample.schema)  # as its publisher serves it
            if known is None:
                self.refused["schemas"] += 1
                return
            channel = self._file().channel(sample.key, sample.schema, schema_encoding=known[0], schema_data=known[1],
                                           message_encoding=JSON)
        self._file().write_bytes(channel, sample.payload, header.stamp_ns, sample.received_ns, header.seq)
        self._count_sequence(sample, header.seq, stats)
        self._counted(sample, stats, header.stamp_ns)
        if self._clock_offset_ns is None:
            self._clock_offset_ns = header.stamp_ns - sample.received_ns

    def _write_foreign(self, sample: Queued, stats: TopicStats) -> None:
        """A sample on a foreign topic: written as it came, stamped with its arrival, its schema as served."""
        encoding = self._file().encoding(sample.key) or sample.encoding
        if (stats.messages and stats.schema != sample.schema) or encoding != sample.encoding:
            self._write_invalid(sample, stats, f"{sample.encoding};{sample.schema} on a topic recorded as "
                                f"{encoding};{stats.schema}")
            return
        known = self._foreign_schema(sample.schema)
        if known is None:
            self.refused["schemas"] += 1
            return
        schema_encoding, schema_data = known
        channel = self._file().channel(sample.key, sample.schema, schema_encoding=schema_encoding,
                                       schema_data=schema_data, message_encoding=sample.encoding)
        try:
            seq = seq_of(sample.attachment)  # a player's samples carry the recorded sequence
        except ValueError:
            seq = stats.messages
        self._file().write_bytes(channel, sample.payload, sample.received_ns, sample.received_ns, seq)
        self._counted(sample, stats, sample.received_ns)

    def _foreign_schema(self, name: str) -> tuple[str, bytes] | None:
        """(schema encoding, data) of a foreign schema: as a player announced it, else asked once of whoever serves
        it (a player that started before this recorder); None when the recording already has ``max_schemas``."""
        known = self.schemas.get(name)
        if known is not None:
            return known
        if len(self.schemas) >= self.max_schemas:
            return None
        known = ("", b"")
        if name:
            for reply in self._session.get(schema_key(name), timeout=SCHEMA_QUERY_S):
                if reply.ok is not None and reply.ok.attachment is not None:
                    known = (reply.ok.attachment.to_bytes().decode(errors="replace"), reply.ok.payload.to_bytes())
                    break
        self.schemas[name] = known
        return known

    def _counted(self, sample: Queued, stats: TopicStats, stamp_ns: int) -> None:
        count_written(stats, sample.schema, 1, len(sample.payload), stamp_ns, stamp_ns, sample.received_ns)

    def _count_sequence(self, sample: Queued, seq: int, stats: TopicStats) -> None:
        """``count_seqs`` for one message, which becomes its topic's last seq."""
        count_seqs(stats, [sample], [seq], self.last_seq.get(sample.key))
        self.last_seq[sample.key] = seq

    def _write_invalid(self, sample: Queued, stats: TopicStats, error: str, seq: int = -1) -> None:
        """Keep a sample that is no valid event on the invalid channel, logged at its receive time on the session's
        clock; on an eventlog topic its seq (the header's when it has a valid one, else the attachment's), when
        past the topic's last, still advances the topic's sequence: the loss is counted once, as invalid, not also
        as a gap (and an invalid payload never counts as a restart)."""
        invalid = self._stats_of(topics.INVALID)
        assert invalid is not None  # the invalid channel is never refused
        stamp_ns = min(max(0, sample.received_ns + (self._clock_offset_ns or 0)), MAX_STAMP_NS)
        event = InvalidMessage(header=Header(seq=invalid.messages, stamp_ns=stamp_ns, frame_id=""),
                               topic=sample.key, schema=sample.schema, error=error, payload=sample.payload)
        data = encode(event)
        channel = self._file().channel(topics.INVALID, InvalidMessage.__schema__)
        self._file().write_bytes(channel, data, stamp_ns, sample.received_ns, invalid.messages)
        if sample.key.startswith(EVENTLOG_PREFIX) and sample.key != topics.INVALID:
            if seq < 0:
                try:
                    seq = seq_of(sample.attachment)
                except ValueError:
                    pass
            if seq > self.last_seq.get(sample.key, -1):
                self._count_sequence(sample, seq, stats)
        stats.invalid += 1
        invalid.schema = InvalidMessage.__schema__
        invalid.messages += 1
        invalid.bytes += len(data)
