"""The player: a log published back on zenoh in order, with its timing scaled, filtered, looped, skipped."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
import zenoh

from eventlog.bus.player import play
from eventlog.bus.session import schema_of
from eventlog.files.codec import encode
from eventlog.runtime.recording import wait_until_connected
from schemas import topics
from tests.log_support import START_NS, stream, write_log

PERIOD_NS = 10_000_000
EVENTS = stream(100, PERIOD_NS)
SPAN_S = 99 * PERIOD_NS / 1e9


class Received:
    """What a subscriber on ``eventlog/**`` got: (topic, schema, payload) in arrival order.

    Ready once the ``publisher`` session, when given, knows of the subscriber.
    """

    def __init__(self, session: zenoh.Session, publisher: zenoh.Session | None = None):
        self.samples: list[tuple[str, str, bytes]] = []
        self._subscriber = session.declare_subscriber("eventlog/**", self._on_sample)
        if publisher is not None:
            wait_until_connected(publisher)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        self.samples.append((str(sample.key_expr), schema_of(sample.encoding)[1], sample.payload.to_bytes()))

    def wait(self, count: int, timeout_s: float = 5.0) -> list[tuple[str, str, bytes]]:
        deadline = time.monotonic() + timeout_s
        while len(self.samples) < count and time.monotonic() < deadline:
            time.sleep(0.005)
        time.sleep(0.05)  # nothing more may arrive
        return self.samples


@pytest.fixture
def log(tmp_path: Path) -> Path:
    return write_log(tmp_path / "log.mcap", EVENTS)


def _published(events=EVENTS) -> list[tuple[str, str, bytes]]:
    ordered = sorted(events, key=lambda e: (e[1].header.stamp_ns, e[0], e[1].header.seq))
    return [(t, type(e).__schema__, encode(e)) for t, e in ordered]


def test_play_publishes_every_message_in_order_with_the_timing_scaled(bus, log: Path) -> None:
    listener, connector = bus
    received = Received(listener, connector)
    start = time.monotonic()
    sent = play(log, connector, rate=10)
    elapsed = time.monotonic() - start
    assert sent == 110 and received.wait(110) == _published()
    assert 0.7 * SPAN_S / 10 <= elapsed <= 0.3 + SPAN_S / 10, elapsed


def test_rate_two_takes_half_the_recorded_span(bus, log: Path) -> None:
    listener, connector = bus
    start = time.monotonic()
    play(log, connector, rate=2, topics=[topics.LEAP_GESTURE])
    elapsed = time.monotonic() - start
    assert 0.85 * 0.9 / 2 <= elapsed <= 0.3 + 0.9 / 2, elapsed  # the last gesture is 0.9 s after the first sample


def test_loop_starts_again_until_stopped(bus, log: Path) -> None:
    listener, connector = bus
    received = Received(listener, connector)
    stop = threading.Event()
    count = [0]

    def on_message(topic: str) -> None:
        count[0] += 1
        if count[0] == 250:
            stop.set()

    assert play(log, connector, rate=0, loop=True, stop=stop, on_message=on_message) == 250
    assert received.wait(250) == (_published() * 3)[:250]


def test_loop_over_nothing_to_play_ends(bus, log: Path) -> None:
    _, connector = bus
    assert play(log, connector, rate=0, loop=True, start_s=5.0) == 0


def test_cli_play_with_topics_and_start_skips_the_first_seconds(bus, cli, endpoint: str, log: Path) -> None:
    listener, _ = bus
    received = Received(listener)
    result = cli("play", log, "--rate", "0", "--topics", topics.LEAP_GESTURE, "--topics", topics.LASER_SAMPLE,
                 "--start", "0.5", "--connect", endpoint).ok()
    assert f"published 55 messages from {log}" in " ".join(result.stderr.split())
    later = [(t, e) for t, e in EVENTS if e.header.stamp_ns >= START_NS + 500_000_000]
    assert received.wait(55) == _published(later) and len(later) == 55


def test_cli_play_refuses_a_negative_rate(cli, log: Path) -> None:
    assert cli("play", log, "--rate", "-1").one_line_error() == "eventlog: --rate must be >= 0, not -1"
