"""The recorder's progress reports (eventlog.bus.record_progress) over a real zenoh pair: the counts arrive in
order, the latest of a burst is never lost, and ``close`` publishes the last one before it returns."""

from __future__ import annotations

import threading
import time

import zenoh

from eventlog.bus.record_progress import PROGRESS_KEY, ProgressReporter


def test_counts_arrive_in_order_and_the_last_is_out_on_close(bus) -> None:
    listener, connector = bus
    seen: list[int] = []
    lock = threading.Lock()

    def on_progress(sample: zenoh.Sample) -> None:
        with lock:
            seen.append(int(sample.payload.to_bytes()))

    subscriber = connector.declare_subscriber(PROGRESS_KEY, on_progress)
    probe = listener.declare_publisher(PROGRESS_KEY)
    deadline = time.monotonic() + 10
    while not probe.matching_status.matching:  # the subscriber is known on the reporter's side
        assert time.monotonic() < deadline, "the subscriber never reached the reporter's session"
        time.sleep(0.01)
    probe.undeclare()
    reporter = ProgressReporter(listener)
    for taken in range(1, 5001):  # a burst: counts given while a put is under way merge into the next
        reporter.report(taken)
    reporter.close()
    for _ in range(100):
        with lock:
            if seen and seen[-1] == 5000:
                break
        time.sleep(0.02)
    subscriber.undeclare()
    assert seen and seen[-1] == 5000
    assert seen == sorted(set(seen))  # increasing, none twice
    assert len(seen) < 5000  # merged, not one put a count
