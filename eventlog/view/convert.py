"""Recordings and results files -> one rerun recording (.rrd) on a simulated-time timeline.

The files' messages are merged in log-time order and drawn by ``drawing.Drawer`` (the live view's
drawing path too). A cut file shows everything up to the cut and says so.
"""

from __future__ import annotations

import heapq
import time
import uuid
from collections import Counter
from collections.abc import Iterator, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path

from eventlog.cli.progress import event_progress
from eventlog.errors import EventlogError
from eventlog.files.output import atomic_output, check_output
from eventlog.files.reader import LogMessage, LogReader
from eventlog.view import text
from eventlog.view.drawing import Drawer, recording, selected

PROGRESS_EVERY = 256
"""Messages between progress bar updates."""


@dataclass
class ViewStats:
    """What a conversion wrote."""

    output: Path
    files: list[Path]
    messages: int = 0
    drawn: Counter[str] = field(default_factory=Counter)
    """Messages shown by a handler, by schema."""
    as_text: Counter[str] = field(default_factory=Counter)
    """Messages shown only as a text log (unknown schemas, foreign encodings, undrawable), by schema."""
    cut: dict[Path, str] = field(default_factory=dict)
    """Files that were cut short, and why reading stopped."""
    rows: dict[str, int] = field(default_factory=dict)
    """Rows sent per entity path."""
    bytes: int = 0
    seconds: float = 0.0


def convert(paths: Sequence[str | Path], output: str | Path, topics: Sequence[str] | None = None, *,
            force: bool = False) -> ViewStats:
    """Write the messages of ``paths`` (optionally only the topics matching ``topics``, exact names or
    shell-style patterns) into the rerun recording ``output``, atomically."""
    started = time.perf_counter()
    files = [Path(p) for p in paths]
    if not files:
        raise EventlogError("no input file given")
    stats = ViewStats(output=Path(output), files=files)
    check_output(output, force=force, inputs=files)
    with ExitStack() as stack:
        readers = [stack.enter_context(LogReader(f, partial=True)) for f in files]
        selections = [_select(r, topics) for r in readers]
        if topics and not any(selections):
            raise EventlogError(f"no topic of {', '.join(map(str, files))} matches --topics {', '.join(topics)}")
        total = sum(_count(r, s) for r, s in zip(readers, selections))
        with atomic_output(output, force=force) as tmp:
            rec = recording(_recording_id(files), ", ".join(f.name for f in files))
            rec.save(tmp)
            drawer = Drawer(rec)
            for reader in readers:
                text.file_metadata(drawer.scene, reader.path.name, reader.contents.metadata)
            with event_progress(total, "view") as advance:
                for n, message in enumerate(_merged(readers, selections), 1):
                    drawer.show(message)
                    if n % PROGRESS_EVERY == 0:
                        advance(PROGRESS_EVERY)
                advance(drawer.stats.messages % PROGRESS_EVERY)
            for reader in readers:
                if reader.contents.cut:
                    stats.cut[reader.path] = reader.contents.cut
                    text.note(drawer.scene, f"{reader.path}: {reader.contents.cut}; shown up to the cut", warn=True)
            stats.rows = drawer.finish()
            stats.messages, stats.drawn, stats.as_text = (drawer.stats.messages, drawer.stats.drawn,
                                                          drawer.stats.as_text)
            rec.flush()
            rec.disconnect()
    stats.bytes = stats.output.stat().st_size
    stats.seconds = time.perf_counter() - started
    return stats


def _select(reader: LogReader, patterns: Sequence[str] | None) -> set[str] | None:
    """The file's topics that match the patterns (None: all of them)."""
    if not patterns:
        return None
    return {c.topic for c in reader.contents.channels.values() if selected(c.topic, patterns)}


def _count(reader: LogReader, topics: set[str] | None) -> int:
    """Messages the file holds on these topics, for the progress bar."""
    stats = reader.contents.statistics
    if stats is None:
        return 0
    channels = reader.contents.channels
    return sum(n for cid, n in stats.channel_message_counts.items()
               if topics is None or (cid in channels and channels[cid].topic in topics))


def _merged(readers: Sequence[LogReader], selections: Sequence[set[str] | None]) -> Iterator[LogMessage]:
    """The messages of all files in log-time order (files in the order given at equal times)."""
    streams = [r.messages(s, raw=True) for r, s in zip(readers, selections) if s is None or s]
    return heapq.merge(*streams, key=lambda m: m.log_time)


def _recording_id(files: Sequence[Path]) -> str:
    """The same inputs give the same recording id, so the viewer replaces an older conversion."""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, "|".join(str(f.resolve()) for f in files)))
