"""``record``'s helpers: the topic filter of --regex/--exclude, and the live status line on a terminal."""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.console import Console

from eventlog.bus.recorder import Recorder
from eventlog.cli.console import human_bytes
from eventlog.errors import EventlogError

STATUS_PERIOD_S = 1.0


def _compile(option: str, pattern: str | None) -> re.Pattern[str] | None:
    if pattern is None:
        return None
    try:
        return re.compile(pattern)
    except re.error as e:
        raise EventlogError(f"{option} {pattern!r} is not a regular expression: {e}") from None


def topic_filter(regex: str | None, exclude: str | None) -> Callable[[str], bool] | None:
    """Whether to record a topic: ``regex`` finds it and ``exclude`` does not (None: every topic)."""
    wanted, unwanted = _compile("--regex", regex), _compile("--exclude", exclude)
    if wanted is None and unwanted is None:
        return None
    return lambda topic: (wanted is None or wanted.search(topic) is not None) and \
        (unwanted is None or unwanted.search(topic) is None)


@contextmanager
def status_line(recorder: Recorder, console: Console, stop: threading.Event) -> Iterator[None]:
    """While the block runs, on a terminal, one line updated every second: messages, size, rate, drops by topic."""
    if not console.is_terminal:
        yield
        return
    done = threading.Event()

    def loop() -> None:
        before, then = 0, time.monotonic()
        while not (done.wait(STATUS_PERIOD_S) or stop.is_set()):
            totals = recorder.totals()
            messages = sum(s.messages for s in totals.values())
            now = time.monotonic()
            rate, before, then = (messages - before) / (now - then), messages, now
            drops = ", ".join(f"{t} {s.dropped}" for t, s in totals.items() if s.dropped)
            state = "paused  " if recorder.status()["paused"] else ""
            console.file.write(f"\r{state}{messages} messages  {human_bytes(sum(s.bytes for s in totals.values()))}"
                               f"  {rate:.0f}/s  dropped: {drops or 'none'}\x1b[K")
            console.file.flush()

    thread = threading.Thread(target=loop, name="eventlog-status", daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()
        console.file.write("\r\x1b[K")
