"""The player: publishes a log back onto zenoh with its recorded timing scaled by a rate."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import zenoh

from eventlog.bus.session import EventPublisher
from eventlog.files.reader import LogReader


def play(path: str | Path, session: zenoh.Session, *, rate: float = 1.0, topics: Sequence[str] | None = None,
         start_s: float = 0.0, loop: bool = False, stop: threading.Event | None = None,
         on_message: Callable[[str], None] | None = None) -> int:
    """Publish the messages of ``path`` in log order, ``rate`` times as fast as recorded.

    ``rate`` 0 publishes as fast as the bus takes them. ``start_s`` skips that many seconds from
    the first message. Returns the number of messages published.
    """
    stop = stop or threading.Event()
    publisher = EventPublisher(session)
    sent = 0
    with LogReader(path) as reader:
        stats = reader.contents.statistics
        first_ns = stats.message_start_time if stats else 0
        while not stop.is_set():
            wall0 = time.monotonic()
            start_ns = first_ns + int(start_s * 1e9)
            sent_before = sent
            for m in reader.messages(topics, start_ns=start_ns, raw=True):
                delay = (m.log_time - start_ns) / 1e9 / rate - (time.monotonic() - wall0) if rate > 0 else 0.0
                if stop.wait(delay) if delay > 0 else stop.is_set():
                    break
                publisher.publish_bytes(m.topic, m.data, m.schema, m.encoding, m.sequence)
                sent += 1
                if on_message is not None:
                    on_message(m.topic)
            if not loop or sent == sent_before:  # a pass with nothing to play would loop forever
                break
    publisher.close()
    return sent
