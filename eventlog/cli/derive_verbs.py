"""Verbs that derive from logs or the bus: replay, run live, diff, view, bridge."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from eventlog.cli.console import err, out
from eventlog.cli.options import (
    CONNECT_TIMEOUT_S,
    ConfigFile,
    Connect,
    ConsumersOpt,
    Listen,
    Mode,
    Multicast,
    SetOpt,
    app,
    at_least,
    consumer_names,
    finite,
    port_number,
    session_args,
    stop_after,
    within,
)
from eventlog.errors import EventlogError
from eventlog.files.storage import local_file

if TYPE_CHECKING:
    import zenoh

    from eventlog.runtime.batch import ReplayTask, TaskOutcome
    from eventlog.runtime.consumer_specs import ConsumerSpec


MAX_JOBS = 64
"""The most local processes ``--jobs`` may start (a resource limit: each is a whole Python process)."""
Jobs = Annotated[int, typer.Option("-j", "--jobs", help=f"Parallel local processes (at most {MAX_JOBS}).")]
Simulate = Annotated[bool, typer.Option("--simulate", help="Run the simulated robots again on the consumers' "
                                         "commands instead of taking the robots' recorded reports.")]
Cluster = Annotated[str | None, typer.Option("--cluster", help="Dask scheduler address (tcp://host:8786): "
                                             "run the tasks on that cluster instead of locally.")]


@app.command()
def replay(
    inputs: Annotated[list[str], typer.Argument(help="Recordings to replay (paths or fsspec URLs).")],
    output: Annotated[str, typer.Option("-o", "--output", help="Results file (a directory for several inputs); "
                                        "a path or an fsspec URL.")],
    consumers: ConsumersOpt = None,
    settings: SetOpt = None,
    jobs: Jobs = 1,
    cluster: Cluster = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing outputs.")] = False,
    simulate: Simulate = False,
) -> None:
    """Rebuild every derived result of recordings through the consumer graph into results MCAP files."""
    from eventlog.runtime.replay import check_inputs_agree, output_paths

    within("--jobs", jobs, 1, MAX_JOBS, limit="a resource limit: one process each")
    topics, messages = check_inputs_agree(inputs)
    outputs = output_paths(inputs, output)
    specs = _specs(topics, consumers, settings or [])
    tasks = [_task(i, o, specs, "", force, inputs, simulate) for i, o in zip(inputs, outputs)]
    outcomes = _run(tasks, jobs, cluster, messages, "replay")
    for o in outcomes:
        if o.result:
            out.print(f"{o.result.input}: {o.result.events_in} events in, {o.result.events_out} derived "
                      f"-> {o.result.output}")
    _fail_on(outcomes)


@app.command()
def sweep(
    inputs: Annotated[list[str], typer.Argument(help="Recordings to replay at every grid point (paths or "
                                                "fsspec URLs).")],
    grid: Annotated[list[str], typer.Option("--grid", help="consumer.param=v1,v2,... (repeatable; the grid is "
                                            "the product of its lines).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Directory for results and the summary.")],
    consumers: ConsumersOpt = None,
    settings: SetOpt = None,
    jobs: Jobs = 1,
    cluster: Cluster = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite existing outputs.")] = False,
    simulate: Simulate = False,
) -> None:
    """Replay recordings at every point of a grid of consumer settings; a summary table (JSON, plot)."""
    from eventlog.files.storage import name_of
    from eventlog.runtime.replay import check_inputs_agree
    from eventlog.runtime.sweep import grid_points, parse_grid, point_name, summary, write_summary

    within("--jobs", jobs, 1, MAX_JOBS, limit="a resource limit: one process each")
    topics, messages = check_inputs_agree(inputs)
    if len({name_of(p) for p in inputs}) != len(inputs):
        raise EventlogError("several inputs share a file name; sweep them separately")
    if output.exists() and not output.is_dir():
        raise EventlogError(f"{output}: -o must be a directory")
    lines = [parse_grid(g) for g in grid]
    both = sorted({line.key for line in lines} & {s.partition("=")[0].strip() for s in settings or []})
    if both:
        raise EventlogError(f"--set {both[0]} and --grid {both[0]}: the grid would override the setting; give one")
    points = grid_points(lines)
    tasks = []
    for point in points:
        specs = _specs(topics, consumers, [*(settings or []), *point])
        directory = output / point_name(point)
        directory.mkdir(parents=True, exist_ok=True)
        tasks += [_task(i, directory / f"{Path(name_of(i)).stem}.results.mcap", specs, point_name(point), force,
                        inputs, simulate) for i in inputs]
    outcomes = _run(tasks, jobs, cluster, messages * len(points), "sweep")
    report = summary(points, outcomes)
    json_path, png_path = write_summary(report, output)
    table = Table("point", "metrics (mean over recordings)", "failed")
    for row in report["points"]:
        table.add_row(row["point"], ", ".join(f"{k} {v:.4g}" for k, v in row["metrics"].items()),
                      str(len(row["failed"])))
    out.print(table)
    out.print(f"{len(tasks)} tasks, {report['failed']} failed; summary {json_path}, plot {png_path}")
    _fail_on(outcomes)


def _specs(topics: set[str], consumers: str | None, settings: list[str]) -> tuple[ConsumerSpec, ...]:
    from eventlog.runtime.consumer_specs import parse_settings, specs_for

    return tuple(specs_for(consumer_names(consumers), parse_settings(settings), topics))


def _task(input_path: str | Path, output: str | Path, specs: tuple[ConsumerSpec, ...], label: str, force: bool,
          inputs: Sequence[str | Path], simulate: bool = False) -> ReplayTask:
    from eventlog.files.output import check_output, refuse_inputs
    from eventlog.files.storage import is_url
    from eventlog.runtime.batch import ReplayTask

    if is_url(output):  # a URL's existence is checked where it is written (its folder made there)
        refuse_inputs(output, inputs)
    else:
        check_output(output, force=force, inputs=inputs)
    return ReplayTask(input_path, output, specs, label, force, simulate)


def _run(tasks: list[ReplayTask], jobs: int, cluster: str | None, messages: int, what: str) -> list[TaskOutcome]:
    """Run the tasks locally or on the cluster behind a progress bar of the ``messages`` they read."""
    from eventlog.cli.progress import event_progress
    from eventlog.runtime.batch import check_address, executor, run_tasks

    if cluster is not None:
        check_address(cluster)
    with event_progress(messages, what) as advance, executor(min(jobs, len(tasks)), cluster) as pool:
        return run_tasks(tasks, pool, done=lambda o: advance(o.result.events_in if o.result else 0))


def _fail_on(outcomes: list[TaskOutcome]) -> None:
    failed = [o for o in outcomes if not o.result]
    for o in failed:
        tries = f" after {o.tries} tries" if o.tries > 1 else ""
        err.print(f"eventlog: {o.task.input} ({o.task.label or 'replay'}) failed{tries}: {o.error}")
    if failed:
        raise typer.Exit(1)


@app.command()
def run(
    consumers: Annotated[str | None, typer.Option("--consumers", help="Comma-separated consumer names "
                                                      "(default: all).")] = None,
    settings: SetOpt = None,
    listen: Listen = None,
    connect: Connect = None,
    mode: Mode = None,
    config: ConfigFile = None,
    multicast_scouting: Multicast = False,
    duration: Annotated[float | None, typer.Option(help="Stop after this many seconds.")] = None,
) -> None:
    """Run consumers live: subscribe to their inputs on zenoh and publish their outputs back."""
    from eventlog.runtime.consumer_specs import all_consumers, parse_settings, specs_for
    from eventlog.runtime.live import run_live

    specs = specs_for(consumer_names(consumers) or sorted(all_consumers()), parse_settings(settings or []))
    stop = stop_after(duration)
    session = session_args(listen, connect, mode, config, multicast_scouting).open(
        listens=False, connect_timeout_s=CONNECT_TIMEOUT_S)
    err.print(f"running {', '.join(s.cls.name for s in specs)} (Ctrl-C to stop)")
    try:
        counts = run_live(session, specs, stop)
    finally:
        session.close()
    err.print(f"{counts['in']} events in, {counts['out']} published, {counts['undecodable']} undecodable")


@app.command()
def diff(
    a: Annotated[str, typer.Argument(help="First log or results file (a path or an fsspec URL).")],
    b: Annotated[str, typer.Argument(help="Second log or results file (a path or an fsspec URL).")],
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Only these topics.")] = None,
    rtol: Annotated[float, typer.Option(help="Relative tolerance for numbers.")] = 0.0,
    atol: Annotated[float, typer.Option(help="Absolute tolerance for numbers.")] = 0.0,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
    report_kind: Annotated[str | None, typer.Option("--report", help="Also write a report for CI: junit "
                                                    "(a test per topic) or markdown (a table).")] = None,
    report_file: Annotated[Path | None, typer.Option("-o", "--output", help="The report file (with --report).",
                                                    parser=local_file)] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing report.")] = False,
) -> None:
    """Compare two files topic by topic. Exit 0 = same within tolerance, 1 = different, 2 = error."""
    from eventlog.files.output import atomic_output, check_output
    from eventlog.runtime.diff import Tolerance, diff_logs, to_json
    from eventlog.runtime.diff_report import REPORTS, render

    at_least("--rtol", finite("--rtol", rtol), 0)
    at_least("--atol", finite("--atol", atol), 0)
    if (report_kind is None) != (report_file is None):
        raise EventlogError("--report and -o go together: --report junit|markdown -o FILE")
    if report_kind is not None and report_kind not in REPORTS:
        raise EventlogError(f"--report must be one of {', '.join(REPORTS)}, not {report_kind!r}")
    if report_file is not None:
        check_output(report_file, force=force, inputs=[a, b])
    diffs = diff_logs(a, b, topics=topics, tolerance=Tolerance(rtol=rtol, atol=atol))
    if topics and not diffs:
        raise EventlogError(f"no topic of {a} or {b} matches {', '.join(topics)}")
    report = to_json(diffs)
    if report_kind is not None and report_file is not None:
        with atomic_output(report_file, force=force, inputs=[a, b]) as tmp:
            tmp.write_bytes(render(report_kind, report, str(a), str(b)))
    if as_json:
        out.print_json(json.dumps(report))
    else:
        print_diff(report)
    raise typer.Exit(0 if report["same"] else 1)


@app.command()
def view(
    files: Annotated[list[Path] | None, typer.Argument(help="Recordings and results files to show together.",
                                                      parser=local_file)] = None,
    output: Annotated[Path | None, typer.Option("-o", "--output", help="The .rrd to write (default: beside "
                                                   "the first file; with --live, instead of a viewer).",
                                                parser=local_file)] = None,
    spawn: Annotated[bool, typer.Option("--spawn", help="Open the rerun viewer on the written file.")] = False,
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Only these topics (names or shell "
                                                        "patterns, repeatable).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")] = False,
    live: Annotated[bool, typer.Option("--live", help="Watch the zenoh bus instead of files (a spawned viewer "
                                          "unless -o, --connect-viewer or --serve).")] = False,
    listen: Listen = None,
    connect: Connect = None,
    mode: Mode = None,
    config: ConfigFile = None,
    multicast_scouting: Multicast = False,
    connect_viewer: Annotated[str | None, typer.Option("--connect-viewer", help="With --live: stream to the "
                                                          "viewer at this URL (rerun+http://HOST:9876/proxy).")] = None,
    serve: Annotated[bool, typer.Option("--serve", help="With --live: serve the stream over gRPC for viewers "
                                           "to connect to.")] = False,
    serve_host: Annotated[str, typer.Option("--serve-host", help="Address --serve listens on.")] = "127.0.0.1",
    serve_port: Annotated[int, typer.Option("--serve-port", help="Port --serve listens on.")] = 9876,
    duration: Annotated[float | None, typer.Option("--duration", help="With --live: stop after this many "
                                                      "seconds.")] = None,
) -> None:
    """Turn recordings and results into one rerun recording on the simulated-time timeline, or watch the bus."""
    from eventlog.view import command

    if not live:
        if listen or connect or mode or config or connect_viewer or serve or duration is not None:
            raise EventlogError("--listen, --connect, --mode, --config, --connect-viewer, --serve and --duration "
                                "go with --live")
        if not files:
            raise EventlogError("give the files to view, or --live to watch the bus")
        from eventlog.files.output import refuse_repeats

        refuse_repeats(files, "viewing it twice would draw every event twice")
        command.view(files, output, topics, spawn=spawn, force=force)
        return
    if files:
        raise EventlogError("--live watches the bus: give no files")
    if spawn:
        raise EventlogError("--live spawns a viewer unless -o, --connect-viewer or --serve; drop --spawn")
    port_number("--serve-port", serve_port)
    stop = stop_after(duration)
    session = watching_session(listen, connect, mode, config, multicast_scouting)
    try:
        command.view_live(session, stop, topics, output=output, connect_viewer=connect_viewer,
                          serve=(serve_host, serve_port) if serve else None, force=force)
    finally:
        session.close()


@app.command()
def bridge(
    listen: Listen = None,
    connect: Connect = None,
    mode: Mode = None,
    config: ConfigFile = None,
    multicast_scouting: Multicast = False,
    host: Annotated[str, typer.Option("--host", help="Address the WebSocket server listens on (loopback unless "
                                         "told).")] = "127.0.0.1",
    port: Annotated[int, typer.Option("--port", help="WebSocket port Foxglove connects to.")] = 8765,
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Only these topics (names or shell "
                                                        "patterns, repeatable).")] = None,
    duration: Annotated[float | None, typer.Option("--duration", help="Stop after this many seconds.")] = None,
) -> None:
    """Republish the live topics to Foxglove: a WebSocket server at ws://HOST:PORT with every topic's schema."""
    from eventlog.bus.endpoints import url_host
    from eventlog.view.bridge import Bridge

    port_number("--port", port)
    stop = stop_after(duration)
    session = watching_session(listen, connect, mode, config, multicast_scouting)
    try:
        server = Bridge(session, host, port, topics or None)
        stats = server.serve(stop, lambda: err.print(f"Foxglove bridge on ws://{url_host(host)}:{server.port} "
                                                    "(Ctrl-C to stop)"))
    finally:
        session.close()
    out.print(f"republished {sum(stats.messages.values())} messages on {len(stats.messages)} topics")


def watching_session(listen: list[str] | None, connect: list[str] | None, mode: str | None, config: Path | None,
                     multicast_scouting: bool) -> zenoh.Session:
    """The session of a verb that watches the bus (``view --live``, ``bridge``): connecting to the recorder's
    endpoint unless told, a one-line error when nothing answers there."""
    return session_args(listen, connect, mode, config, multicast_scouting).open(
        listens=False, connect_timeout_s=CONNECT_TIMEOUT_S)


def print_diff(report: dict) -> None:
    """The readable diff table, then the first difference and the field statistics of each changed topic."""
    from eventlog.runtime.diff_report import first_difference, outcome

    table = Table()
    for column in ("topic", "A", "B", "result", "first difference"):
        table.add_column(column, justify="right" if column in ("A", "B") else "left")
    for t in report["topics"]:
        result = outcome(t)
        table.add_row(t["topic"], str(t["count_a"]), str(t["count_b"]),
                      result if t["same"] else f"[red]{result}[/]", first_difference(t))
    out.print(table)
    for t in report["topics"]:
        if not t["same"] and t["fields"]:
            out.print(f"[bold]{t['topic']}[/] largest differences: " + ", ".join(
                f"{k} abs {v['max_abs']:.3g} rel {v['max_rel']:.3g}" for k, v in sorted(
                    t["fields"].items(), key=lambda kv: (-kv[1]["max_rel"], -kv[1]["max_abs"]))[:8]))
    out.print("same" if report["same"] else "[red]different[/]")
