"""The recorder: zenoh samples -> bounded queue -> MCAP file, losing nothing silently.

The intake (``record_intake``) hands samples over in batches, which go into a queue bounded in bytes (drops when it
is full, payloads over the size limit refused: both counted); a writer thread takes them off in runs and writes
them through ``record_write`` (each validated against its schema, invalid ones kept whole on ``eventlog/_invalid``),
counting messages, bytes and seq gaps per topic; it closes chunks and files (``record_files``: splits, snapshots)
and each file's closing metadata (``record_metadata``). Each loss is counted once, under its cause: a seq gap that
queue drops explain is not a gap, and the last ``seq`` that eventlog publishers announce
(``eventlog.bus.session.LAST_SEQ_ROOT``) counts losses at a topic's tail. ``record_control`` answers the control
queries (pause, resume, snapshot, status).

Keys are mapped to topics by ``eventlog.bus.keys``; ``_eventlog/**`` (control traffic) is never recorded.
Under ``eventlog/`` every payload must be an eventlog event; any other key is foreign and recorded as it
comes, in its own encoding, with the schema that a player serves on ``_eventlog/schema/**`` when there is one.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path

import zenoh

from eventlog.bus.keys import key_to_topic
from eventlog.bus.latency import LatencyHistogram
from eventlog.bus.record_control import control_queryable
from eventlog.bus.record_files import FilePlan, merge_stats
from eventlog.bus.record_intake import Intake
from eventlog.bus.record_metadata import (
    file_reserve,
    recorder_metadata,
    recording_metadata,
    silent_topics,
    tail_gaps,
    topic_reserve,
)
from eventlog.bus.record_progress import ProgressReporter
from eventlog.bus.record_queue import Queued, TopicStats
from eventlog.bus.record_runs import run_end
from eventlog.bus.record_write import EVENTLOG_PREFIX, MessageWriter
from eventlog.bus.session import KEY_ROOT, LAST_SEQ_ROOT, SCHEMA_ROOT
from eventlog.errors import EventlogError
from eventlog.files.compress import default_threads
from eventlog.files.size import SizeLimitReached, file_size_limit
from eventlog.files.writer import RECORDER_METADATA, RECORDING_METADATA, LogWriter, session_metadata
from eventlog.plugins import load_schemas
from schemas import topics

QUEUE_BYTES = 256 * 1024 * 1024
"""Bound on the payload bytes waiting for the disk; past it samples are dropped and counted."""
MAX_PAYLOAD = 16 * 1024 * 1024
"""Payloads larger than this are refused and counted, never written."""
FLUSH_SECONDS = 1.0
"""No sample waits longer than this to reach the file, so a killed recorder loses at most that."""
WAKE_SECONDS = FLUSH_SECONDS / 4
"""The idle writer looks at the clock this often; it closes its chunk every FLUSH_SECONDS - WAKE_SECONDS."""
GATHER_SECONDS = 0.001
"""How long the writer, woken from idle by a sample, lets more gather before it takes them (one batch, one
progress report, instead of one a sample)."""
SNAPSHOT_WAIT_S = 30.0
MAX_CHANNELS = 4096
"""Topics a recording may create (MCAP channel ids are 16-bit); samples on more are refused and counted."""
MAX_SCHEMAS = 1024
"""Foreign schema names a recording may create; samples with more are refused and counted."""


class _NotFinished(Exception):
    """A split recording's file could not be finished: the recording stops there."""


class Recorder:
    """Records every key under ``keyexprs`` from a zenoh session into an MCAP file (or numbered files, see
    ``FilePlan``)."""

    def __init__(self, session: zenoh.Session, output: str | Path, keyexprs: Sequence[str] = (KEY_ROOT,), *,
                 scenario: str = "", seed: int | None = None, extra: dict[str, object] | None = None,
                 queue_bytes: int = QUEUE_BYTES, max_payload: int = MAX_PAYLOAD,
                 on_stop: Callable[[], None] | None = None, wanted: Callable[[str], bool] | None = None,
                 max_channels: int = MAX_CHANNELS, max_schemas: int = MAX_SCHEMAS, plan: FilePlan | None = None,
                 start_paused: bool = False, overwrite: bool = True):
        """``on_stop`` is called from the writer thread when the recorder stops by itself: the file size limit
        (RLIMIT_FSIZE) is reached or a write failed; ``stop`` then raises with the reason. ``wanted`` picks
        the topics to record (all by default). ``start_paused``: record nothing until resumed over zenoh.
        Without ``overwrite`` a file that exists already is not replaced: the recording stops there, saying so."""
        self.output = Path(output)
        self._overwrite = overwrite
        self.plan = (plan or FilePlan()).check()
        load_schemas()  # the plugins' schemas validate the first message: loaded now, not while samples wait
        self.files: list[Path] = []
        """The files written or being written, in order."""
        self.stats: dict[str, TopicStats] = {}
        """The current file's per-topic figures (``totals`` adds those of the files before it)."""
        self._closed_stats: dict[str, TopicStats] = {}
        self._session_metadata = session_metadata(scenario or "recording", seed, extra)
        self._paused = start_paused
        self._ring: deque[Queued] = deque()
        """Snapshot mode: the samples of the last ``snapshot_s`` seconds, at most ``queue_bytes`` of payload."""
        self._ring_bytes = 0
        self._snapshot_wanted = threading.Event()
        self._snapshot_done = threading.Condition()
        self._snapshot_result: dict[str, object] | None = None
        self._file_started_ns = 0
        self.refused = {"channels": 0, "schemas": 0}
        """Samples refused because the recording already has ``max_channels`` topics or ``max_schemas`` schemas."""
        self.error = ""
        self._wanted = wanted
        self._max_channels = max_channels
        self._pending_drops: dict[str, int] = {}
        self._announced: dict[str, int] = {}
        self._announced_restarts: dict[str, int] = {}
        """Each announced topic's restarts when its last announcement was taken: one counted since means the
        announcement was the previous run's."""
        self._flushed: dict[str, tuple[int, int]] = {}
        """Each topic's messages and bytes in the file at its last flush: what a cut back to it keeps."""
        self._queue: deque[Queued] = deque()
        self._queued_bytes = 0
        self._queue_bytes = queue_bytes
        self._max_payload = max_payload
        self._lock = threading.Lock()
        self._ready = threading.Condition(self._lock)
        self._waiting = False
        """Whether the writer waits on ``_ready`` (the callback only notifies then)."""
        self._stopping = False
        self._taken = 0
        """Samples taken off the queue so far (published on ``PROGRESS_KEY`` for flow control)."""
        self._on_stop = on_stop
        self._finished = False
        self._stopped_ns: int | None = None
        self.write_latency = LatencyHistogram()
        """Zenoh receive -> the chunk holding the sample flushed to the file (an upper bound when a chunk
        closes early, by size or span, inside the flush period)."""
        self._unflushed: list[int] = []
        self._last_flush = time.monotonic()
        self.peak_queued_bytes = 0
        self._messages = MessageWriter(session, self._stats_taken, self._split_due, self.refused, max_schemas,
                                       queue_bytes)
        if self.plan.snapshot_s is None:
            self._open_file()
        self._progress = ProgressReporter(session)
        self._control = control_queryable(session, self)
        self._thread = threading.Thread(target=self._write_loop, name="eventlog-recorder", daemon=True)
        self._thread.start()
        # the announcements' subscribers first: a publisher that sees the data subscriber sees them too
        self._subscribers = [session.declare_subscriber(f"{LAST_SEQ_ROOT}/**", self._on_last_seq),
                             session.declare_subscriber(f"{SCHEMA_ROOT}/**", self._on_schema)]
        self._keyexprs = [zenoh.KeyExpr(k) for k in keyexprs]
        self._intake = Intake(session, keyexprs, self._accept, wanted, 2 * max_channels)

    def _stats(self, topic: str) -> TopicStats | None:
        """The stats of ``topic``, created on first use; None (refused, counted) past ``max_channels``."""
        stats = self.stats.get(topic)
        if stats is None:
            if len(self.stats) >= self._max_channels and topic != topics.INVALID:
                self.refused["channels"] += 1
                return None
            stats = self.stats[topic] = TopicStats()
            if self._messages.writer is not None:
                self._messages.writer.reserve += topic_reserve(topic)
        return stats

    def _stats_taken(self, topic: str) -> TopicStats | None:
        """``_stats`` for a message taken off the queue (a new file may have started since: its stats are new)."""
        stats = self.stats.get(topic)
        if stats is None:
            with self._lock:
                stats = self._stats(topic)
        return stats

    def _split_due(self, data_bytes: int, first_ns: int, last_ns: int) -> bool:
        """Whether the file must split before messages received from ``first_ns`` to ``last_ns``."""
        return self.plan.split_due(data_bytes, last_ns - (self._file_started_ns or first_ns))

    def _open_file(self) -> None:
        """Start the next file: header and session metadata on disk before any sample, so a killed recorder
        leaves a valid start."""
        path = self.plan.path(self.output, len(self.files))
        self._messages.writer = LogWriter(path, size_limit=file_size_limit(), compression=self.plan.compression,
                                 chunk_bytes=self.plan.chunk_bytes, compress_threads=default_threads(),
                                 overwrite=self._overwrite)
        self._messages.writer.reserve = file_reserve(self.stats)
        self._messages.writer.metadata("session", {**self._session_metadata, "file_index": str(len(self.files))}
                              if self.plan.numbered else self._session_metadata)
        self._messages.writer.flush()
        self.files.append(path)
        self._file_started_ns = 0

    def _next_file(self) -> None:
        """Finish the current file whole (its own figures in its ``recording`` metadata) and start the next; when it
        cannot be finished (a full disk), the recording stops there, as a single file's does."""
        self._close_file()
        if self._finished:
            raise _NotFinished
        self._open_file()

    def _close_file(self) -> None:
        """Finish the current file (not the last) and move its figures to the closed files'."""
        self._finish_file(final=False)
        with self._lock:
            merge_stats(self._closed_stats, self.stats)
            self.stats, self._flushed = {}, {}

    def totals(self) -> dict[str, TopicStats]:
        """Per-topic figures over every file of the recording."""
        with self._lock:
            total: dict[str, TopicStats] = {}
            merge_stats(total, self._closed_stats)
            merge_stats(total, self.stats)
        return dict(sorted(total.items()))

    def status(self) -> dict[str, object]:
        """Messages and bytes so far, losses, files, paused or not."""
        total = self.totals().values()
        return {"messages": sum(s.messages for s in total), "bytes": sum(s.bytes for s in total),
                "dropped": sum(s.dropped for s in total), "gaps": sum(s.gaps for s in total),
                "invalid": sum(s.invalid for s in total), "files": [str(f) for f in self.files],
                "paused": self._paused, "buffered": len(self._ring)}

    def pause(self) -> None:
        self._paused = True

    def resume(self) -> None:
        self._paused = False

    def snapshot(self, timeout_s: float = SNAPSHOT_WAIT_S) -> dict[str, object]:
        """In snapshot mode, write the ring buffer to the next numbered file; return ``{"file", "messages"}`` or
        ``{"error"}`` (not in snapshot mode, buffer empty)."""
        if self.plan.snapshot_s is None:
            return {"error": "not recording in snapshot mode (--snapshot SECONDS)"}
        with self._snapshot_done:
            self._snapshot_result = None
            self._snapshot_wanted.set()
            with self._lock:
                self._ready.notify()
            if not self._snapshot_done.wait_for(lambda: self._snapshot_result is not None, timeout=timeout_s):
                return {"error": f"the snapshot took more than {timeout_s:g} s"}
            return self._snapshot_result or {}

    def _write_snapshot(self) -> None:
        """Write the ring buffer to a new file (in the writer thread)."""
        self._snapshot_wanted.clear()
        if not self._ring:
            result: dict[str, object] = {"error": "the snapshot buffer is empty: nothing received in the last "
                                                  f"{self.plan.snapshot_s:g} s"}
        else:
            self._open_file()
            # a snapshot file stands alone: its first sample of a topic is no gap after the previous file's last
            self._messages.last_seq.clear()
            self._pending_drops.clear()
            count = len(self._ring)
            self._messages.write_runs(list(self._ring))
            self._ring.clear()
            self._ring_bytes = 0
            self._close_file()
            self._messages.writer = None
            result = {"file": str(self.files[-1]), "messages": count}
        with self._snapshot_done:
            self._snapshot_result = result
            self._snapshot_done.notify_all()

    def _take(self, sample: Queued) -> None:
        """A message off the queue: into the ring buffer (snapshot mode) or the file, starting a new file first
        when the current one is full."""
        if self.plan.snapshot_s is not None:
            self._ring.append(sample)
            self._ring_bytes += len(sample.payload)
            horizon = sample.received_ns - int(self.plan.snapshot_s * 1e9)
            while self._ring and (self._ring[0].received_ns < horizon or self._ring_bytes > self._queue_bytes):
                old = self._ring.popleft()
                self._ring_bytes -= len(old.payload)
                if old.received_ns >= horizon:  # inside the window but past the memory bound: lost, counted
                    with self._lock:
                        stats = self._stats(old.key)
                    if stats is not None:
                        stats.dropped += 1
            return
        writer = self._messages.writer
        assert writer is not None
        data_bytes = writer.size_bound(len(sample.payload)) - writer.reserve
        if writer.message_count and self.plan.split_due(data_bytes, sample.received_ns - self._file_started_ns):
            self._next_file()
        if not self._file_started_ns:
            self._file_started_ns = sample.received_ns
        self._messages.write(sample)
        self._unflushed.append(sample.received_ns)

    def _take_run(self, run: list[Queued]) -> bool:
        """Messages of one topic, schema and encoding in a row off the queue, written as one batch when
        ``MessageWriter.write_run`` can (never in snapshot mode: they go to the ring). False (nothing taken) sends
        them one by one through ``_take``, which finds what is wrong."""
        if self.plan.snapshot_s is not None or not self._messages.write_run(run):
            return False
        if not self._file_started_ns:
            self._file_started_ns = run[0].received_ns
        self._unflushed.extend(s.received_ns for s in run)
        return True

    def _accept(self, batch: list[Queued], payloads: list[zenoh.ZBytes], payload_bytes: int) -> None:
        """A batch from the intake (``payload_bytes`` in all): each sample into the queue with its payload copied,
        or refused and counted (over ``max_payload``, the queue full, past ``max_channels``); never blocks on the
        disk. While paused, samples are left out on purpose: they explain the seq gap they leave, so it is not
        counted as a loss."""
        if self._paused:
            with self._lock:
                for sample in batch:
                    if sample.key in self.stats:  # a topic not recorded yet has no seq to leave a gap after
                        self._pending_drops[sample.key] = self._pending_drops.get(sample.key, 0) + 1
            return
        with self._lock:
            stats_of, pending, queue = self.stats.get, self._pending_drops, self._queue
            queued, bound, max_payload = self._queued_bytes, self._queue_bytes, self._max_payload
            if not pending and not self._stopping and queued + payload_bytes <= bound and \
                    payload_bytes <= max_payload and self.stats.keys() >= {s.key for s in batch}:
                # the common case: every sample fits, on topics known already, with no drop to attribute
                for sample, payload in zip(batch, payloads):
                    sample.payload = payload.to_bytes()
                queue.extend(batch)
                batch, queued = [], queued + payload_bytes
            for sample, payload in zip(batch, payloads):
                topic = sample.key
                stats = stats_of(topic) or self._stats(topic)
                if stats is None:
                    continue
                size = len(payload)
                if size > max_payload:
                    stats.oversized += 1
                    pending[topic] = pending.get(topic, 0) + 1
                elif queued + size > bound or self._stopping:
                    stats.dropped += 1
                    pending[topic] = pending.get(topic, 0) + 1
                else:
                    sample.payload = payload.to_bytes()
                    if pending:
                        sample.dropped_before = pending.pop(topic, 0)
                    queue.append(sample)
                    queued += size
            self._queued_bytes = queued
            if queued > self.peak_queued_bytes:
                self.peak_queued_bytes = queued
            if self._waiting:
                self._ready.notify()

    def _on_last_seq(self, sample: zenoh.Sample) -> None:
        """An eventlog publisher's announcement of the last seq it sent on a recorded topic, queued (for at most
        ``max_channels`` topics) ahead of its data still in the intake: the latest one a topic got counts."""
        key = str(sample.key_expr)[len(LAST_SEQ_ROOT) + 1:]
        topic = key_to_topic(key)
        try:
            seq = int(sample.payload.to_bytes())
            recorded = any(k.intersects(zenoh.KeyExpr(key)) for k in self._keyexprs)
        except (ValueError, zenoh.ZError):
            return
        if not recorded or (self._wanted is not None and not self._wanted(topic)):
            return
        with self._lock:
            if not self._stopping and (topic in self._announced or len(self._announced) < self._max_channels):
                self._announced.setdefault(topic, -1)
                self._queue.append(Queued(topic, b"", "", "", time.time_ns(), last_seq=seq))
                self._ready.notify()

    def _on_schema(self, sample: zenoh.Sample) -> None:
        """A player's schema, put before the first message that uses it: queued in order with the data."""
        if sample.attachment is None or len(sample.payload) > self._max_payload:
            return
        name = key_to_topic(str(sample.key_expr)[len(SCHEMA_ROOT) + 1:])
        encoding = sample.attachment.to_bytes().decode(errors="replace")
        size = len(sample.payload)
        with self._lock:
            if self._stopping:
                return
            if self._queued_bytes + size > self._queue_bytes:
                self.refused["schemas"] += 1  # its messages are recorded with an unknown schema
                return
            self._queue.append(Queued("", b"", encoding, name, time.time_ns(), schema_data=sample.payload.to_bytes()))
            self._queued_bytes += size
            self._ready.notify()

    def _write_loop(self) -> None:
        batch: list[Queued] = []
        at = 0
        """The batch being written and the first of its samples not yet written (a failed write drops the rest)."""
        try:
            while True:
                with self._lock:
                    idle = not self._queue and not self._stopping
                    if idle:
                        self._waiting = True
                        self._ready.wait(timeout=WAKE_SECONDS)
                        self._waiting = False
                if idle and self._queue:
                    time.sleep(GATHER_SECONDS)  # woken by a sample: let a batch of them gather
                with self._lock:
                    batch = list(self._queue)
                    self._queue.clear()
                    written = self._queued_bytes  # the payloads of every message queued: all in the batch now
                    done = self._stopping and not batch
                i = announcements = 0
                while i < len(batch):
                    sample, at = batch[i], i
                    if sample.last_seq is not None:
                        # the latest counts: a producer announces in order, and one that restarted announces its
                        # new run's last seq (its data may still be on the way: announcements overtake the intake)
                        self._announced[sample.key] = sample.last_seq
                        announcer = self.stats.get(sample.key)
                        self._announced_restarts[sample.key] = announcer.restarts if announcer else 0
                        i, announcements = i + 1, announcements + 1
                        continue
                    if sample.schema_data is not None:
                        self._messages.schema_announced(sample.schema, sample.encoding, sample.schema_data)
                        i, announcements = i + 1, announcements + 1
                        continue
                    end = run_end(batch, i)
                    if end - i == 1 or not self._take_run(batch[i:end]):
                        for j in range(i, end):  # one by one
                            try:
                                self._take(batch[j])
                                at = j + 1
                                self._flush_if_due()  # also inside a long batch
                            except SizeLimitReached as e:
                                self._give_up(batch[j:], f"{self.files[-1]}: {e}: recording stopped, the file "
                                                         "holds every message before it")
                                return
                    at = end
                    self._flush_if_due()
                    i = end
                if batch:
                    taken = len(batch) - announcements
                    batch.clear()  # free the payloads before the queue may take as many again
                    with self._lock:  # the batch counts against the bound until it is written
                        self._queued_bytes -= written
                    self._taken += taken
                    self._progress.report(self._taken)
                if self._snapshot_wanted.is_set():
                    self._write_snapshot()
                self._flush_if_due()
                if done:
                    return
        except _NotFinished:  # its file is cut back and the error says so: take nothing more
            self._stop_taking(batch[at:])
            if self._on_stop is not None:
                self._on_stop()
        except OSError as e:
            where = self.files[-1] if self.files else self.output
            self._give_up(batch[at:], f"cannot write {where}: {e.strerror or e}", write_failed=True)
        except Exception as e:  # a bug must not end the thread silently: stop, count, and say why
            self._give_up(batch[at:], f"the recorder failed ({type(e).__name__}: {e}); recording stopped",
                          write_failed=True)

    def _give_up(self, unwritten: list[Queued], reason: str, *, write_failed: bool = False) -> None:
        """Stop taking samples (counting those not written as dropped) and end the file now."""
        self._stop_taking(unwritten)
        self.error = reason
        if write_failed:
            self._abandon()
        else:
            self._finish()
        if self._on_stop is not None:
            self._on_stop()

    def _stop_taking(self, unwritten: list[Queued]) -> None:
        """Take no more samples: those not written and those queued count as dropped."""
        with self._lock:
            self._stopping = True
            for sample in [*unwritten, *self._queue]:
                stats = self._stats(sample.key) if sample.is_message else None
                if stats is not None:
                    stats.dropped += 1
            self._queue.clear()

    def _flush_if_due(self) -> None:
        """Close the chunk every FLUSH_SECONDS - WAKE_SECONDS: with the idle wake-up, no written sample waits longer
        than FLUSH_SECONDS to reach the file."""
        if self._messages.writer is not None and time.monotonic() - self._last_flush >= FLUSH_SECONDS - WAKE_SECONDS:
            self._flush()

    def _flush(self) -> None:
        assert self._messages.writer is not None
        self._messages.writer.flush()
        self._last_flush = time.monotonic()
        with self._lock:  # the intake adds topics
            self._flushed = {topic: (s.messages, s.bytes) for topic, s in self.stats.items()}
        now = time.time_ns()
        self.write_latency.add([now - received for received in self._unflushed])
        self._unflushed.clear()

    def _finish(self) -> None:
        """End the recording: the last file whole (see ``_finish_file``); in snapshot mode, no file is open."""
        self._finished = True
        if self._messages.writer is not None:
            self._finish_file(final=True)

    def _finish_file(self, *, final: bool) -> None:
        """Write the metadata records and the summary; after a failed write, cut the file back instead.
        Tail losses are counted in the last file."""
        assert self._messages.writer is not None
        try:
            self._flush()
            self._messages.writer.metadata(RECORDER_METADATA, recorder_metadata(
                self.write_latency, self.peak_queued_bytes, self._queue_bytes, self._max_payload, self._max_channels,
                self.refused))
            with self._lock:
                if final:
                    self._count_tails()
                recording = recording_metadata(self.stats)
            self._messages.writer.metadata(RECORDING_METADATA, recording)
            self._messages.writer.close()
        except OSError as e:
            self.error = self.error or f"cannot finish {self.files[-1]}: {e.strerror or e}"
            self._abandon()

    def _abandon(self) -> None:
        self._finished = True
        if self._messages.writer is None:
            return
        kept = self._messages.writer.abandon()
        with self._lock:
            for topic, stats in self.stats.items():  # written since the last flush, cut off with it: lost
                messages, size = self._flushed.get(topic, (0, 0))
                stats.dropped += stats.messages - messages
                stats.messages, stats.bytes = messages, size
        self.error += (f"; the file ends at its last complete chunk ({kept} bytes): "
                       "`eventlog recover` rewrites it with its index")

    def _count_tails(self) -> None:
        """Count each announced topic's tail losses (``tail_gaps``) as gaps."""
        for topic, announced in self._announced.items():
            stats = self._stats(topic)
            if stats is None or not topic.startswith(EVENTLOG_PREFIX):
                continue  # a foreign topic's sequences are its source's (a player's file): not counted
            if stats.restarts > self._announced_restarts.get(topic, 0):
                continue  # announced by the run before a restart: where the new run ended is not known
            last = self._messages.last_seq.get(topic, -1)
            stats.gaps += tail_gaps(announced, last, self._pending_drops.get(topic, 0))
            stats.tail_known = True

    @property
    def taken(self) -> int:
        """Samples taken off the queue and written so far."""
        return self._taken

    def stop(self) -> dict[str, TopicStats]:
        """Stop listening, write what is queued, the ``recording`` metadata and the summary; return the totals."""
        self._control.undeclare()
        self._intake.close()
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self._stopped_ns = time.time_ns()
        with self._lock:
            self._stopping = True
            self._ready.notify()
        self._thread.join()
        self._progress.close()
        if not self._finished:
            self._finish()
        if self.error:
            raise EventlogError(self.error)
        return self.totals()

    def stopped(self) -> dict[str, float]:
        """Topics that went silent before recording ended (``silent_topics``): seconds since their last sample."""
        return silent_topics(self.totals(), self._stopped_ns or time.time_ns())
