"""The ``export`` verb: a log as tables for analysis (Parquet or CSV), one per topic."""

from __future__ import annotations

from typing import Annotated

import typer

from eventlog.cli.console import out
from eventlog.cli.options import app


@app.command()
def export(
    file: Annotated[str, typer.Argument(help="MCAP file (a path or an fsspec URL).")],
    output: Annotated[str, typer.Option("-o", "--output", help="Directory for the tables (created if missing; "
                                        "a path or an fsspec URL).")],
    fmt: Annotated[str, typer.Option("--format", help="parquet or csv.")] = "parquet",
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Only these topics (repeatable).")] = None,
    images: Annotated[str, typer.Option("--images", help="Bytes fields (image pixels): none (left out), inline "
                                        "(Parquet binary column) or files (one file each, the column names it).")]
    = "none",
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing tables.")] = False,
) -> None:
    """Write one table per topic: log_time and the events' flattened fields (``palm_position.x``, ...)."""
    from eventlog.files.export import export as export_log

    for table in export_log(file, output, fmt=fmt, topics=topics, images=images, force=force):
        out.print(f"{table.topic}: {table.rows} rows -> {table.path}")
