"""Verbs that rewrite logs: filter, merge, convert (each keeps metadata and attachments, and says what it kept)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from eventlog.cli.console import out
from eventlog.cli.options import MAX_DURATION_S, app, within
from eventlog.files.storage import local_file
from eventlog.files.writer import CHUNK_BYTES

Output = Annotated[Path, typer.Option("-o", "--output", help="MCAP file to write.", parser=local_file)]
Force = Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")]
Compression = Annotated[str, typer.Option(help="Chunk compression: zstd, lz4 or none.")]
ChunkBytes = Annotated[int, typer.Option(help="Close a chunk at this many bytes.")]


def _rewrite(inputs: list[Path], output: Path, compression: str, chunk_bytes: int, force: bool,
             topics: list[str] | None = None, start_s: float | None = None, end_s: float | None = None) -> None:
    from eventlog.bus.record_files import FilePlan
    from eventlog.files.rewrite import rewrite

    FilePlan(compression, chunk_bytes).check()
    out.print(rewrite(inputs, output, topics=topics, start_s=start_s, end_s=end_s, compression=compression,
                      chunk_bytes=chunk_bytes, force=force).summary(output))


@app.command("filter")
def filter_log(
    file: Annotated[Path, typer.Argument(help="MCAP file to read.", parser=local_file)],
    output: Output,
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Only these topics (repeatable).")] = None,
    start: Annotated[float | None, typer.Option(help="From this many seconds after the first message.")] = None,
    end: Annotated[float | None, typer.Option(help="Up to this many seconds after the first message.")] = None,
    compression: Compression = "zstd",
    chunk_bytes: ChunkBytes = CHUNK_BYTES,
    force: Force = False,
) -> None:
    """Copy a log keeping only some topics and a time window (like ``ros2 bag convert`` with filters)."""
    for name, value in (("--start", start), ("--end", end)):
        if value is not None:
            within(name, value, 0.0, MAX_DURATION_S, unit=" s")
    _rewrite([file], output, compression, chunk_bytes, force, topics, start, end)


@app.command()
def merge(
    files: Annotated[list[Path], typer.Argument(help="MCAP files to merge.", parser=local_file)],
    output: Output,
    compression: Compression = "zstd",
    chunk_bytes: ChunkBytes = CHUNK_BYTES,
    force: Force = False,
) -> None:
    """Merge logs into one: messages interleaved in log-time order, identical schemas stored once."""
    from eventlog.files.output import refuse_repeats

    refuse_repeats(files, "merging it would duplicate every message")
    _rewrite(files, output, compression, chunk_bytes, force)


@app.command()
def convert(
    file: Annotated[Path, typer.Argument(help="MCAP file to read.", parser=local_file)],
    output: Output,
    compression: Compression = "zstd",
    chunk_bytes: ChunkBytes = CHUNK_BYTES,
    force: Force = False,
) -> None:
    """Rewrite a log with another chunk compression or chunk size (a file from any writer comes out indexed)."""
    _rewrite([file], output, compression, chunk_bytes, force)
