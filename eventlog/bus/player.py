"""The player: publishes a log back onto zenoh with its recorded timing, like ``ros2 bag play``.

Topics go out on their keys (``eventlog.bus.keys``) in their own encodings (JSON as ``application/json``,
protobuf as ``application/protobuf``, with the schema name); the player serves the data of foreign
schemas on ``_eventlog/schema/**`` (put before the first message of each, and served to queries) so a
recorder writes them back whole. While it plays it answers
zenoh queries on ``CONTROL_ROOT``: ``pause``, ``resume``, ``step``, ``seek`` (payload: seconds from the
start of the log), ``rate`` (payload: the new rate) and ``status``; each reply is the status as JSON.
With ``clock``, the log time (ns, decimal text) goes out on ``CLOCK_KEY`` ``clock_hz`` times a second.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import zenoh

from eventlog.bus.keys import CONTROL_ROOT
from eventlog.bus.session import SCHEMA_ROOT, EventPublisher, announce_schema, schema_key
from eventlog.errors import EventlogError
from eventlog.files.reader import LogMessage, LogReader

PLAYER_ROOT = f"{CONTROL_ROOT}/player"
CONTROL_COMMANDS = ("pause", "resume", "step", "seek", "rate", "status")
CLOCK_KEY = f"{PLAYER_ROOT}/clock"
NO_SUBSCRIBER_GRACE_S = 1.0
"""After this long with no subscriber matching any played topic, the player warns (once)."""


@dataclass
class PlayOptions:
    """How to play a log. Times are log seconds unless said otherwise."""

    rate: float = 1.0
    """Speed factor; 0 publishes as fast as the bus takes the messages."""
    topics: Sequence[str] | None = None
    start_s: float = 0.0
    """Skip this many seconds from the first message."""
    duration_s: float | None = None
    """Play only this many seconds of the log from ``start_s``."""
    delay_s: float = 0.0
    """Wall seconds to wait before the first message."""
    loop: bool = False
    remap: Mapping[str, str] | None = None
    """Topic renames, FROM -> TO."""
    start_paused: bool = False
    clock_hz: float = 0.0
    """Publish the log time on ``CLOCK_KEY`` this often (0: not at all)."""


def check_remap(remap: Mapping[str, str], topics: Sequence[str]) -> None:
    """Refuse renames of topics the log lacks, or that make two topics one."""
    missing = sorted(set(remap) - set(topics))
    if missing:
        raise EventlogError(f"--remap: the log has no topic {missing[0]}")
    targets: dict[str, str] = {}
    for topic in topics:
        target = remap.get(topic, topic)
        if target in targets:
            raise EventlogError(f"--remap makes {targets[target]} and {topic} both {target}")
        targets[target] = topic


class Player:
    """One log being played onto a session; thread-safe controls (``pause``, ``seek``...) for queries or keys."""

    def __init__(self, path: str | Path, session: zenoh.Session, options: PlayOptions | None = None, *,
                 stop: threading.Event | None = None, on_message: Callable[[str], None] | None = None,
                 on_warning: Callable[[str], None] | None = None):
        self.options = options or PlayOptions()
        self.stop_event = stop or threading.Event()
        self.sent = 0
        self._session = session
        self._on_message = on_message
        self._on_warning = on_warning
        self._reader = LogReader(path)
        contents = self._reader.contents
        stats = contents.statistics
        self.first_ns = stats.message_start_time if stats and stats.message_count else 0
        self.end_ns = stats.message_end_time if stats and stats.message_count else 0
        self.topics = sorted({c.topic for c in contents.channels.values()})
        check_remap(self.options.remap or {}, self.topics)
        self._schemas = {s.name: s for s in contents.schemas.values() if s.name and s.data}
        self._announced: set[str] = set()
        self._publisher = EventPublisher(session)
        self._changed = threading.Condition()
        self._paused = self.options.start_paused
        self._steps = 0
        self._seek_ns: int | None = None
        self._rate = self.options.rate
        self._position_ns = self._start_ns()
        self._anchor: tuple[float, int] | None = None
        """(wall, log time) that the timing counts from; reset on resume, seek and rate changes."""
        self._queryables = [session.declare_queryable(f"{SCHEMA_ROOT}/**", self._serve_schema),
                            session.declare_queryable(f"{PLAYER_ROOT}/*", self._on_control)]

    def _start_ns(self) -> int:
        return self.first_ns + int(self.options.start_s * 1e9)

    def _end_ns(self) -> int | None:
        return None if self.options.duration_s is None else self._start_ns() + int(self.options.duration_s * 1e9)

    # controls

    def status(self) -> dict[str, object]:
        """Where the player is: log seconds from the first message, messages sent, paused, rate."""
        with self._changed:
            return {"position_s": round((self._position_ns - self.first_ns) / 1e9, 6),
                    "duration_s": round((self.end_ns - self.first_ns) / 1e9, 6), "sent": self.sent,
                    "paused": self._paused, "rate": self._rate}

    def pause(self) -> None:
        with self._changed:
            self._paused = True
            self._changed.notify_all()

    def resume(self) -> None:
        with self._changed:
            self._paused, self._anchor = False, None
            self._changed.notify_all()

    def toggle(self) -> None:
        self.resume() if self.status()["paused"] else self.pause()

    def step(self) -> None:
        """While paused, publish the next message."""
        with self._changed:
            self._steps += 1
            self._changed.notify_all()

    def seek(self, seconds: float) -> None:
        """Continue from ``seconds`` after the log's first message."""
        if not math.isfinite(seconds) or seconds < 0:
            raise EventlogError(f"seek must be to a finite time >= 0 s, not {seconds}")
        with self._changed:
            self._seek_ns, self._anchor = self.first_ns + int(seconds * 1e9), None
            self._changed.notify_all()

    def set_rate(self, rate: float) -> None:
        if not math.isfinite(rate) or rate < 0:
            raise EventlogError(f"rate must be a finite number >= 0, not {rate}")
        with self._changed:
            self._rate, self._anchor = rate, None
            self._changed.notify_all()

    def _on_control(self, query: zenoh.Query) -> None:
        command = str(query.key_expr).rsplit("/", 1)[-1]
        argument = query.payload.to_bytes().decode(errors="replace") if query.payload is not None else \
            query.parameters.get("value") or ""
        try:
            if command not in CONTROL_COMMANDS:
                raise EventlogError(f"unknown command {command!r}: one of {', '.join(CONTROL_COMMANDS)}")
            if command in ("seek", "rate"):
                try:
                    value = float(argument)
                except ValueError:
                    raise EventlogError(f"{command} needs a number, not {argument!r}") from None
                self.seek(value) if command == "seek" else self.set_rate(value)
            elif command != "status":
                getattr(self, command)()
            query.reply(query.key_expr, json.dumps(self.status()).encode())
        except EventlogError as e:
            query.reply_err(json.dumps({"error": str(e)}).encode())

    def _serve_schema(self, query: zenoh.Query) -> None:
        for name, schema in self._schemas.items():
            key = schema_key(name)
            if zenoh.KeyExpr(key).intersects(query.key_expr):
                query.reply(key, schema.data, attachment=schema.encoding.encode())

    # playing

    def run(self) -> int:
        """Publish until the end (or forever with ``loop``) or until stopped; return the messages published."""
        clock: tuple[threading.Event, threading.Thread] | None = None
        try:
            if self.options.delay_s and self.stop_event.wait(self.options.delay_s):
                return self.sent
            clock = self._start_clock()
            started = time.monotonic()
            warned = False
            while not self.stop_event.is_set():
                sent_before = self.sent
                for message in self._messages():
                    self._publish(message)
                    if not warned and time.monotonic() - started >= NO_SUBSCRIBER_GRACE_S:
                        warned = self._warn_if_unheard()
                if not self.options.loop or self.sent == sent_before:  # a pass with nothing to play would loop forever
                    break
                with self._changed:
                    self._position_ns, self._anchor = self._start_ns(), None
            if not warned and self.sent:
                self._warn_if_unheard()
            return self.sent
        finally:
            if clock is not None:  # the clock stops and is joined before the session can close under it
                done, thread = clock
                done.set()
                thread.join()
            self.close()

    def _messages(self) -> Iterator[LogMessage]:
        """The messages to publish, each returned when its time has come (honouring pause, step, seek, rate)."""
        start_ns = self._position_ns
        while True:
            restarted = False
            for m in self._reader.messages(self.options.topics, start_ns=start_ns, end_ns=self._end_ns(), raw=True):
                if not self._wait_for(m.log_time):
                    if self._seek_ns is None:
                        return
                    start_ns, restarted = self._take_seek(), True
                    break
                yield m
            if not restarted:
                return

    def _take_seek(self) -> int:
        with self._changed:
            target, self._seek_ns = self._seek_ns, None
            assert target is not None  # called only after a seek was asked for
            self._position_ns = target
            return target

    def _wait_for(self, log_time: int) -> bool:
        """Wait until ``log_time`` is due; False when stopped or asked to seek."""
        with self._changed:
            while True:
                if self.stop_event.is_set() or self._seek_ns is not None:
                    return False
                if self._paused:
                    if self._steps:
                        self._steps -= 1
                        self._position_ns = log_time
                        return True
                    self._changed.wait(0.1)
                    continue
                if self._anchor is None:
                    self._anchor = (time.monotonic(), self._position_ns)
                due = 0.0 if self._rate == 0 else \
                    self._anchor[0] + (log_time - self._anchor[1]) / 1e9 / self._rate - time.monotonic()
                if due <= 0:
                    self._position_ns = log_time
                    return True
                self._changed.wait(min(due, 0.1))

    def _publish(self, m: LogMessage) -> None:
        topic = (self.options.remap or {}).get(m.topic, m.topic)
        schema = self._schemas.get(m.schema)
        if schema is not None and m.schema not in self._announced:  # before the first message that needs it
            self._announced.add(m.schema)
            announce_schema(self._session, m.schema, schema.encoding, schema.data)
        self._publisher.publish_bytes(topic, m.data, m.schema, m.encoding, seq=m.sequence)
        with self._changed:
            self.sent += 1
        if self._on_message is not None:
            self._on_message(topic)

    def _warn_if_unheard(self) -> bool:
        """Warn when no subscriber matches any topic played; return True once the check is done."""
        publishers = self._publisher.publishers.values()
        if not any(p.matching_status.matching for p in publishers):  # type: ignore[attr-defined]  # stub: bool
            if self._on_warning is not None:
                self._on_warning(f"no subscriber matches the {len(self._publisher.publishers)} topics played "
                                 f"(after {NO_SUBSCRIBER_GRACE_S:g} s)")
        return True

    def _start_clock(self) -> tuple[threading.Event, threading.Thread] | None:
        if not self.options.clock_hz:
            return None
        done = threading.Event()
        publisher = self._session.declare_publisher(CLOCK_KEY)

        def tick() -> None:
            period = 1.0 / self.options.clock_hz
            while not (done.wait(period) or self.stop_event.is_set()):
                with self._changed:
                    now = self._position_ns
                publisher.put(str(now).encode())
            publisher.undeclare()

        thread = threading.Thread(target=tick, name="eventlog-clock", daemon=True)
        thread.start()
        return done, thread

    def close(self) -> None:
        for queryable in self._queryables:
            queryable.undeclare()
        self._queryables.clear()
        self._publisher.close()
        self._reader.close()


def play(path: str | Path, session: zenoh.Session, *, rate: float = 1.0, topics: Sequence[str] | None = None,
         start_s: float = 0.0, loop: bool = False, stop: threading.Event | None = None,
         on_message: Callable[[str], None] | None = None) -> int:
    """Publish the messages of ``path`` in log order, ``rate`` times as fast as recorded (0: flat out),
    skipping ``start_s`` seconds from the first message. Returns the number of messages published."""
    options = PlayOptions(rate=rate, topics=topics, start_s=start_s, loop=loop)
    return Player(path, session, options, stop=stop, on_message=on_message).run()
