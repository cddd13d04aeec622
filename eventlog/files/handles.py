"""One open file a thread: a log read from several threads at once, each seeking on a handle of its own."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import IO

from eventlog.errors import EventlogError


class ThreadHandles:
    """Handles of one file opened by ``opener``, one for each thread that asks (``get``), all closed by ``close``.

    A reader seeks, then reads: two threads on one handle move each other's position and read the wrong bytes,
    so each thread gets its own; a handle asked for after ``close`` is an ``EventlogError`` naming ``what``.
    """

    def __init__(self, opener: Callable[[], IO[bytes]], first: IO[bytes], what: str):
        self._opener = opener
        self._what = what
        self._local = threading.local()
        self._local.handle = first
        self._all = [first]
        self._lock = threading.Lock()
        self._closed = False

    def get(self) -> IO[bytes]:
        """This thread's handle (opened on its first call)."""
        handle: IO[bytes] | None = getattr(self._local, "handle", None)
        if handle is None or self._closed:
            with self._lock:
                if self._closed:
                    raise EventlogError(f"{self._what}: the log is closed")
                handle = self._local.handle = self._opener()
                self._all.append(handle)
        return handle

    def close(self) -> None:
        with self._lock:
            self._closed = True
            handles, self._all = self._all, []
        for handle in handles:
            handle.close()
