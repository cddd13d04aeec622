"""The scenario runner: producers publish over a real zenoh session into a recorder.

Without ``realtime`` the producers run as fast as the recorder takes their events: flow control
over the bus (the recorder publishes how many samples it has taken, the publisher keeps at most a
window in flight), not sleeps, so nothing is dropped. With ``realtime`` events go out at the pace
of their simulated stamps.

With a ``LiveLoop`` the loop closes over the bus: the planning consumers and the simulated robots run in
sessions of their own beside the producers, so the recording holds the sensor events, the robots' commands
and what the robots reported. The producers wait for the robot at both ends of a trial (``RobotGate``): after a
trial's start until the robot reports its state, and after its last event until the robot reports the trial
done, whose stamp is where the next trial may start. So no stage races another and no two trials' robot runs
overlap.
"""

from __future__ import annotations

import threading
import time
import uuid
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import zenoh

from consumers import ConsumerGraph
from eventlog.bus.record_progress import PROGRESS_KEY
from eventlog.bus.recorder import Recorder, TopicStats
from eventlog.bus.samples import decoded, received
from eventlog.bus.session import EventPublisher, ZenohArgs, free_endpoint, open_session
from eventlog.errors import EventlogError
from eventlog.runtime.consumer_specs import ConsumerSpec, build_graph
from eventlog.runtime.live import READY_PREFIX, announce_ready, serve
from producers.robots import Driver
from schemas import Event

WINDOW = 64
"""Events in flight between producers and recorder before the producers wait."""
CONNECT_TIMEOUT_S = 10.0
ROBOT_TIMEOUT_S = 120.0
"""Wall time the producers wait for a robot's report before the recording fails."""
QUIET_S = 0.3
"""The bus counts as drained once the recorder has taken nothing new for this long."""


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


class RobotGate:
    """Lets the producers wait for the robot: its state at a trial's start, its report that a trial is done."""

    def __init__(self, state_topic: str, done_topic: str, timeout_s: float = ROBOT_TIMEOUT_S):
        self.state_topic, self.done_topic, self.timeout_s = state_topic, done_topic, timeout_s
        self._states: set[int] = set()
        self._done: dict[int, int] = {}
        self._changed = threading.Condition()
        self._subscribers: list[zenoh.Subscriber] = []
        self._stop: threading.Event | None = None

    def attach(self, session: zenoh.Session, stop: threading.Event | None = None) -> None:
        """Listen for the robot on ``session``; a set ``stop`` (a signal) ends every wait at once."""
        self._stop = stop
        self._subscribers = [session.declare_subscriber(self.state_topic, self._on_state),
                             session.declare_subscriber(self.done_topic, self._on_done)]

    def _on_state(self, sample: zenoh.Sample) -> None:
        event = decoded(received(sample))
        with self._changed:
            if event is not None:
                self._states.add(event.header.stamp_ns)
            self._changed.notify_all()

    def _on_done(self, sample: zenoh.Sample) -> None:
        event = decoded(received(sample))
        trial = getattr(event, "trial", None)
        with self._changed:
            if event is not None and isinstance(trial, int):
                self._done.setdefault(trial, event.header.stamp_ns)
            self._changed.notify_all()

    def ready(self, stamp_ns: int) -> None:
        """Return once the robot has reported its state at ``stamp_ns`` (a trial's start)."""
        self._wait(lambda: stamp_ns in self._states, f"the robot reported no state on {self.state_topic} "
                                                     f"at the trial start {stamp_ns / 1e9:.3f} s")

    def done(self, trial: int) -> int:
        """The stamp at which the robot reported ``trial`` done, once it has (0 when stopped first)."""
        self._wait(lambda: trial in self._done, f"nothing on {self.done_topic} says trial {trial} is done")
        return self._done.get(trial, 0)

    def _wait(self, condition, what: str) -> None:
        deadline = time.monotonic() + self.timeout_s
        with self._changed:
            while not condition():
                if self._stop is not None and self._stop.is_set():
                    return
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise EventlogError(f"{what} within {self.timeout_s:.0f} s")
                self._changed.wait(min(0.2, remaining))

    def close(self) -> None:
        for subscriber in self._subscribers:
            subscriber.undeclare()


@dataclass
class LiveLoop:
    """The consumers and simulated robots that run beside the producers, and the gate the producers wait at."""

    specs: list[ConsumerSpec]
    drivers: list[Driver]
    gate: RobotGate
    published: frozenset[str]
    """The consumers' outputs that go on the bus: the robots' commands and what the gate waits for (the other
    derived events stay inside the live graph; replay rebuilds them)."""


class _Node:
    """One live graph in a zenoh session of its own, on a thread."""

    def __init__(self, name: str, graph: ConsumerGraph, listen: str, connect: list[str],
                 published: frozenset[str] | None = None):
        self.name = name
        self.session = open_session([listen], connect)
        self.stop = threading.Event()
        self.counts: dict[str, int] = {}
        self.error = ""
        self.thread = threading.Thread(target=self._run, args=(graph, published), name=f"eventlog-{name}",
                                       daemon=True)
        self.thread.start()

    def _run(self, graph: ConsumerGraph, published: frozenset[str] | None) -> None:
        try:
            self.counts = serve(self.session, graph, self.stop, self.name, published)
        except Exception as e:  # reported by the runner, which fails the recording
            self.error = f"{self.name}: {type(e).__name__}: {e}"

    def close(self) -> None:
        """Stop the graph (it feeds what is still queued and finishes first); closing twice does nothing."""
        if not self.stop.is_set():
            self.stop.set()
            self.thread.join()
            self.session.close()


def wait_ready(session: zenoh.Session, names: set[str]) -> None:
    """Return once every live graph (or recorder) named has its subscribers in place (its ready token is seen)."""
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while True:
        seen = {str(r.ok.key_expr).rpartition("/")[2] for r in session.liveliness().get(f"{READY_PREFIX}/**")
                if r.ok is not None}
        if names <= seen:
            return
        if time.monotonic() > deadline:
            missing = sorted(n.partition("-")[0] for n in names - seen)  # a recorder's name ends in its id
            raise EventlogError(f"the live {', '.join(missing)} did not come up on the bus")
        time.sleep(0.02)


def _wait_quiet(recorder: Recorder) -> None:
    """Return once the recorder has taken nothing new for QUIET_S."""
    taken, since = recorder.taken, time.monotonic()
    while time.monotonic() - since < QUIET_S:
        time.sleep(0.05)
        if recorder.taken != taken:
            taken, since = recorder.taken, time.monotonic()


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
                   stop: threading.Event | None = None, loop: LiveLoop | None = None) -> SessionReport:
    """Record ``events``, published by a producer session into a recorder session over loopback, with the
    consumers and robots of ``loop`` live beside them (each graph in a session of its own).

    The producer session also listens and connects where ``zenoh_args`` say, so other zenoh nodes see the
    events; ``stop`` (a signal) ends the producers early and the file is finished with what was sent.
    """
    endpoints = [free_endpoint() for _ in range(3 if loop else 1)]
    zenoh_args = zenoh_args or ZenohArgs()
    producer_session = open_session([endpoints[0], *zenoh_args.listen], zenoh_args.connect, **zenoh_args.options())
    nodes: list[_Node] = []
    report = SessionReport()
    started = time.monotonic()
    try:
        if loop is not None:
            # one at a time: if the second cannot start, the first is already in ``nodes`` to be stopped
            nodes.append(_Node("consumers", build_graph(loop.specs), endpoints[1], endpoints[:1], loop.published))
            nodes.append(_Node("robots", ConsumerGraph(loop.drivers), endpoints[2],  # type: ignore[arg-type]
                               endpoints[:2]))
        recorder_session = open_session([], endpoints)
        try:
            flow = FlowControl(producer_session)
            recorder = Recorder(recorder_session, output, scenario=scenario, seed=seed, extra=extra, on_stop=flow.stop)
            recorder_name = f"recorder-{uuid.uuid4().hex}"
            ready = announce_ready(recorder_session, recorder_name)
            publisher = EventPublisher(producer_session)
            try:
                wait_ready(producer_session, {recorder_name, *(n.name for n in nodes)})
                if loop is not None:
                    loop.gate.attach(producer_session, stop)
                publish(events, publisher, flow, report, realtime=realtime, stop=stop)
                if nodes:
                    _wait_quiet(recorder)
                    for node in nodes:
                        node.close()
                    _wait_quiet(recorder)
            finally:
                if loop is not None:
                    loop.gate.close()
                publisher.close()
                flow.close()
                report.recorded = recorder.stop()
                ready.undeclare()
        finally:
            recorder_session.close()
    except EventlogError as e:
        errors = [n.error for n in nodes if n.error]
        if errors:  # a live node failed first: its error, not the producers' wait for it, is the cause
            raise EventlogError("; ".join(errors)) from e
        raise
    finally:
        for node in nodes:
            node.close()
        producer_session.close()
    errors = [n.error for n in nodes if n.error]
    if errors:
        raise EventlogError("; ".join(errors))
    report.wall_s = time.monotonic() - started
    return report
