"""play's options and controls: remap, delay, playback duration, clock, start paused, and zenoh queries."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest
import zenoh

from eventlog.bus.player import CLOCK_KEY, Player, PlayOptions
from schemas import topics
from tests.log_support import START_NS, laser, write_log
from tests.test_player import Received

PERIOD_NS = 10_000_000


@pytest.fixture
def log(tmp_path: Path) -> Path:
    return write_log(tmp_path / "log.mcap", [(topics.LASER_SAMPLE, laser(i, START_NS + i * PERIOD_NS))
                                             for i in range(100)])


def _control(session: zenoh.Session, command: str, value: str | None = None) -> dict:
    replies = list(session.get(f"_eventlog/player/{command}", payload=value, timeout=5))
    assert len(replies) == 1
    reply = replies[0]
    return json.loads(reply.ok.payload.to_bytes()) if reply.ok is not None else \
        json.loads(reply.err.payload.to_bytes())


def _seqs(received: Received) -> list[int]:
    return [json.loads(p)["header"]["seq"] for _, _, p in received.samples]


def test_remap_playback_duration_and_delay(bus, log: Path) -> None:
    listener, connector = bus
    received = Received(listener, connector)
    started = time.monotonic()
    options = PlayOptions(rate=0, remap={topics.LASER_SAMPLE: "eventlog/laser/renamed"}, start_s=0.1,
                          duration_s=0.2, delay_s=0.3)
    assert Player(log, connector, options).run() == 20
    assert time.monotonic() - started >= 0.3
    assert {t for t, _, _ in received.wait(20)} == {"eventlog/laser/renamed"} and _seqs(received) == list(range(10, 30))


def test_pause_step_seek_rate_and_resume_over_zenoh_queries(bus, log: Path) -> None:
    listener, connector = bus
    received = Received(listener, connector)
    player = Player(log, connector, PlayOptions(rate=1.0, start_paused=True))
    thread = threading.Thread(target=player.run)
    thread.start()
    try:
        time.sleep(0.3)
        assert received.samples == [] and _control(listener, "status")["paused"]
        _control(listener, "step")
        _control(listener, "step")
        received.wait(2)
        assert _seqs(received) == [0, 1]
        assert _control(listener, "seek", "0.9")["paused"]
        assert _control(listener, "rate", "0")["rate"] == 0
        assert _control(listener, "rate", "fast") == {"error": "rate needs a number, not 'fast'"}
        assert "unknown command" in _control(listener, "jump")["error"]
        _control(listener, "resume")
        thread.join(5)
        assert not thread.is_alive()
    finally:
        player.stop_event.set()
        thread.join()
    received.wait(12)
    assert _seqs(received) == [0, 1, *range(90, 100)]


def test_the_clock_publishes_the_log_time(bus, log: Path) -> None:
    listener, connector = bus
    ticks: list[int] = []
    subscriber = listener.declare_subscriber(CLOCK_KEY, lambda s: ticks.append(int(s.payload.to_bytes())))
    Received(listener, connector)
    Player(log, connector, PlayOptions(rate=1.0, clock_hz=50)).run()
    subscriber.undeclare()
    assert len(ticks) >= 20 and ticks == sorted(ticks)
    assert START_NS <= ticks[0] and ticks[-1] <= START_NS + 99 * PERIOD_NS


@pytest.mark.parametrize("args, error", [
    (["--remap", "eventlog/laser/sample"], "--remap takes FROM:TO"),
    (["--remap", "eventlog/nosuch:x"], "--remap: the log has no topic eventlog/nosuch"),
    (["--delay", "-1"], "--delay must be >= 0"),
    (["--rate", "nan"], "--rate must be a finite number"),
    (["--playback-duration", "inf"], "--playback-duration must be a finite number"),
])
def test_bad_play_options_are_one_line_errors(cli, endpoint: str, log: Path, args: list[str], error: str) -> None:
    assert error in cli("play", log, "--connect", endpoint, *args).one_line_error()


def test_a_remap_that_makes_two_topics_one_is_refused(cli, endpoint: str, tmp_path: Path) -> None:
    log = write_log(tmp_path / "two.mcap", [(topics.LASER_SAMPLE, laser(0, START_NS)),
                                           ("eventlog/laser/other", laser(0, START_NS))])
    error = cli("play", log, "--remap", f"eventlog/laser/other:{topics.LASER_SAMPLE}").one_line_error()
    assert error == f"eventlog: --remap makes eventlog/laser/other and {topics.LASER_SAMPLE} both {topics.LASER_SAMPLE}"


def test_play_warns_of_a_topic_the_log_lacks(bus, cli, endpoint: str, log: Path) -> None:
    listener, _ = bus
    received = Received(listener)
    result = cli("play", log, "--rate", "0", "--topics", "eventlog/nosuch", "--topics", topics.LASER_SAMPLE,
                 "--connect", endpoint).ok()
    assert f"warning: {log} has no topic eventlog/nosuch" in " ".join(result.stderr.split())
    assert len(received.wait(100)) == 100
