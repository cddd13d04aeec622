"""Verbs that derive from logs: replay, run live, diff, view."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from eventlog.cli.console import err, out
from eventlog.cli.options import Connect, ConsumersOpt, Listen, SetOpt, app, at_least, open_peer, stop_on_signals
from eventlog.errors import EventlogError


@app.command()
def replay(
    inputs: Annotated[list[Path], typer.Argument(help="Recordings to replay.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Results file (a directory for several inputs).")],
    consumers: ConsumersOpt = None,
    settings: SetOpt = None,
    jobs: Annotated[int, typer.Option("-j", "--jobs", help="Parallel processes for several inputs.")] = 1,
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing outputs.")] = False,
) -> None:
    """Rebuild every derived result of recordings through the consumer graph into results MCAP files."""
    from eventlog.cli.progress import event_progress
    from eventlog.files.reader import LogReader
    from eventlog.runtime.consumer_specs import parse_settings, specs_for
    from eventlog.runtime.replay import check_inputs_agree, output_paths, replay_many

    at_least("--jobs", jobs, 1)
    check_inputs_agree(inputs)
    outputs = output_paths(inputs, output)
    topics, total = set(), 0
    for path in inputs:
        with LogReader(path) as reader:
            topics.update(c.topic for c in reader.contents.channels.values())
            total += reader.contents.statistics.message_count
    specs = specs_for(consumers.split(",") if consumers else None, parse_settings(settings or []), topics)
    with event_progress(total, "replay") as advance:
        results = replay_many(inputs, outputs, specs, jobs=jobs, force=force, progress=advance)
    for r in results:
        out.print(f"{r.input}: {r.events_in} events in, {r.events_out} derived -> {r.output}")


@app.command()
def run(
    consumers: Annotated[str | None, typer.Option("--consumers", help="Comma-separated consumer names "
                                                      "(default: all).")] = None,
    settings: SetOpt = None,
    listen: Listen = [],
    connect: Connect = [],
    duration: Annotated[float | None, typer.Option(help="Stop after this many seconds.")] = None,
) -> None:
    """Run consumers live: subscribe to their inputs on zenoh and publish their outputs back."""
    from consumers import CONSUMERS
    from eventlog.runtime.consumer_specs import parse_settings, specs_for
    from eventlog.runtime.live import run_live

    specs = specs_for(consumers.split(",") if consumers else sorted(CONSUMERS), parse_settings(settings or []))
    stop = stop_on_signals()
    if duration is not None:
        at_least("--duration", duration, 0)
        timer = threading.Timer(duration, stop.set)
        timer.daemon = True
        timer.start()
    session = open_peer(listen, connect, listens=False)
    err.print(f"running {', '.join(s.cls.name for s in specs)} (Ctrl-C to stop)")
    try:
        counts = run_live(session, specs, stop)
    finally:
        session.close()
    err.print(f"{counts['in']} events in, {counts['out']} published, {counts['undecodable']} undecodable")


@app.command()
def diff(
    a: Annotated[Path, typer.Argument(help="First log or results file.")],
    b: Annotated[Path, typer.Argument(help="Second log or results file.")],
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Only these topics.")] = None,
    rtol: Annotated[float, typer.Option(help="Relative tolerance for numbers.")] = 0.0,
    atol: Annotated[float, typer.Option(help="Absolute tolerance for numbers.")] = 0.0,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Compare two files topic by topic. Exit 0 = same within tolerance, 1 = different, 2 = error."""
    from eventlog.runtime.diff import Tolerance, diff_logs, to_json

    at_least("--rtol", rtol, 0)
    at_least("--atol", atol, 0)
    diffs = diff_logs(a, b, topics=topics, tolerance=Tolerance(rtol=rtol, atol=atol))
    if topics and not diffs:
        raise EventlogError(f"no topic of {a} or {b} matches {', '.join(topics)}")
    report = to_json(diffs)
    if as_json:
        out.print_json(json.dumps(report))
    else:
        print_diff(report)
    raise typer.Exit(0 if report["same"] else 1)


@app.command()
def view(
    files: Annotated[list[Path], typer.Argument(help="Recordings and results files to show together.")],
    output: Annotated[Path | None, typer.Option("-o", "--output", help="The .rrd to write (default: beside "
                                                   "the first file).")] = None,
    spawn: Annotated[bool, typer.Option("--spawn", help="Open the rerun viewer on the written file.")] = False,
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Only these topics (names or shell "
                                                        "patterns, repeatable).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")] = False,
) -> None:
    """Turn recordings and results into one rerun recording on the simulated-time timeline."""
    from eventlog.view.command import view as view_files

    view_files(files, output, topics, spawn=spawn, force=force)


def print_diff(report: dict) -> None:
    """The readable diff table, then the first difference and the field statistics of each changed topic."""
    table = Table()
    for column in ("topic", "A", "B", "result", "first difference"):
        table.add_column(column, justify="right" if column in ("A", "B") else "left")
    for t in report["topics"]:
        result = "same" if t["same"] else ("only in B" if not t["schema_a"] and not t["count_a"] else
                                           "only in A" if not t["schema_b"] and not t["count_b"] else
                                           "schema changed" if t["schema_changed"] else
                                           f"{t['differing_messages']} differ" if t["differing_messages"] else "counts differ")
        first = t["first_difference"]
        where = f"seq {first['seq']} {first['field']}: {first['a']!r} -> {first['b']!r}" if first else ""
        table.add_row(t["topic"], str(t["count_a"]), str(t["count_b"]),
                      result if t["same"] else f"[red]{result}[/]", where)
    out.print(table)
    for t in report["topics"]:
        if not t["same"] and t["fields"]:
            out.print(f"[bold]{t['topic']}[/] largest differences: " + ", ".join(
                f"{k} abs {v['max_abs']:.3g} rel {v['max_rel']:.3g}" for k, v in sorted(
                    t["fields"].items(), key=lambda kv: (-kv[1]["max_rel"], -kv[1]["max_abs"]))[:8]))
    out.print("same" if report["same"] else "[red]different[/]")
