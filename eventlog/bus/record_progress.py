"""How many samples the recorder has taken off the bus, published on ``PROGRESS_KEY`` for flow control.

The writer thread only records the count (``report``); a thread of its own puts it on zenoh. A put releases the GIL
and then waits to take it back, about 1 ms while the intake and compression threads run: on the writer's thread
that was a fifth of its time with small events.
"""

from __future__ import annotations

import threading

import zenoh

PROGRESS_KEY = "_eventlog/recorder/progress"
"""Where the recorder publishes how many samples it has taken off the bus (for flow control)."""


class ProgressReporter:
    """Publishes the latest count given to ``report`` (counts reported while a put is under way are merged into
    the next); ``close`` publishes the last one before it returns."""

    def __init__(self, session: zenoh.Session):
        self._publisher = session.declare_publisher(PROGRESS_KEY)
        self._changed = threading.Condition()
        self._taken = self._sent = 0
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="eventlog-progress", daemon=True)
        self._thread.start()

    def report(self, taken: int) -> None:
        with self._changed:
            self._taken = taken
            self._changed.notify()

    def _run(self) -> None:
        while True:
            with self._changed:
                self._changed.wait_for(lambda: self._taken != self._sent or self._closed)
                if self._taken == self._sent:
                    return  # closed, and the last count is out
                taken = self._taken
            self._publisher.put(str(taken).encode())
            self._sent = taken

    def close(self) -> None:
        with self._changed:
            self._closed = True
            self._changed.notify()
        self._thread.join()
        self._publisher.undeclare()
