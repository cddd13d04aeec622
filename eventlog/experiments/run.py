"""Running an experiment end to end: record a scenario over zenoh, replay it, read its results.

Shared by ``eventlog experiment teach``, ``eventlog experiment laser`` and ``eventlog demo``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from eventlog.cli.console import err
from eventlog.errors import EventlogError
from eventlog.files.reader import LogReader
from eventlog.runtime.consumer_specs import specs_for
from eventlog.runtime.recording import SessionReport
from eventlog.runtime.replay import replay_file
from eventlog.runtime.scenarios import ScenarioArgs, record_scenario
from schemas import Event
from schemas.conventions.rng import MAX_SEED


@dataclass(frozen=True)
class ExperimentRun:
    """Where a run's files went, and how the recording went."""

    recording: Path
    results: Path
    report: SessionReport

    def results_of(self, topic: str) -> Iterator[Event]:
        """The derived events on ``topic``, in log order."""
        with LogReader(self.results) as reader:
            for _, event in reader.events([topic]):
                yield event


def output_directory(path: Path | None, default: str, *, force: bool = False) -> Path:
    """The experiment's output directory, created when missing; one holding files needs ``force``."""
    directory = path or Path(default)
    if directory.exists() and not directory.is_dir():
        raise EventlogError(f"{directory}: exists and is not a directory")
    if directory.is_dir() and any(directory.iterdir()) and not force:
        raise EventlogError(f"{directory}: already holds files (use --force to write over them)")
    directory.mkdir(parents=True, exist_ok=True)
    return directory


MAX_SEEDS = 100
"""Most scenario seeds one experiment command runs."""


def check_seeds(seeds: int, seed: int = 0) -> None:
    """A seed count an experiment command runs from ``seed``, or a one-line error (before any seed runs)."""
    if not 1 <= seeds <= MAX_SEEDS:
        raise EventlogError(f"--seeds must be between 1 and {MAX_SEEDS}, not {seeds}")
    if not 0 <= seed <= MAX_SEED - seeds + 1:
        raise EventlogError(f"--seed {seed} with --seeds {seeds}: the seeds run must lie from 0 to 2^63-1")


def seed_directories(seed: int, seeds: int, directory: Path) -> list[tuple[int, Path]]:
    """The scenario seeds ``seed`` .. ``seed + seeds - 1`` and where each run goes: ``directory`` itself
    for one seed, ``directory/seed-S`` (created) for several."""
    check_seeds(seeds, seed)
    if seeds == 1:
        return [(seed, directory)]
    pairs = [(seed + k, directory / f"seed-{seed + k}") for k in range(seeds)]
    for _, d in pairs:
        d.mkdir(exist_ok=True)
    return pairs


def record_and_replay(args: ScenarioArgs, directory: Path, name: str,
                      settings: dict[str, dict[str, object]] | None = None) -> ExperimentRun:
    """Record ``args`` into ``directory/name.mcap`` over zenoh, then replay it into ``name.results.mcap``."""
    args.check()
    recording, results = directory / f"{name}.mcap", directory / f"{name}.results.mcap"
    err.print(f"recording {args.scenario} (seed {args.seed}) over zenoh into {recording}")
    partial = recording.with_name(f".{recording.name}.partial")
    partial.unlink(missing_ok=True)
    report = record_scenario(args, partial)
    partial.replace(recording)
    if report.producer_error:
        raise EventlogError(f"a producer failed ({report.producer_error}); what it made is in {recording}")
    with LogReader(recording) as reader:
        topics = [c.topic for c in reader.contents.channels.values()]
    err.print(f"replaying {recording} through the consumers into {results}")
    replay_file(recording, results, specs_for(None, settings or {}, topics), force=True)
    return ExperimentRun(recording, results, report)
