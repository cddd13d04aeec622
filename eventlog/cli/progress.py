"""Progress on stderr, shown only to a person at a terminal: a bar with events per second, or a live line."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

from eventlog.cli.console import err


@contextmanager
def event_progress(total: int, label: str) -> Iterator[Callable[[int], None]]:
    """Yield ``advance(n)``; the bar shows events done of ``total`` and the rate."""
    if not err.is_terminal:
        yield lambda n: None
        return
    columns = (TextColumn(label), BarColumn(), MofNCompleteColumn(),
               TextColumn("{task.fields[rate]:>10.0f} events/s"), TimeRemainingColumn())
    with Progress(*columns, console=err, transient=True) as bar:
        task = bar.add_task(label, total=total, rate=0.0)

        def advance(n: int) -> None:
            bar.advance(task, n)
            speed = bar.tasks[0].speed
            bar.update(task, rate=speed or 0.0)

        yield advance


@contextmanager
def live_line(console: Console, render: Callable[[], str], every_s: float,
              tick: Callable[[], None] | None = None) -> Iterator[None]:
    """While the block runs, on a terminal, one line rewritten every ``every_s`` with ``render()`` (after
    ``tick()``, when given), cleared at the end."""
    if not console.is_terminal:
        yield
        return
    done = threading.Event()

    def loop() -> None:
        while not done.wait(every_s):
            if tick is not None:
                tick()
            console.file.write(f"\r{render()}\x1b[K")
            console.file.flush()

    thread = threading.Thread(target=loop, name="eventlog-live-line", daemon=True)
    thread.start()
    try:
        yield
    finally:
        done.set()
        thread.join()
        console.file.write("\r\x1b[K")
