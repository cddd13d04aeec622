"""Runs of messages the recorder writes as one batch: finding them in its queue, checking them together, counting
them. A run is messages in a row on one topic in one schema and encoding; when any of them needs a look of its own
(``run_headers`` returns None), the recorder takes them one by one instead.
"""

from __future__ import annotations

from eventlog.bus.record_queue import Queued, TopicStats
from eventlog.files.codec import PROTOBUF, decode_header, json_decoder
from eventlog.files.protobuf import seq_of
from schemas import MAX_STAMP_NS

RUN_LIMIT = 4096
"""The most messages written as one batch (``Recorder._take_run``)."""


def run_end(batch: list[Queued], start: int) -> int:
    """The end of the run of messages from ``start`` on one topic in one schema and encoding (at most RUN_LIMIT)."""
    first = batch[start]
    end, stop = start + 1, min(len(batch), start + RUN_LIMIT)
    key, schema, encoding = first.key, first.schema, first.encoding
    while end < stop and (s := batch[end]).key == key and s.schema == schema and s.encoding == encoding and \
            s.last_seq is None and s.schema_data is None:  # a message (``Queued.is_message``)
        end += 1
    return end


def run_headers(run: list[Queued], payloads: list[bytes]) -> tuple[list[int], list[int]] | None:
    """The header stamps and seqs of a run of messages of a registered schema (``payloads`` theirs); None when one
    does not decode or its header is out of range (seq below 0, stamp outside [0, MAX_STAMP_NS])."""
    first = run[0]
    schema, encoding = first.schema, first.encoding
    try:
        if encoding == PROTOBUF:
            headers = [decode_header(schema, s.payload, encoding, seq_of(s.attachment)) for s in run]
        else:
            decoder = json_decoder(schema)
            assert decoder is not None  # a registered schema
            headers = [decoder.decode(p).header for p in payloads]
    except (ValueError, RecursionError):  # msgspec.DecodeError is a ValueError; JSON nested too deeply
        return None
    stamps, seqs = [h.stamp_ns for h in headers], [h.seq for h in headers]
    if min(stamps) < 0 or max(stamps) > MAX_STAMP_NS or min(seqs) < 0:
        return None
    return stamps, seqs


def count_run(stats: TopicStats, run: list[Queued], stamps: list[int], seqs: list[int], last: int | None,
              payload_bytes: int) -> None:
    """Count a written run in its topic's stats: its seqs after ``last`` (``count_seqs``), messages, bytes, time
    span."""
    count_seqs(stats, run, seqs, last)
    count_written(stats, run[0].schema, len(run), payload_bytes, min(stamps), max(stamps), run[-1].received_ns)


def count_seqs(stats: TopicStats, run: list[Queued], seqs: list[int], last: int | None) -> None:
    """Seq gaps after ``last`` (the topic's previous seq) not explained by the queue drops (or refusals) before
    each message: lost upstream; and restarts, where the seq went back."""
    for sample, seq in zip(run, seqs):
        if last is not None:
            if seq > last + 1:
                stats.gaps += max(0, seq - last - 1 - sample.dropped_before)
            elif seq <= last:
                stats.restarts += 1
        last = seq


def count_written(stats: TopicStats, schema: str, messages: int, payload_bytes: int, low_ns: int, high_ns: int,
                  received_ns: int) -> None:
    """Count written messages in their topic's stats: schema, messages, bytes, stamps from ``low_ns`` to
    ``high_ns``, the last received at ``received_ns``."""
    stats.schema = schema
    stats.messages += messages
    stats.bytes += payload_bytes
    stats.first_ns = low_ns if stats.first_ns is None else min(stats.first_ns, low_ns)
    stats.last_ns = high_ns if stats.last_ns is None else max(stats.last_ns, high_ns)
    stats.last_receive_ns = received_ns
