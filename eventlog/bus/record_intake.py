"""The recorder's intake: samples off zenoh in batches, without a Python callback per sample.

Each recorded key expression has a subscriber with a bounded FIFO channel; a thread of its own blocks on it
(releasing the GIL), then takes what else has arrived without blocking, up to ``BATCH`` samples or ``BATCH_BYTES``,
and hands the batch over in one call (``Take``). A full channel blocks
zenoh's receiving thread, which pushes back on the publishers (nothing is lost in between; the recorder's own queue,
bounded in bytes, drops and counts): zenoh does not run Python, take the GIL or wake a thread per sample.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence

import zenoh

from eventlog.bus.keys import is_control, key_to_topic
from eventlog.bus.record_queue import Queued
from eventlog.bus.session import schema_of

CHANNEL_CAPACITY = 256
"""Samples a subscriber's FIFO holds before zenoh's receiving thread waits for the intake (at most that many
payloads wait beyond the recorder's queue bound)."""
BATCH = 4096
"""The most samples handed over in one call."""
BATCH_BYTES = 1024 * 1024
"""A batch ends once its payloads take this much (those the recorder refuses are never copied)."""
_UNSEEN = "\0unseen"
"""A key not looked up yet: compared by identity, so no topic name is ever taken for it."""

Take = Callable[[list[Queued], list[zenoh.ZBytes], int], None]
"""What takes a batch: the samples as queue entries without their payloads, the payloads, still zenoh's (copied
out into the entries the recorder keeps), and their bytes in all."""


class Intake:
    """Takes the samples of ``keyexprs`` off ``session`` and passes each batch to ``take`` (from its own thread).

    ``wanted`` picks the topics recorded (all by default); a key's topic is remembered for the first ``remember``
    keys. A sample that several key expressions match is taken once, by the first of them that matches it.
    """

    def __init__(self, session: zenoh.Session, keyexprs: Sequence[str], take: Take,
                 wanted: Callable[[str], bool] | None, remember: int):
        self._take = take
        self._wanted = wanted
        self._remember = remember
        self._keyexprs = [zenoh.KeyExpr(k) for k in keyexprs]
        self._subscribers = [session.declare_subscriber(k, zenoh.handlers.FifoChannel(CHANNEL_CAPACITY))
                             for k in keyexprs]
        self._threads = [threading.Thread(target=self._run, args=(i, s.handler), name="eventlog-intake", daemon=True)
                         for i, s in enumerate(self._subscribers)]
        for thread in self._threads:
            thread.start()

    def _topic(self, key: str, index: int, topics: dict[str, str | None]) -> str | None:
        """The topic a key received by the ``index``-th subscriber is recorded on, None when it is not recorded
        there (control traffic, not wanted, or an earlier key expression's)."""
        topic = None if is_control(key) else key_to_topic(key)
        if topic is not None and self._wanted is not None and not self._wanted(topic):
            topic = None
        if topic is not None and index:
            received = zenoh.KeyExpr(key)
            if any(k.intersects(received) for k in self._keyexprs[:index]):
                topic = None
        if len(topics) < self._remember:
            topics[key] = topic
        return topic

    def _run(self, index: int, handler: zenoh.Handler[zenoh.Sample]) -> None:
        topics: dict[str, str | None] = {}
        """Received key -> its topic, or None when it is not recorded."""
        # the previous sample's zenoh encoding and what it says: samples in a row mostly share one, and comparing
        # two encodings costs a fraction of reading one's text
        last_encoding: zenoh.Encoding | None = None
        parsed = ("", "")
        closed = False
        while not closed:
            try:
                sample: zenoh.Sample | None = handler.recv()  # waits without the GIL
            except zenoh.ZError:  # the subscriber was undeclared and its channel is empty
                return
            received = time.time_ns()
            batch: list[Queued] = []
            payloads: list[zenoh.ZBytes] = []
            size = 0
            while sample is not None:
                key = str(sample.key_expr)
                topic = topics.get(key, _UNSEEN)
                if topic is _UNSEEN:
                    topic = self._topic(key, index, topics)
                if topic is not None:
                    zenoh_encoding = sample.encoding
                    if zenoh_encoding != last_encoding:
                        last_encoding, parsed = zenoh_encoding, schema_of(zenoh_encoding)
                    encoding, schema = parsed
                    payload, attachment = sample.payload, sample.attachment
                    batch.append(Queued(topic, b"", encoding, schema, received,
                                        None if attachment is None else attachment.to_bytes()))
                    payloads.append(payload)
                    size += len(payload)
                if len(batch) >= BATCH or size >= BATCH_BYTES:
                    break
                try:
                    sample = handler.try_recv()
                except zenoh.ZError:  # undeclared and drained: what was taken is handed over, then the thread ends
                    sample, closed = None, True
            if batch:
                self._take(batch, payloads, size)

    def close(self) -> None:
        """Stop taking samples: once this returns, every sample that reached a subscriber has been handed over."""
        for subscriber in self._subscribers:
            subscriber.undeclare()
        for thread in self._threads:
            thread.join()
