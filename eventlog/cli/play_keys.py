"""Keyboard control of a playing log on a terminal: space pauses and resumes, s steps, + and - change the rate."""

from __future__ import annotations

import os
import select
import sys
import termios
import tty
from collections.abc import Iterator
from contextlib import contextmanager

from rich.console import Console

from eventlog.bus.player import Player
from eventlog.cli.progress import live_line
from eventlog.errors import EventlogError

RATE_FACTOR = 2.0
KEY_POLL_S = 0.1


def press(player: Player, key: str) -> None:
    """Apply one key to the player."""
    rate = float(player.status()["rate"])  # type: ignore[arg-type]
    try:
        if key == " ":
            player.toggle()
        elif key == "s":
            player.step()
        elif key == "+":
            player.set_rate(rate * RATE_FACTOR if rate else 1.0)
        elif key == "-" and rate:
            player.set_rate(rate / RATE_FACTOR)
    except EventlogError:
        pass  # a rate pushed past what a float holds stays where it was


@contextmanager
def keyboard_controls(player: Player, console: Console) -> Iterator[None]:
    """While the block runs, read keys from the terminal (when stdin is one) and show a progress line."""
    if not (sys.stdin.isatty() and console.is_terminal):
        yield
        return
    fd = sys.stdin.fileno()
    saved = termios.tcgetattr(fd)

    def read_keys() -> None:
        while select.select([fd], [], [], 0)[0]:
            press(player, os.read(fd, 1).decode(errors="replace"))

    def render() -> str:
        s = player.status()
        state = "paused" if s["paused"] else f"x{s['rate']:g}"
        return (f"{s['position_s']:9.3f} / {s['duration_s']:.3f} s  {s['sent']} sent  {state}  "
                "(space pause, s step, +/- rate)")

    tty.setcbreak(fd)
    try:
        with live_line(console, render, KEY_POLL_S, read_keys):
            yield
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)
