"""Verbs on the bus and on one log: record, play, info, recover."""

from __future__ import annotations

import glob
import json
import signal
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from eventlog.cli.console import err, human_bytes, out
from eventlog.cli.options import (
    CONNECT_TIMEOUT_S,
    MAX_DURATION_S,
    ConfigFile,
    Connect,
    Listen,
    Mode,
    Multicast,
    app,
    at_least,
    finite,
    session_args,
    stop_after,
    stop_on_signals,
    within,
)
from eventlog.errors import EventlogError
from eventlog.files.storage import local_file
from eventlog.files.writer import CHUNK_BYTES

MIN_RATE, MAX_RATE = 1e-3, 1e6
"""The range of ``play --rate`` besides 0 (as fast as possible)."""
MIN_CLOCK_HZ, MAX_CLOCK_HZ = 1e-3, 1e4
"""The range of ``play --clock`` besides 0 (no clock)."""

if TYPE_CHECKING:
    from eventlog.bus.recorder import Recorder
    from eventlog.bus.session import ZenohArgs
    from eventlog.runtime.scenarios import ScenarioArgs


@app.command()
def record(
    keyexprs: Annotated[list[str] | None, typer.Argument(help="Key expressions to record.")] = None,
    output: Annotated[Path, typer.Option("-o", "--output", help="MCAP file to write.")] = Path("session.mcap"),
    listen: Listen = None,
    connect: Connect = None,
    mode: Mode = None,
    config: ConfigFile = None,
    multicast_scouting: Multicast = False,
    duration: Annotated[float | None, typer.Option(help="Stop after this many seconds.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")] = False,
    scenario: Annotated[str | None, typer.Option(help="Run simulated producers: teach or laser.")] = None,
    trials: Annotated[int | None, typer.Option(help="Teach: trials (default 10).")] = None,
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 0,
    buttons: Annotated[int | None, typer.Option(help="Teach: shirt buttons closed, 1 or 2 (default 2).")] = None,
    users: Annotated[int | None, typer.Option(help="Laser: simulated users after the ideal one (default 0).")] = None,
    objects: Annotated[str | None, typer.Option(help="Laser: the objects to drag, as letters of A-L (default all "
                                                "twelve); each is placed by its place in this list.")] = None,
    full_rate: Annotated[bool, typer.Option("--full-rate", help="Teach: the Kinect at 30 Hz for the whole trial, "
                                            "as a real session records it.")] = False,
    realtime: Annotated[bool, typer.Option("--realtime", help="Scenario at sensor rates, not flat out.")] = False,
    start_time: Annotated[str | None, typer.Option(
        help="Scenario: UTC time of simulated time 0, ISO 8601 or nanoseconds (default now).")] = None,
    regex: Annotated[str | None, typer.Option("--regex", help="Only topics this regular expression finds.")] = None,
    exclude: Annotated[str | None, typer.Option("--exclude", help="No topic this regular expression finds.")] = None,
    compression: Annotated[str, typer.Option(help="Chunk compression: zstd, lz4 or none.")] = "zstd",
    chunk_bytes: Annotated[int, typer.Option(help="Close a chunk at this many bytes.")] = CHUNK_BYTES,
    max_bytes: Annotated[int | None, typer.Option(help="Split into numbered files of at most this size.")] = None,
    max_duration: Annotated[float | None, typer.Option(help="Split into numbered files of this many "
                                                             "seconds.")] = None,
    snapshot: Annotated[float | None, typer.Option(help="Keep the last SECONDS in memory; write them to a numbered "
                                                        "file on Ctrl-\\ (SIGQUIT) or a query on "
                                                        "_eventlog/recorder/snapshot.")] = None,
    start_paused: Annotated[bool, typer.Option("--start-paused", help="Record nothing until a query on "
                                               "_eventlog/recorder/resume.")] = False,
) -> None:
    """Record zenoh traffic (default ``eventlog/**``) into an MCAP file until Ctrl-C or --duration.

    With --scenario, simulated producers publish the experiment over zenoh into the recorder. Queries on
    _eventlog/recorder/{pause,resume,snapshot,status} control a running recorder.
    """
    from eventlog.bus.keys import check_keyexpr
    from eventlog.bus.record_files import FilePlan
    from eventlog.bus.recorder import Recorder
    from eventlog.bus.session import KEY_ROOT
    from eventlog.cli.record_status import status_line, topic_filter
    from eventlog.files.output import check_output

    plan = FilePlan(compression, chunk_bytes, max_bytes, max_duration, snapshot).check()
    wanted = topic_filter(regex, exclude)
    check_output(output, force=force)
    for path in ([plan.path(output, 0)] if plan.numbered else []):
        check_output(path, force=force)
    earlier = sorted(output.parent.glob(f"{glob.escape(output.stem)}_[0-9]*{output.suffix}")) if plan.numbered else []
    if earlier and not force:
        raise EventlogError(f"{earlier[0]}: already exists, a file an earlier split recording made (use --force to "
                            "overwrite, or another output)")
    zenoh_args = session_args(listen, connect, mode, config, multicast_scouting)
    keys_given = bool(keyexprs)
    keyexprs = [check_keyexpr(k) for k in keyexprs or [KEY_ROOT]]
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # past RLIMIT_FSIZE a write fails (EFBIG) instead of killing us
    if scenario is not None:
        from eventlog.runtime.scenarios import ScenarioArgs, parse_start_time

        given = {"trials": trials, "buttons": buttons, "users": users, "objects": objects,
                 "full_rate": full_rate or None}
        start_ns = None if start_time is None else parse_start_time(start_time)
        if wanted or plan != FilePlan() or start_paused or keys_given or duration is not None:
            raise EventlogError("--scenario records every topic of its trials into one file: it does not take key "
                                "expressions, --duration, --regex, --exclude, --compression, --chunk-bytes, "
                                "--max-bytes, --max-duration, --snapshot or --start-paused")
        record_scenario(ScenarioArgs.from_options(scenario, seed, given, start_ns), output, realtime, zenoh_args)
        return
    scenario_only = {"--start-time": start_time is not None, "--seed": seed != 0, "--realtime": realtime,
                     "--full-rate": full_rate, "--trials": trials is not None, "--buttons": buttons is not None,
                     "--users": users is not None, "--objects": objects is not None}
    misplaced = [name for name, set_ in scenario_only.items() if set_]
    if misplaced:
        raise EventlogError(f"{', '.join(misplaced)} needs --scenario (a recording of the bus keeps its publishers' "
                            "stamps and rates)")
    stop = stop_after(duration)
    session = zenoh_args.open(listens=True, connect_timeout_s=CONNECT_TIMEOUT_S)
    recorder = Recorder(session, output, keyexprs, on_stop=stop.set, wanted=wanted, plan=plan,
                        start_paused=start_paused, overwrite=force)
    if plan.snapshot_s is not None:
        signal.signal(signal.SIGQUIT, lambda *_: threading.Thread(target=_snapshot, args=(recorder,)).start())
    where = f"the last {plan.snapshot_s:g} s in memory, written to {plan.path(output, 0)}... on Ctrl-\\" \
        if plan.snapshot_s is not None else str(plan.path(output, 0)) + (" ..." if plan.numbered else "")
    err.print(f"recording {', '.join(keyexprs)} into {where} (Ctrl-C to stop)", soft_wrap=True)
    try:
        with status_line(recorder, err):
            while not stop.wait(0.25):  # a timed wait runs the signal handler whichever thread took the signal
                pass
        recorder.stop()
    finally:
        session.close()
        print_recording(output, recorder.totals(), recorder.stopped(), recorder.refused)
        if plan.numbered:
            out.print(f"files: {', '.join(str(f) for f in recorder.files) or 'none'}")


def _snapshot(recorder: Recorder) -> None:
    result = recorder.snapshot()
    err.print(f"snapshot: {result['error']}" if "error" in result else
              f"snapshot: {result['messages']} messages into {result['file']}")


def record_scenario(options: ScenarioArgs, output: Path, realtime: bool, zenoh_args: ZenohArgs) -> None:
    """Run a scenario's producers, planners and simulated robots into a recorder and print what was recorded;
    the producers' session listens and connects where told, so other subscribers see the experiment too."""
    from eventlog.runtime.scenarios import record_scenario as record_loop

    options.check()
    where = f", published on {', '.join(zenoh_args.listen + zenoh_args.connect)}" if \
        zenoh_args.listen or zenoh_args.connect else ""
    err.print(f"recording scenario {options.scenario} (seed {options.seed}, starting "
              f"{options.metadata()['start_time']}) into {output}{where}", soft_wrap=True)  # one line, for scripts
    report = record_loop(options, output, realtime=realtime, zenoh_args=zenoh_args, stop=stop_on_signals())
    print_recording(output, report.recorded)
    err.print(f"{report.simulated_s:.1f} simulated s in {report.wall_s:.1f} s wall")
    if report.producer_error:
        raise EventlogError(f"a producer failed ({report.producer_error}); the file holds everything before it; "
                            f"topics stopped: {', '.join(report.stopped_topics)}")


def print_recording(output: Path, stats: dict, stopped: dict[str, float] | None = None,
                    refused: dict[str, int] | None = None) -> None:
    """The per-topic table a recording ends with: messages, bytes, every kind of loss (the topics past the
    first ``TABLE_TOPICS`` by messages summed in one row), samples refused past the limits, topics that stopped."""
    from eventlog.cli.record_status import few, largest_topics

    table = Table(title=f"{output}")
    for column in ("topic", "schema", "messages", "bytes", "dropped", "gaps", "restarts", "invalid", "oversized"):
        table.add_column(column, justify="left" if column in ("topic", "schema") else "right")
    shown, rest, more = largest_topics(stats)
    rows = [*shown.items(), *([(f"and {more} more topics", rest)] if rest else [])]
    for topic, s in rows:
        table.add_row(topic, s.schema, str(s.messages), human_bytes(s.bytes), str(s.dropped), str(s.gaps),
                      str(s.restarts), str(s.invalid), str(s.oversized))
    out.print(table)
    if refused and any(refused.values()):
        out.print(f"refused past the recording's limits (MCAP channel ids are 16-bit): {refused['channels']} "
                  f"samples on new topics, {refused['schemas']} samples or schema announcements on new schemas")
    if stopped:
        out.print("stopped before the end: " + few([f"{t} (silent {s:.1f} s)" for t, s in stopped.items()]))


@app.command()
def play(
    file: Annotated[Path, typer.Argument(help="MCAP file to publish.", parser=local_file)],
    rate: Annotated[float, typer.Option(help="Speed factor; 0 = as fast as possible.")] = 1.0,
    topics: Annotated[list[str] | None, typer.Option("--topics", help="Only these topics.")] = None,
    loop: Annotated[bool, typer.Option("--loop", help="Start again at the end.")] = False,
    start: Annotated[float, typer.Option(help="Skip this many seconds from the start.")] = 0.0,
    playback_duration: Annotated[float | None, typer.Option(help="Play only this many log seconds.")] = None,
    delay: Annotated[float, typer.Option(help="Wait this many seconds before playing.")] = 0.0,
    clock: Annotated[float, typer.Option(help="Publish the log time on _eventlog/player/clock this many times "
                                                "a second (0: no clock).")] = 0.0,
    remap: Annotated[list[str] | None, typer.Option("--remap", help="FROM:TO topic rename (repeatable).")] = None,
    start_paused: Annotated[bool, typer.Option("--start-paused", help="Wait for resume (a query on "
                                               "_eventlog/player/resume, or space) before playing.")] = False,
    listen: Listen = None,
    connect: Connect = None,
    mode: Mode = None,
    config: ConfigFile = None,
    multicast_scouting: Multicast = False,
) -> None:
    """Publish a log back onto zenoh with its recorded timing (like ``ros2 bag play``).

    While playing, zenoh queries on _eventlog/player/{pause,resume,step,seek,rate,status} control it
    (seek and rate take the number as payload); on a terminal: space pauses, s steps, + and - change the rate.
    """
    from eventlog.bus.player import Player, PlayOptions, check_remap
    from eventlog.cli.play_keys import keyboard_controls
    from eventlog.files.reader import LogReader

    at_least("--rate", finite("--rate", rate), 0)
    if rate != 0:  # 0: as fast as possible
        within("--rate", rate, MIN_RATE, MAX_RATE, limit="a speed factor between 1/1000 and a million")
    at_least("--start", finite("--start", start), 0)
    within("--delay", delay, 0.0, MAX_DURATION_S, unit=" s")
    if clock != 0:  # 0: no clock
        within("--clock", clock, MIN_CLOCK_HZ, MAX_CLOCK_HZ, unit=" Hz", limit="a clock rate a timer can keep")
    if playback_duration is not None:
        within("--playback-duration", playback_duration, 0.0, MAX_DURATION_S, unit=" s")
    options = PlayOptions(rate=rate, topics=topics, start_s=start, duration_s=playback_duration, delay_s=delay,
                          loop=loop, remap=parse_remap(remap or []), start_paused=start_paused, clock_hz=clock)
    zenoh_args = session_args(listen, connect, mode, config, multicast_scouting)
    stop = stop_on_signals()
    with LogReader(file) as reader:  # a bad file or remap is refused before the bus is tried
        logged = sorted({c.topic for c in reader.contents.channels.values()})
        check_remap(options.remap or {}, logged)
        span_s = (reader.contents.statistics.message_end_time - reader.contents.statistics.message_start_time) / 1e9
    if start > span_s:
        raise EventlogError(f"--start {start:g} s is past the end of {file} ({span_s:g} s long)")
    if topics and not set(topics) & set(logged):
        raise EventlogError(f"{file} has none of the topics {', '.join(topics)} (eventlog info lists its topics)")
    session = zenoh_args.open(listens=False, connect_timeout_s=CONNECT_TIMEOUT_S)
    try:
        player = Player(file, session, options, stop=stop, on_warning=lambda m: err.print(f"warning: {m}"))
        for topic in sorted(set(topics or []) - set(player.topics)):
            err.print(f"warning: {file} has no topic {topic}")
        with keyboard_controls(player, err):
            sent = player.run()
    finally:
        session.close()
    err.print(f"published {sent} messages from {file}")


def parse_remap(values: list[str]) -> dict[str, str]:
    """``FROM:TO`` pairs (split at the last colon), one-line errors for malformed ones."""
    remap: dict[str, str] = {}
    for value in values:
        source, sep, target = value.rpartition(":")
        if not sep or not source or not target:
            raise EventlogError(f"--remap takes FROM:TO, not {value!r}")
        if source in remap:
            raise EventlogError(f"--remap renames {source} twice")
        remap[source] = target
    return remap


@app.command()
def info(
    file: Annotated[str, typer.Argument(help="MCAP file (a path or an fsspec URL).")],
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON.")] = False,
) -> None:
    """Duration, topics with counts and rates, schemas, size, compression, metadata and losses."""
    from eventlog.files.info import describe
    from schemas.conventions.clock import iso_utc

    d = describe(file)
    if as_json:
        out.print_json(json.dumps(d))
        return
    start = f" from {iso_utc(d['start_ns'])}" if d["messages"] else ""
    out.print(f"[bold]{d['path']}[/]  {human_bytes(d['size_bytes'])}  "
              f"{d['messages']} messages over {d['duration_s']:.3f} s{start}  "
              f"chunks: {', '.join(f'{n} {c}' for c, n in d['chunks'].items()) or 'none'}"
              f"{'' if d['indexed'] else '  (no index)'}")
    if d["cut"]:
        out.print(f"[yellow]damaged: {d['cut']}; `eventlog recover` rewrites it[/]")
    table = Table()
    for column in ("topic", "schema", "encoding", "messages", "rate Hz", "losses"):
        table.add_column(column, justify="right" if column in ("messages", "rate Hz") else "left")
    for t in d["topics"]:
        losses = ", ".join([*(f"{k} {v}" for k, v in t["losses"].items()),
                            *(["tail unknown"] if t.get("tail_known") is False and t["messages"] else [])])
        schema = (t["schema"] or "(none)") + (f" (plugin {t['plugin']})" if t["plugin"] else "")
        table.add_row(t["topic"], schema, f"{t['message_encoding']}/{t['schema_encoding'] or '-'}",
                      str(t["messages"]), "" if t["rate_hz"] is None else f"{t['rate_hz']:.1f}", losses)
    for kind, count in d["refused"].items():
        if count:
            table.add_row(f"({'topics' if kind == 'channels' else 'schemas'} over the limit)", "",
                          "", "0", "", f"refused {count}")
    out.print(table)
    for name, values in d["metadata"].items():
        out.print(f"[bold]{name}[/]: " + ", ".join(f"{k}={v}" for k, v in values.items()))
    for a in d["attachments"]:
        out.print(f"attachment {a['name']} ({a['media_type']}, {human_bytes(a['bytes'])})")


@app.command()
def recover(
    file: Annotated[Path, typer.Argument(help="Cut or damaged MCAP file.", parser=local_file)],
    output: Annotated[Path, typer.Option("-o", "--output", help="MCAP file to write.", parser=local_file)],
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")] = False,
) -> None:
    """Rewrite a cut or damaged file keeping every message of every whole chunk (damaged ones are skipped)."""
    from eventlog.files.recover import recover as recover_log

    r = recover_log(file, output, force=force)
    out.print(r.summary(output))
