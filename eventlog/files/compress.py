"""Chunk compression, inline or on worker threads whose results come back in the order they were asked for.

zstandard and lz4 release the GIL while they compress, so a writer that hands its finished chunks to
``CompressionPool`` fills the next chunk while the cores compress the last ones. The pool is bounded: once
``max_pending`` chunks wait, ``submit`` first takes the oldest back (its memory bound); ``done`` gives back the
finished ones at the head only, so a file written from it has the order of a single-threaded writer.
"""

from __future__ import annotations

import os
import threading
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Generic, TypeVar

import lz4.frame
import zstandard

from eventlog.files.crc import crc32

T = TypeVar("T")
C = TypeVar("C")


def per_thread(make: Callable[[], C]) -> Callable[[], C]:
    """A getter of one ``make()`` for each thread that calls it: a zstd context may serve one call at a time (two
    threads decompressing through one report valid data as corrupt)."""
    local = threading.local()

    def get() -> C:
        made: C | None = getattr(local, "made", None)
        if made is None:
            made = local.made = make()
        return made
    return get


_zstd_compressor = per_thread(zstandard.ZstdCompressor)


def zstd_compress(data: bytes | bytearray) -> bytes:
    """``zstandard.compress(data)`` (level 3: mcap.Writer's bytes) with this thread's compression context, kept
    between chunks: a new one a chunk allocates and faults in its tables again (a sixth more time on depth frames)."""
    return _zstd_compressor().compress(data)


COMPRESSORS: dict[str, Callable[[bytes | bytearray], bytes]] = {
    "zstd": zstd_compress, "lz4": lz4.frame.compress, "": bytes}
"""Chunk compression by its name in the MCAP chunk record (mcap.Writer's calls, so the bytes are the same); each
takes any buffer (the chunk's ``bytearray``, not copied) and returns bytes."""
Taken = tuple[bytes | bytearray, bytes, int, T]
"""A chunk given back: its data, compressed data, CRC-32 of the data, and the caller's tag."""
PENDING_PER_THREAD = 2
"""Chunks a pool holds at most for each of its threads (each chunk at most the chunk size uncompressed, plus its
compressed copy): the writer's memory bound. Two a thread keep every core compressing while the writer waits for
the oldest: with one a thread a core idles from the moment its chunk is done until the writer, blocked on the
other, has filled the next (depth frames: 300 frames/s instead of 330-400 on two cores)."""


def compress_and_check(compress: Callable[[bytes | bytearray], bytes], data: bytes | bytearray) -> tuple[bytes, int]:
    """``data`` compressed and its CRC-32 (both release the GIL: the work a pool thread does)."""
    return compress(data), crc32(data)


def default_threads() -> int:
    """Compression threads for a writer that has the machine: one a core."""
    return os.cpu_count() or 1


class CompressionPool(Generic[T]):
    """Compresses chunk data and takes its CRC on ``threads`` worker threads; results (data, compressed data,
    CRC, tag) come back in submission order with the caller's ``tag`` (what it needs to write the chunk)."""

    def __init__(self, threads: int, max_pending: int | None = None):
        max_pending = PENDING_PER_THREAD * threads if max_pending is None else max_pending
        if threads < 1 or max_pending < 1:
            raise ValueError(f"a compression pool needs threads >= 1 and max_pending >= 1, not {threads}, "
                             f"{max_pending}")
        self._executor = ThreadPoolExecutor(threads, thread_name_prefix="eventlog-compress")
        self._pending: deque[tuple[Future[tuple[bytes, int]], bytes | bytearray, T]] = deque()
        self._max_pending = max_pending

    def submit(self, compress: Callable[[bytes | bytearray], bytes], data: bytes | bytearray,
               tag: T) -> Iterator[Taken[T]]:
        """Queue ``compress(data)``; yields the chunks that must be taken back first (the oldest while the pool
        is full, then any finished at the head)."""
        while len(self._pending) >= self._max_pending:
            yield self._take()
        self._pending.append((self._executor.submit(compress_and_check, compress, data), data, tag))
        yield from self.done()

    def done(self) -> Iterator[Taken[T]]:
        """The finished chunks at the head of the queue, in order (a compression error is raised here)."""
        while self._pending and self._pending[0][0].done():
            yield self._take()

    def drain(self) -> Iterator[Taken[T]]:
        """Every queued chunk, in order, waiting for each."""
        while self._pending:
            yield self._take()

    def _take(self) -> Taken[T]:
        future, data, tag = self._pending.popleft()
        compressed, crc = future.result()
        return data, compressed, crc, tag

    def __len__(self) -> int:
        return len(self._pending)

    def close(self) -> None:
        """Drop what is queued and stop the threads."""
        for future, _, _ in self._pending:
            future.cancel()
        self._pending.clear()
        self._executor.shutdown(wait=True)
