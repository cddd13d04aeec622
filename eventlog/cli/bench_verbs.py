"""``eventlog bench ...``: each benchmark prints one JSON document with the machine and versions."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from eventlog.cli.options import CommandGroup, app, at_least, within

Runs = Annotated[int, typer.Option(help="Runs of each measurement; the fastest counts.")]
MAX_RUNS = 100
"""The most runs of one measurement (each repeats all of it)."""

SOAK_MAX_MINUTES = 24 * 60.0
"""The longest soak: a day."""


def counted_runs(runs: int) -> int:
    """``--runs``, checked to be 1 .. MAX_RUNS."""
    return int(within("--runs", runs, 1, MAX_RUNS, limit="each run repeats the whole measurement"))
Baseline = Annotated[Path | None, typer.Option(help="A previous report of this bench (JSON): its figures are printed "
                                                    "beside today's with the ratio.")]

bench_app = typer.Typer(cls=CommandGroup, help="Benchmarks; each prints JSON with the machine and versions.")
app.add_typer(bench_app, name="bench")


@bench_app.command("record")
def bench_record(
    small: Annotated[int, typer.Option(help="Small events (laser samples, ~100 B of JSON).")] = 100_000,
    frames: Annotated[int, typer.Option(help="640x480 16-bit depth frames.")] = 150,
    runs: Runs = 3,
    seed: Annotated[int, typer.Option(help="Seed of the synthetic payloads.")] = 0,
    baseline: Baseline = None,
) -> None:
    """Recording throughput over zenoh loopback beside writing the same payloads with mcap.Writer, and with
    splitting and snapshot mode as ratios to plain recording."""
    from eventlog.bench import print_report
    from eventlog.bench.baseline import read_baseline
    from eventlog.bench.record import run

    before = read_baseline(baseline, "record")
    within("--small", small, 1, 10_000_000, limit="a resource limit: the events are held in memory")
    within("--frames", frames, 1, 10_000, limit="a resource limit: the frames are held in memory")
    print_report("record", run(small, frames, seed, counted_runs(runs)), before)


@bench_app.command("replay")
def bench_replay(runs: Runs = 3, baseline: Baseline = None) -> None:
    """Replay speed of a teach and a laser recording through all consumers, and typed vs bare reading."""
    from eventlog.bench import print_report
    from eventlog.bench.baseline import read_baseline
    from eventlog.bench.replay import run

    before = read_baseline(baseline, "replay")
    print_report("replay", run(counted_runs(runs)), before)


@bench_app.command("view")
def bench_view(runs: Runs = 3, baseline: Baseline = None) -> None:
    """Seconds to convert a teach recording into a rerun .rrd, beside its replay time."""
    from eventlog.bench import print_report
    from eventlog.bench.baseline import read_baseline
    from eventlog.bench.view import run

    before = read_baseline(baseline, "view")
    print_report("view", run(counted_runs(runs)), before)


@bench_app.command("produce")
def bench_produce(trials: Annotated[int, typer.Option(help="Teach trials recorded over zenoh.")] = 50,
                  baseline: Baseline = None) -> None:
    """Simulated seconds per wall second of each scenario, the 50-trial teach recording, depth costs."""
    from eventlog.bench import print_report
    from eventlog.bench.baseline import read_baseline
    from eventlog.bench.produce import run

    before = read_baseline(baseline, "produce")
    at_least("--trials", trials, 1)
    print_report("produce", run(trials), before)


@bench_app.command("finddd")
def bench_finddd(runs: Runs = 5, baseline: Baseline = None) -> None:
    """FINDDD descriptors: ms per dense 640x480 frame and per collar box."""
    from eventlog.bench import print_report
    from eventlog.bench.baseline import read_baseline
    from eventlog.bench.finddd import run

    before = read_baseline(baseline, "finddd")
    print_report("finddd", run(counted_runs(runs)), before)


@bench_app.command("sweep")
def bench_sweep(
    tasks_per_worker: Annotated[int, typer.Option(help="Replay tasks per core in each measurement.")] = 2,
    baseline: Baseline = None,
) -> None:
    """Batch replay on a Dask LocalCluster and on the process pool: tasks/s, speed-up 1 -> N workers, overhead."""
    from eventlog.bench import print_report
    from eventlog.bench.baseline import read_baseline
    from eventlog.bench.sweep import run

    before = read_baseline(baseline, "sweep")
    within("--tasks-per-worker", tasks_per_worker, 1, 1000, limit="a resource limit")
    print_report("sweep", run(tasks_per_worker), before)


@bench_app.command("soak")
def bench_soak(
    minutes: Annotated[float, typer.Option(help="Minutes to record (the goal run is 10).")] = 10.0,
    seed: Annotated[int, typer.Option(help="Seed of the synthetic sensor events.")] = 0,
    baseline: Baseline = None,
) -> None:
    """The sensor set at real rates into a recorder process: drops, memory over time, write latency."""
    from eventlog.bench import print_report
    from eventlog.bench.baseline import read_baseline
    from eventlog.bench.soak import run

    within("--minutes", minutes, 0.0, SOAK_MAX_MINUTES, low_open=True, limit="a day")
    before = read_baseline(baseline, "soak")
    print_report("soak", run(minutes, seed), before)


@bench_app.command("all")
def bench_all(
    soak_minutes: Annotated[float, typer.Option(help="Minutes of the soak in this run.")] = 0.5,
    baseline: Baseline = None,
) -> None:
    """Every registered bench, each in a process of its own with its defaults (a short soak), in one JSON."""
    from eventlog.bench import print_report
    from eventlog.bench.baseline import read_baseline
    from eventlog.bench.suite import run_all

    within("--soak-minutes", soak_minutes, 0.0, SOAK_MAX_MINUTES, low_open=True, limit="a day")
    before = read_baseline(baseline, "all")
    names = [c.name or getattr(c.callback, "__name__", "") for c in bench_app.registered_commands if c.name != "all"]
    report = run_all(names, {"soak": ["--minutes", str(soak_minutes)]})
    print_report("all", report, before)
    if report["failed"]:
        raise typer.Exit(1)
