"""The ``eventlog view`` verb: convert, report what was written, open the viewer if asked."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from eventlog.cli.console import err, human_bytes, out
from eventlog.view.convert import ViewStats, convert
from eventlog.view.viewer import open_viewer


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
        open_viewer(stats.output)
    return stats
