"""The ``eventlog`` command line: one verb per job, one-line errors, exit 2 on bad input."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer
from rich.table import Table

from .bus import DEFAULT_LISTEN, KEY_ROOT, open_session
from .console import err, human_bytes, out
from .errors import EventlogError

if TYPE_CHECKING:
    from .scenarios import ScenarioArgs

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Record, replay, diff and view robot grasping experiments.")

Listen = Annotated[list[str], typer.Option("--listen", help="zenoh endpoint to listen on (repeatable).")]
Connect = Annotated[list[str], typer.Option("--connect", help="zenoh endpoint to connect to (repeatable).")]


def stop_on_signals() -> threading.Event:
    """An event set by Ctrl-C or SIGTERM, so long-running verbs finish their files cleanly."""
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    return stop


@app.command()
def record(
    keyexprs: Annotated[Optional[list[str]], typer.Argument(help="Key expressions to record.")] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="MCAP file to write.")] = Path("session.mcap"),
    listen: Listen = [],
    connect: Connect = [],
    duration: Annotated[Optional[float], typer.Option(help="Stop after this many seconds.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")] = False,
    scenario: Annotated[Optional[str], typer.Option(help="Run simulated producers: teach or laser.")] = None,
    trials: Annotated[int, typer.Option(help="Scenario trials.")] = 10,
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 0,
    buttons: Annotated[int, typer.Option(help="Teach: shirt buttons closed, 1 or 2.")] = 2,
    users: Annotated[int, typer.Option(help="Laser: simulated users after the ideal one.")] = 0,
    realtime: Annotated[bool, typer.Option("--realtime", help="Scenario at sensor rates, not flat out.")] = False,
) -> None:
    """Record zenoh traffic (default ``eventlog/**``) into an MCAP file until Ctrl-C or --duration.

    With --scenario, simulated producers publish the experiment over zenoh into the recorder.
    """
    from .output import check_output
    from .recorder import Recorder

    check_output(output, force=force)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # past RLIMIT_FSIZE a write fails (EFBIG) instead of killing us
    if scenario is not None:
        from .scenarios import ScenarioArgs

        record_scenario(ScenarioArgs(scenario, seed, trials, buttons, users), output, realtime)
        return
    stop = stop_on_signals()
    session = open_session(listen or ([] if connect else [DEFAULT_LISTEN]), connect)
    recorder = Recorder(session, output, keyexprs or [KEY_ROOT], on_stop=stop.set)
    err.print(f"recording {', '.join(keyexprs or [KEY_ROOT])} into {output} (Ctrl-C to stop)")
    stop.wait(duration)
    try:
        recorder.stop()
    finally:
        session.close()
        print_recording(output, recorder.stats, recorder.stopped())


def record_scenario(options: ScenarioArgs, output: Path, realtime: bool) -> None:
    """Run a scenario's producers into a recorder and print what was recorded."""
    from .scenario import record_session
    from .scenarios import scenario_events

    options.check()
    err.print(f"recording scenario {options.scenario} (seed {options.seed}) into {output}")
    report = record_session(scenario_events(options), output, scenario=options.scenario, seed=options.seed,
                            extra=options.metadata(), realtime=realtime)
    print_recording(output, report.recorded)
    err.print(f"{report.simulated_s:.1f} simulated s in {report.wall_s:.1f} s wall")
    if report.producer_error:
        raise EventlogError(f"a producer failed ({report.producer_error}); the file holds everything before it; "
                            f"topics stopped: {', '.join(report.stopped_topics)}")


def print_recording(output: Path, stats: dict, stopped: dict[str, float] | None = None) -> None:
    """The per-topic table a recording ends with: messages, bytes, every kind of loss, topics that stopped."""
    table = Table(title=f"{output}")
    for column in ("topic", "schema", "messages", "bytes", "dropped", "gaps", "restarts", "invalid", "oversized"):
        table.add_column(column, justify="left" if column in ("topic", "schema") else "right")
    for topic, s in sorted(stats.items()):
        table.add_row(topic, s.schema, str(s.messages), human_bytes(s.bytes), str(s.dropped), str(s.gaps),
                      str(s.restarts), str(s.invalid), str(s.oversized))
    out.print(table)
    if stopped:
        out.print("stopped before the end: " + ", ".join(f"{t} (silent {s:.1f} s)" for t, s in stopped.items()))


@app.command()
def play(
    file: Annotated[Path, typer.Argument(help="MCAP file to publish.")],
    rate: Annotated[float, typer.Option(help="Speed factor; 0 = as fast as possible.")] = 1.0,
    topics: Annotated[Optional[list[str]], typer.Option("--topics", help="Only these topics.")] = None,
    loop: Annotated[bool, typer.Option("--loop", help="Start again at the end.")] = False,
    start: Annotated[float, typer.Option(help="Skip this many seconds from the start.")] = 0.0,
    listen: Listen = [],
    connect: Connect = [],
) -> None:
    """Publish a log back onto zenoh with its recorded timing (like ``ros2 bag play``)."""
    from .log_reader import LogReader
    from .player import play as play_log

    if rate < 0:
        raise EventlogError("--rate must be >= 0")
    LogReader(file).close()
    stop = stop_on_signals()
    session = open_session(listen or ([] if connect else [DEFAULT_LISTEN]), connect)
    try:
        sent = play_log(file, session, rate=rate, topics=topics, start_s=start, loop=loop, stop=stop)
    finally:
        session.close()
    err.print(f"published {sent} messages from {file}")


@app.command()
def info(
    file: Annotated[Path, typer.Argument(help="MCAP file.")],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Duration, topics with counts and rates, schemas, size, compression, metadata and losses."""
    from .info import describe

    d = describe(file)
    if as_json:
        out.print_json(json.dumps(d))
        return
    out.print(f"[bold]{d['path']}[/]  {human_bytes(d['size_bytes'])}  "
              f"{d['messages']} messages over {d['duration_s']:.3f} s  "
              f"chunks: {', '.join(f'{n} {c}' for c, n in d['chunks'].items()) or 'none'}"
              f"{'' if d['indexed'] else '  (no index)'}")
    if d["cut"]:
        out.print(f"[yellow]damaged: {d['cut']}; `eventlog recover` rewrites it[/]")
    table = Table()
    for column in ("topic", "schema", "encoding", "messages", "rate Hz", "losses"):
        table.add_column(column, justify="right" if column in ("messages", "rate Hz") else "left")
    for t in d["topics"]:
        losses = ", ".join(f"{k} {v}" for k, v in t["losses"].items())
        table.add_row(t["topic"], t["schema"] or "(none)", f"{t['message_encoding']}/{t['schema_encoding'] or '-'}",
                      str(t["messages"]), "" if t["rate_hz"] is None else f"{t['rate_hz']:.1f}", losses)
    out.print(table)
    for name, values in d["metadata"].items():
        out.print(f"[bold]{name}[/]: " + ", ".join(f"{k}={v}" for k, v in values.items()))
    for a in d["attachments"]:
        out.print(f"attachment {a['name']} ({a['media_type']}, {human_bytes(a['bytes'])})")


@app.command()
def recover(
    file: Annotated[Path, typer.Argument(help="Cut or damaged MCAP file.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="MCAP file to write.")],
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")] = False,
) -> None:
    """Rewrite a cut file (writer killed) keeping every complete message."""
    from .recover import recover as recover_log

    r = recover_log(file, output, force=force)
    out.print(f"recovered {r.messages} messages on {r.topics} topics, {r.metadata} metadata, "
              f"{r.attachments} attachments into {output}" + (f" ({r.cut})" if r.cut else " (input was whole)"))


ConsumersOpt = Annotated[Optional[str], typer.Option("--consumers", help="Comma-separated consumer names "
                                                    "(default: all that the input feeds).")]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="consumer.param=value (repeatable).")]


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
    from .consumer_setup import parse_settings, specs_for
    from .log_reader import LogReader
    from .progress import event_progress
    from .replay import check_inputs_agree, output_paths, replay_many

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
    consumers: ConsumersOpt = None,
    settings: SetOpt = None,
    listen: Listen = [],
    connect: Connect = [],
    duration: Annotated[Optional[float], typer.Option(help="Stop after this many seconds.")] = None,
) -> None:
    """Run consumers live: subscribe to their inputs on zenoh and publish their outputs back."""
    from .consumer_setup import parse_settings, specs_for
    from .live import run_live

    specs = specs_for(consumers.split(",") if consumers else None, parse_settings(settings or []))
    stop = stop_on_signals()
    if duration is not None:
        threading.Timer(duration, stop.set).start()
    session = open_session(listen, connect or ([] if listen else [DEFAULT_LISTEN]))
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
    topics: Annotated[Optional[list[str]], typer.Option("--topics", help="Only these topics.")] = None,
    rtol: Annotated[float, typer.Option(help="Relative tolerance for numbers.")] = 0.0,
    atol: Annotated[float, typer.Option(help="Absolute tolerance for numbers.")] = 0.0,
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Compare two files topic by topic. Exit 0 = same within tolerance, 1 = different, 2 = error."""
    from .diff import Tolerance, diff_logs, to_json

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
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="The .rrd to write (default: beside "
                                                   "the first file).")] = None,
    spawn: Annotated[bool, typer.Option("--spawn", help="Open the rerun viewer on the written file.")] = False,
    topics: Annotated[Optional[list[str]], typer.Option("--topics", help="Only these topics (names or shell "
                                                        "patterns, repeatable).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")] = False,
) -> None:
    """Turn recordings and results into one rerun recording on the simulated-time timeline."""
    from .view.command import view as view_files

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
                f"{k} abs {v['max_abs']:.3g} rel {v['max_rel']:.3g}" for k, v in list(t["fields"].items())[:8]))
    out.print("same" if report["same"] else "[red]different[/]")


golden_app = typer.Typer(no_args_is_help=True, help="Golden recordings in recordings/: the CI gate.")
app.add_typer(golden_app, name="golden")

from .train import train_app  # noqa: E402  (train finddd: the teach lapel model)

app.add_typer(train_app, name="train")

bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks; each prints JSON with the machine and versions.")
app.add_typer(bench_app, name="bench")


@bench_app.command("record")
def bench_record(
    small: Annotated[int, typer.Option(help="Small events (laser samples, ~100 B of JSON).")] = 100_000,
    frames: Annotated[int, typer.Option(help="640x480 16-bit depth frames.")] = 150,
    repeat: Annotated[int, typer.Option(help="Runs of each side; the fastest counts.")] = 3,
    seed: Annotated[int, typer.Option(help="Seed of the synthetic payloads.")] = 0,
) -> None:
    """Recording throughput over zenoh loopback beside writing the same payloads with mcap.Writer."""
    from .bench import print_report
    from .bench.record import run

    if min(small, frames, repeat) < 1:
        raise EventlogError("--small, --frames and --repeat must be >= 1")
    print_report("record", run(small, frames, seed, repeat))

@bench_app.command("replay")
def bench_replay(runs: Annotated[int, typer.Option(help="Runs of each measurement; the fastest counts.")] = 3) -> None:
    """Replay speed of a teach and a laser recording through all consumers, and typed vs bare reading."""
    from .bench import print_report
    from .bench.replay import run

    if runs < 1:
        raise EventlogError("--runs must be >= 1")
    print_report("replay", run(runs))


@bench_app.command("view")
def bench_view(runs: Annotated[int, typer.Option(help="Runs of each measurement; the fastest counts.")] = 3) -> None:
    """Seconds to convert a teach recording into a rerun .rrd, beside its replay time."""
    from .bench import print_report
    from .bench.view import run

    if runs < 1:
        raise EventlogError("--runs must be >= 1")
    print_report("view", run(runs))


@bench_app.command("produce")
def bench_produce(trials: Annotated[int, typer.Option(help="Teach trials recorded over zenoh.")] = 50) -> None:
    """Simulated seconds per wall second of each scenario, the 50-trial teach recording, depth costs."""
    from .bench import print_report
    from .bench.produce import run

    if trials < 1:
        raise EventlogError("--trials must be >= 1")
    print_report("produce", run(trials))


@bench_app.command("finddd")
def bench_finddd(runs: Annotated[int, typer.Option(help="Runs of each measurement; the fastest counts.")] = 5) -> None:
    """FINDDD descriptors: ms per dense 640x480 frame and per collar box."""
    from .bench import print_report
    from .bench.finddd import run

    if runs < 1:
        raise EventlogError("--runs must be >= 1")
    print_report("finddd", run(runs))


@bench_app.command("soak")
def bench_soak(
    minutes: Annotated[float, typer.Option(help="Minutes to record (the goal run is 10).")] = 10.0,
    seed: Annotated[int, typer.Option(help="Seed of the synthetic sensor events.")] = 0,
) -> None:
    """The sensor set at real rates into a recorder process: drops, memory over time, write latency."""
    from .bench import print_report
    from .bench.soak import run

    print_report("soak", run(minutes, seed))


@bench_app.command("all")
def bench_all(
    soak_minutes: Annotated[float, typer.Option(help="Minutes of the soak in this run.")] = 0.5,
) -> None:
    """Every registered bench, each in a process of its own with its defaults (a short soak), in one JSON."""
    from .bench import print_report
    from .bench.suite import run_all

    names = [c.name or c.callback.__name__ for c in bench_app.registered_commands if c.name != "all"]
    report = run_all(names, {"soak": ["--minutes", str(soak_minutes)]})
    print_report("all", report)
    if report["failed"]:
        raise typer.Exit(1)


GoldenNames = Annotated[Optional[list[str]], typer.Argument(help="Golden names (default: all).")]


@golden_app.command("check")
def golden_check(names: GoldenNames = None, settings: SetOpt = None) -> None:
    """Replay every golden recording and diff it against its expected results (exit 1 on a change)."""
    from .consumer_setup import parse_settings
    from .diff import to_json
    from .goldens import check, load

    changed = []
    for golden in load(names or []):
        identical, diffs = check(golden, parse_settings(settings or []))
        report = to_json(diffs)
        out.print(f"[bold]{golden.name}[/]: " + ("identical" if identical else
                                                 "same within tolerance" if report["same"] else "[red]changed[/]"))
        if not report["same"]:
            print_diff(report)
            changed.append(golden.name)
    if changed:
        out.print(f"[red]{len(changed)} golden(s) changed: {', '.join(changed)}[/] "
                  "(if intended, run `eventlog golden update --results-only`)")
        raise typer.Exit(1)


@golden_app.command("update")
def golden_update(
    names: GoldenNames = None,
    results_only: Annotated[bool, typer.Option("--results-only", help="Keep the recordings, redo results.")] = False,
) -> None:
    """Record the golden sessions again from their seeds and rewrite their expected results."""
    from .goldens import load, update

    for golden in load(names or []):
        update(golden, record=not results_only)
        out.print(f"{golden.name}: {golden.recording} -> {golden.expected}")


experiment_app = typer.Typer(no_args_is_help=True, help="The papers' experiments, end to end.")
app.add_typer(experiment_app, name="experiment")


@experiment_app.command("teach")
def experiment_teach(
    trials: Annotated[int, typer.Option(help="Trials (the paper has 50).")] = 50,
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 0,
    buttons: Annotated[int, typer.Option(help="Shirt buttons closed, 1 or 2.")] = 2,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Output directory.")] = None,
) -> None:
    """Teaching grasps: record, replay, and print baseline vs VAR beside the paper's tables."""
    from .experiment import output_directory
    from .experiment_teach import run as run_teach

    directory = output_directory(output, f"teach-experiment-seed{seed}-b{buttons}")
    run_teach(trials, seed, buttons, directory)
    out.print(f"written to {directory}/: teach.mcap, teach.results.mcap, teach-experiment.json, teach-errors.png")


@experiment_app.command("laser")
def experiment_laser(
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 0,
    users: Annotated[int, typer.Option(help="Simulated users after the ideal one (the paper has 8).")] = 8,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Output directory.")] = None,
) -> None:
    """Laser one-drag: record, replay, and print per-object grasp success beside the paper's."""
    from .experiment import output_directory
    from .experiment_laser import run as run_laser

    directory = output_directory(output, f"laser-experiment-seed{seed}-u{users}")
    run_laser(seed, users, directory)
    out.print(f"written to {directory}/: laser.mcap, laser.results.mcap, laser-experiment.json, laser-experiment.png")


@app.command()
def demo(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output directory.")] = Path("eventlog-demo"),
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 1,
) -> None:
    """A short teach and a short laser experiment end to end: record over zenoh, replay, results, .rrd."""
    from .demo import run as run_demo
    from .experiment import output_directory

    run_demo(output_directory(output, str(output)), seed)


def main() -> None:
    """Entry point: run the app, turning every error into one line on stderr."""
    try:
        app()
    except EventlogError as e:
        fail(str(e), 2)
    except Exception as e:  # the last line of defence: users never see a traceback
        if os.environ.get("EVENTLOG_DEBUG"):
            raise
        fail(f"internal error: {type(e).__name__}: {e} (EVENTLOG_DEBUG=1 shows the traceback)", 1)


def fail(message: str, code: int) -> None:
    """Print ``eventlog: message`` as one line on stderr and exit with ``code``."""
    sys.stderr.write(f"eventlog: {' '.join(message.split())}\n")
    sys.exit(code)
