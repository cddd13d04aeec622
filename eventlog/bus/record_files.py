"""The files a recording is made of: one, or numbered ones split by size or duration, or snapshots of a ring buffer.

Options are checked here once (one-line errors) and the recorder asks ``FilePlan`` when to start a new file
and what to call it: ``session.mcap`` split becomes ``session_0.mcap``, ``session_1.mcap``...
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

from eventlog.errors import EventlogError
from eventlog.files.writer import CHUNK_BYTES, COMPRESSIONS

MIN_CHUNK_BYTES = 1024


@dataclass(frozen=True)
class FilePlan:
    """How a recording is written to files."""

    compression: str = "zstd"
    chunk_bytes: int = CHUNK_BYTES
    max_bytes: int | None = None
    """Start a new file before one's messages and index would grow past this (its closing metadata comes on top)."""
    max_duration_s: float | None = None
    """Start a new file once one spans this much wall time."""
    snapshot_s: float | None = None
    """Keep only this many seconds in memory and write them to a new file when triggered."""

    def check(self) -> FilePlan:
        """Refuse bad values with one-line errors; return the plan."""
        if self.compression not in COMPRESSIONS:
            raise EventlogError(f"--compression must be one of {', '.join(COMPRESSIONS)}, not {self.compression!r}")
        if not MIN_CHUNK_BYTES <= self.chunk_bytes <= 2**31:
            raise EventlogError(f"--chunk-bytes must be from {MIN_CHUNK_BYTES} to 2^31, not {self.chunk_bytes}")
        if self.max_bytes is not None and not self.chunk_bytes <= self.max_bytes < 2**63:
            raise EventlogError(f"--max-bytes must be from one chunk (--chunk-bytes {self.chunk_bytes}) to 2^63-1, "
                                f"not {self.max_bytes}")
        for name, value in (("--max-duration", self.max_duration_s), ("--snapshot", self.snapshot_s)):
            if value is not None and not (math.isfinite(value) and 0 < value <= 1e9):
                raise EventlogError(f"{name} must be a number of seconds > 0 (at most 1e9), not {value}")
        if self.snapshot_s is not None and (self.max_bytes is not None or self.max_duration_s is not None):
            raise EventlogError("--snapshot writes one file per trigger: it does not take --max-bytes or "
                                "--max-duration")
        return self

    @property
    def numbered(self) -> bool:
        """Whether the recording is several numbered files."""
        return self.max_bytes is not None or self.max_duration_s is not None or self.snapshot_s is not None

    def path(self, output: Path, index: int) -> Path:
        """The ``index``-th file of a recording to ``output``."""
        return output.with_name(f"{output.stem}_{index}{output.suffix}") if self.numbered else output

    def split_due(self, file_bytes: int, span_ns: int) -> bool:
        """Whether a file whose messages and index would take ``file_bytes`` with the next message, or that spans
        ``span_ns``, is full."""
        return (self.max_bytes is not None and file_bytes > self.max_bytes) or \
            (self.max_duration_s is not None and span_ns >= self.max_duration_s * 1e9)


def merge_stats(into: dict, more: dict) -> None:
    """Add one file's per-topic ``TopicStats`` to the totals of the files before it."""
    for topic, s in more.items():
        total = into.get(topic)
        if total is None:
            into[topic] = type(s)(**{f.name: getattr(s, f.name) for f in fields(s)})
            continue
        for name in ("messages", "bytes", "dropped", "gaps", "restarts", "invalid", "oversized"):
            setattr(total, name, getattr(total, name) + getattr(s, name))
        total.schema = total.schema or s.schema
        total.tail_known = total.tail_known or s.tail_known
        for name, pick in (("first_ns", min), ("last_ns", max), ("last_receive_ns", max)):
            values = [v for v in (getattr(total, name), getattr(s, name)) if v is not None]
            setattr(total, name, pick(values) if values else None)
