"""The scenario runner: producers publish over a real zenoh session into a recorder.

Without ``realtime`` the producers run as fast as the recorder takes their events: flow control
over the bus (the recorder publishes how many samples it has taken, the publisher keeps at most a
window in flight), not sleeps, so nothing is dropped. With ``realtime`` events go out at the pace
of their simulated stamps.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import zenoh

from eventlog.bus.recorder import PROGRESS_KEY, Recorder, TopicStats
from eventlog.bus.session import EventPublisher, ZenohArgs, free_endpoint, open_session
from eventlog.errors import EventlogError
from schemas import Event

WINDOW = 64
"""Events in flight between producers and recorder before the producers wait."""
CONNECT_TIMEOUT_S = 10.0


class FlowControl:
    """Blocks the publisher while more than ``window`` of its events are not yet taken by the recorder."""

    def __init__(self, session: zenoh.Session, window: int = WINDOW):
        self.window = window
        self.recorder_stopped = threading.Event()
        """Set when the recorder ended on its own (e.g. at the file-size limit): nothing more is taken."""
        self._taken = 0
        self._changed = threading.Condition()
        self._subscriber = session.declare_subscriber(PROGRESS_KEY, self._on_progress)

    def _on_progress(self, sample: zenoh.Sample) -> None:
        with self._changed:
            self._taken = max(self._taken, int(sample.payload.to_bytes()))
            self._changed.notify_all()

    def wait(self, published: int, timeout_s: float = 60.0) -> None:
        """Return once the recorder has taken all but ``window`` of ``published`` events, or has stopped."""
        with self._changed:
            if not self._changed.wait_for(lambda: self._taken >= published - self.window
                                          or self.recorder_stopped.is_set(), timeout=timeout_s):
                raise EventlogError(f"the recorder took no event for {timeout_s:.0f} s")

    def stop(self) -> None:
        """The recorder has ended on its own: release whoever waits."""
        with self._changed:
            self.recorder_stopped.set()
            self._changed.notify_all()

    def close(self) -> None:
        self._subscriber.undeclare()


@dataclass
class SessionReport:
    """How a scenario run went: what was published and recorded, and a producer failure if any."""

    published: dict[str, int] = field(default_factory=dict)
    recorded: dict[str, TopicStats] = field(default_factory=dict)
    producer_error: str = ""
    interrupted: bool = False
    """Stopped by a signal before the producers were done (the file is whole up to there)."""
    wall_s: float = 0.0
    simulated_s: float = 0.0

    @property
    def stopped_topics(self) -> list[str]:
        """Topics whose events ended with the producer failure (all of them when it failed)."""
        return sorted(self.published) if self.producer_error else []


def publish(events: Iterable[tuple[str, Event]], publisher: EventPublisher, flow: FlowControl,
            report: SessionReport, *, realtime: bool = False, stop: threading.Event | None = None) -> None:
    """Put every event on the bus, paced by ``flow`` or by the simulated clock; return when all are taken
    (or, once ``stop`` is set, when those sent so far are)."""
    sent = 0
    start_wall = time.monotonic()
    first_ns = None
    try:
        for topic, event in events:
            if flow.recorder_stopped.is_set():
                break
            if stop is not None and stop.is_set():
                report.interrupted = True
                break
            stamp = event.header.stamp_ns
            first_ns = stamp if first_ns is None else first_ns
            if realtime:
                delay = (stamp - first_ns) / 1e9 - (time.monotonic() - start_wall)
                if delay > 0 and (stop or threading.Event()).wait(delay):
                    report.interrupted = True
                    break
            publisher.publish(topic, event)
            report.published[topic] = report.published.get(topic, 0) + 1
            report.simulated_s = (stamp - first_ns) / 1e9
            sent += 1
            if not realtime:
                flow.wait(sent)
    except EventlogError:
        raise
    except Exception as e:  # a crashing producer must not take the recording down with it
        report.producer_error = f"{type(e).__name__}: {e}"
    flow.wait(sent + flow.window)


def wait_until_connected(session: zenoh.Session) -> None:
    """Return once a subscriber to ``eventlog/**`` (the recorder) is reachable from ``session``."""
    probe = session.declare_publisher("eventlog/_probe")
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while not probe.matching_status.matching:  # type: ignore[attr-defined]  # zenoh's stub says bool
        if time.monotonic() > deadline:
            raise EventlogError("the producers' zenoh session did not reach the recorder")
        time.sleep(0.01)
    probe.undeclare()


def record_session(events: Iterator[tuple[str, Event]], output: Path, *, scenario: str, seed: int,
                   extra: dict[str, object], realtime: bool = False, zenoh_args: ZenohArgs | None = None,
                   stop: threading.Event | None = None) -> SessionReport:
    """Record ``events``, published by a producer session into a recorder session over loopback.

    The producer session also listens and connects where ``zenoh_args`` say, so other zenoh nodes see the
    events; ``stop`` (a signal) ends the producers early and the file is finished with what was sent.
    """
    endpoint = free_endpoint()
    zenoh_args = zenoh_args or ZenohArgs()
    producer_session = open_session([endpoint, *zenoh_args.listen], zenoh_args.connect, **zenoh_args.options())
    recorder_session = open_session([], [endpoint])
    report = SessionReport()
    started = time.monotonic()
    try:
        flow = FlowControl(producer_session)
        recorder = Recorder(recorder_session, output, scenario=scenario, seed=seed, extra=extra, on_stop=flow.stop)
        publisher = EventPublisher(producer_session)
        try:
            wait_until_connected(producer_session)
            publish(events, publisher, flow, report, realtime=realtime, stop=stop)
        finally:
            publisher.close()
            flow.close()
            report.recorded = recorder.stop()
    finally:
        producer_session.close()
        recorder_session.close()
    report.wall_s = time.monotonic() - started
    return report
