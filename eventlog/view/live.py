"""The live view: events taken off zenoh as they are published, drawn by the file view's ``Drawer``.

The zenoh callback only queues the sample; the drawing thread decodes it, shows it at its header stamp
and, every ``FLUSH_SECONDS``, sends the batched rows and the layout. Silence on a topic (a sensor that
stopped) changes nothing: the view waits for whatever comes next until it is stopped.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import zenoh

from eventlog.bus.samples import Received, decoded, received
from eventlog.bus.session import KEY_ROOT
from eventlog.files.codec import decodable
from eventlog.files.reader import LogMessage
from eventlog.view.drawing import Drawer, DrawStats, selected

FLUSH_SECONDS = 0.25
"""Batched rows reach the viewer at least this often."""
MAX_QUEUED = 65536
"""Samples waiting to be drawn; past it new ones are dropped and counted (a viewer slower than the bus)."""


@dataclass
class LiveStats(DrawStats):
    """What the live view drew, and what it had to drop."""

    dropped: int = 0


def watch(session: zenoh.Session, drawer: Drawer, stop: threading.Event, topics: Sequence[str] | None = None,
          on_ready: Callable[[], None] | None = None) -> LiveStats:
    """Draw every event published under ``eventlog/**`` (only ``topics``, names or shell patterns, when given)
    until ``stop`` is set; then draw what was held back and return the counts. ``on_ready`` is called once
    the subscription is declared."""
    inbox: queue.Queue[Received] = queue.Queue(MAX_QUEUED)
    stats = LiveStats()

    def take(sample: zenoh.Sample) -> None:
        if not selected(str(sample.key_expr), topics):
            return
        try:
            inbox.put_nowait(received(sample))
        except queue.Full:
            stats.dropped += 1

    subscriber = session.declare_subscriber(KEY_ROOT, take)
    if on_ready is not None:
        on_ready()
    try:
        flushed = time.monotonic()
        while not stop.is_set():
            try:
                drawer.show(message(inbox.get(timeout=FLUSH_SECONDS), drawer.scene.stamp_ns))
            except queue.Empty:
                pass
            if time.monotonic() - flushed >= FLUSH_SECONDS:
                drawer.flush()
                flushed = time.monotonic()
    finally:
        subscriber.undeclare()
    while not inbox.empty():
        drawer.show(message(inbox.get_nowait(), drawer.scene.stamp_ns))
    drawer.finish()
    stats.messages, stats.drawn, stats.as_text = drawer.stats.messages, drawer.stats.drawn, drawer.stats.as_text
    return stats


def message(sample: Received, last_ns: int) -> LogMessage:
    """A received sample as a log message at its header stamp, decoded when it can be (else at ``last_ns``, the
    latest stamp shown, and left for the drawer to report)."""
    topic, encoding, schema, _, payload = sample
    event = decoded(sample) if decodable(schema, encoding) else None
    if event is not None:
        return LogMessage(topic, schema, event.header.stamp_ns, event.header.stamp_ns, event.header.seq, payload,
                          encoding, event)
    return LogMessage(topic, schema, last_ns, last_ns, 0, payload, encoding)
