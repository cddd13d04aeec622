"""The lines a person at a terminal sees: play's keys and progress, record's status; nothing when not a terminal."""

from __future__ import annotations

import io
import time
from pathlib import Path

from rich.console import Console

from eventlog.bus.player import Player
from eventlog.bus.recorder import Recorder
from eventlog.cli.play_keys import press
from eventlog.cli.progress import live_line
from eventlog.cli.record_status import status_line
from schemas import topics
from tests.log_support import START_NS, laser, write_log


def test_keys_pause_resume_step_and_change_the_rate(bus, tmp_path: Path) -> None:
    log = write_log(tmp_path / "log.mcap", [(topics.LASER_SAMPLE, laser(0, START_NS))])
    player = Player(log, bus[1])
    try:
        press(player, " ")
        assert player.status()["paused"]
        press(player, "+")
        press(player, "+")
        assert player.status()["rate"] == 4.0
        press(player, "-")
        press(player, "x")  # not a key of the player's
        assert player.status()["rate"] == 2.0
        press(player, " ")
        assert not player.status()["paused"]
    finally:
        player.close()


def test_a_live_line_is_drawn_on_a_terminal_only() -> None:
    screen = io.StringIO()
    with live_line(Console(file=screen, force_terminal=True), lambda: "42 messages", 0.02):
        time.sleep(0.1)
    assert "\r42 messages\x1b[K" in screen.getvalue() and screen.getvalue().endswith("\r\x1b[K")
    piped = io.StringIO()
    with live_line(Console(file=piped, force_terminal=False), lambda: "42 messages", 0.02):
        time.sleep(0.05)
    assert piped.getvalue() == ""


def test_the_record_status_line_counts_messages_and_drops(bus, tmp_path: Path, monkeypatch) -> None:
    from eventlog.cli import record_status

    monkeypatch.setattr(record_status, "STATUS_PERIOD_S", 0.02)
    recorder = Recorder(bus[0], tmp_path / "r.mcap")
    screen = io.StringIO()
    try:
        with status_line(recorder, Console(file=screen, force_terminal=True)):
            time.sleep(0.1)
    finally:
        recorder.stop()
    assert "0 messages  0 B" in screen.getvalue() and "dropped: none" in screen.getvalue()
