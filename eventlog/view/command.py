"""The ``eventlog view`` verb: convert files (or watch the bus), report what was written, open the viewer."""

from __future__ import annotations

import threading
from collections.abc import Sequence
from contextlib import ExitStack
from pathlib import Path

import zenoh

from eventlog.cli.console import err, human_bytes, out
from eventlog.errors import EventlogError
from eventlog.files.output import atomic_output
from eventlog.view import viewer
from eventlog.view.convert import ViewStats, convert
from eventlog.view.drawing import Drawer, recording
from eventlog.view.live import LiveStats, watch


def default_output(files: Sequence[Path]) -> Path:
    """Where the recording goes when no output is given: beside the first file, as ``.rrd``."""
    return files[0].with_suffix(".rrd")


def view(files: Sequence[Path], output: Path | None, topics: Sequence[str] | None, *, spawn: bool = False,
         force: bool = False) -> ViewStats:
    """Write the recording, print a summary line (and a warning per cut file), spawn the viewer if asked."""
    target = output if output is not None else default_output(files)
    stats = convert(files, target, topics or None, force=force)
    for path, reason in stats.cut.items():
        err.print(f"[yellow]{path}: {reason}; shown up to the cut[/]")
    as_text = sum(stats.as_text.values())
    out.print(f"wrote {stats.output} ({human_bytes(stats.bytes)}): {stats.messages} messages from "
              f"{len(stats.files)} file(s) on {len(stats.rows)} entities"
              f"{f', {as_text} as text' if as_text else ''} in {stats.seconds:.2f} s")
    if spawn:
        viewer.open_viewer(stats.output)
    return stats


def view_live(session: zenoh.Session, stop: threading.Event, topics: Sequence[str] | None, *,
              output: Path | None = None, connect_viewer: str | None = None, serve: tuple[str, int] | None = None,
              force: bool = False, ready: threading.Event | None = None) -> LiveStats:
    """Stream the bus into one sink (a file, a remote viewer, a gRPC server, else a spawned viewer) until ``stop``;
    ``ready`` is set once the bus is watched."""
    if sum(x is not None for x in (output, connect_viewer, serve)) > 1:
        raise EventlogError("--live streams to one of -o, --connect-viewer, --serve (or a spawned viewer)")
    rec = recording(None, "eventlog live")
    with ExitStack() as stack:
        if output is not None:
            rec.save(stack.enter_context(atomic_output(output, force=force)))
        elif connect_viewer is not None:
            viewer.connect_viewer(rec, connect_viewer)
        elif serve is not None:
            url = viewer.serve(rec, *serve)
            err.print(f"serving the live view: connect with `rerun --connect {url}`")
        else:
            viewer.spawn(rec)
        def watching() -> None:
            err.print("viewing the bus live (Ctrl-C to stop)")
            if ready is not None:
                ready.set()

        stats = watch(session, Drawer(rec), stop, topics or None, watching)
        try:
            rec.flush(timeout_sec=viewer.PROBE_SECONDS * 5)
        except RuntimeError as e:
            raise EventlogError(f"the viewer went away: {e}") from None
        rec.disconnect()
    as_text = sum(stats.as_text.values())
    out.print(f"viewed {stats.messages} live messages{f', {as_text} as text' if as_text else ''}"
              f"{f', {stats.dropped} dropped (viewer too slow)' if stats.dropped else ''}"
              f"{f' -> {output}' if output is not None else ''}")
    return stats
