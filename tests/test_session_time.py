"""A simulated session runs on UTC time: its stamps start at the epoch fixed when it is recorded.

Consumers only use stamp differences or pass stamps through, so a session recorded at another start
derives the same results, every stamp moved by the difference.
"""

from __future__ import annotations

from pathlib import Path

import msgspec
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from eventlog.files.reader import LogReader
from eventlog.runtime.consumer_specs import specs_for
from eventlog.runtime.recording import record_session
from eventlog.runtime.replay import replay_file
from eventlog.runtime.scenarios import ScenarioArgs, parse_start_time, scenario_events
from schemas import DragPoints, Event
from schemas.conventions.clock import iso_utc

START = "2026-12-19T18:30:00.25+01:00"
START_NS = 1_797_701_400_250_000_000
"""``START`` as UTC nanoseconds (17:30:00.25 UTC)."""


def _events(path: Path) -> list[tuple[str, Event]]:
    with LogReader(path) as reader:
        return list(reader.events())


def _moved(event: Event, by: int) -> Event:
    """``event`` with its stamps (header, and those it passes through) moved by ``by`` ns."""
    moved = msgspec.structs.replace(event, header=msgspec.structs.replace(
        event.header, stamp_ns=event.header.stamp_ns + by))
    if isinstance(moved, DragPoints):
        moved = msgspec.structs.replace(moved, start_ns=moved.start_ns + by, end_ns=moved.end_ns + by)
    return moved


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("time") / "teach.mcap"
    args = ScenarioArgs("teach", seed=5, trials=1, frames_per_trial=1, start_ns=START_NS)
    record_session(scenario_events(args), path, scenario="teach", seed=5, extra=args.metadata())
    return path


def test_the_start_time_reads_as_iso_8601_or_nanoseconds() -> None:
    assert parse_start_time(START) == START_NS
    assert parse_start_time("2026-12-19T17:30:00.250000") == START_NS  # no offset: UTC
    assert parse_start_time(str(START_NS)) == START_NS
    assert iso_utc(START_NS) == "2026-12-19T17:30:00.250000000Z"


def test_a_recorded_session_starts_at_its_epoch_and_keeps_it(recorded: Path) -> None:
    with LogReader(recorded) as reader:
        stamps = [m.log_time for m in reader.messages(raw=True)]
        metadata = {m.name: m.metadata for m in reader.contents.metadata}["session"]
    events = _events(recorded)
    assert min(stamps) == START_NS == min(e.header.stamp_ns for _, e in events)
    assert max(stamps) - START_NS < 60 * 10**9
    assert (metadata["start_ns"], metadata["start_time"]) == (str(START_NS), "2026-12-19T17:30:00.250000000Z")


def test_the_default_start_is_now() -> None:
    import time

    before = time.time_ns()
    args = ScenarioArgs("laser", seed=1)
    assert before <= args.start_ns <= time.time_ns()
    assert args.metadata()["start_ns"] == args.start_ns


def test_results_do_not_depend_on_the_start(recorded: Path, tmp_path: Path) -> None:
    args = ScenarioArgs("teach", seed=5, trials=1, frames_per_trial=1, start_ns=0)
    at_zero = tmp_path / "zero.mcap"
    record_session(scenario_events(args), at_zero, scenario="teach", seed=5, extra=args.metadata())
    assert [(t, _moved(e, START_NS)) for t, e in _events(at_zero)] == _events(recorded)
    results = {}
    for name, path in (("zero", at_zero), ("start", recorded)):
        with LogReader(path) as reader:
            topics = [c.topic for c in reader.contents.channels.values()]
        results[name] = tmp_path / f"{name}.results.mcap"
        replay_file(path, results[name], specs_for(None, {}, topics))
    derived = _events(results["start"])
    assert derived and [(t, _moved(e, START_NS)) for t, e in _events(results["zero"])] == derived


def test_the_view_shows_the_date(recorded: Path, cli, tmp_path: Path) -> None:
    output = tmp_path / "view.rrd"
    cli("view", recorded, "-o", output).ok()
    store = RrdReader(output).stream().collect()
    column = store.reader(index="sim_time", contents="/world/leap/palm").to_arrow_table().column("sim_time")
    assert pa.types.is_timestamp(column.type)
    assert column.cast(pa.int64()).to_pylist()[0] >= START_NS
    assert str(column[0].as_py().date()) == "2026-12-19"


def test_record_takes_the_start_time_on_the_command_line(cli, tmp_path: Path) -> None:
    output = tmp_path / "laser.mcap"
    result = cli("record", "--scenario", "teach", "--trials", "1", "--seed", "2", "--start-time", START,
                 "-o", output)
    assert result.ok() and "starting 2026-12-19T17:30:00.250000000Z" in " ".join(result.stderr.split())
    with LogReader(output) as reader:
        assert min(m.log_time for m in reader.messages(raw=True)) == START_NS


@pytest.mark.parametrize("value, error", [
    ("yesterday", "--start-time must be ISO 8601 (e.g. 2026-12-19T18:00:00Z) or UTC nanoseconds, not 'yesterday'"),
    ("-5", "--start-time must be ISO 8601 (e.g. 2026-12-19T18:00:00Z) or UTC nanoseconds, not '-5'"),
    ("1969-12-31T23:59:59Z", "--start-time must be from 1970-01-01 to 2200-01-01 UTC, not -1000000000 ns"),
    ("2300-01-01", "--start-time must be from 1970-01-01 to 2200-01-01 UTC, not 10413792000000000000 ns"),
    ("nan", "--start-time must be ISO 8601 (e.g. 2026-12-19T18:00:00Z) or UTC nanoseconds, not 'nan'"),
])
def test_a_bad_start_time_is_refused_in_one_line(cli, tmp_path: Path, value: str, error: str) -> None:
    result = cli("record", "--scenario", "laser", "--start-time", value, "-o", tmp_path / "x.mcap")
    assert result.one_line_error() == f"eventlog: {error}"
    assert not (tmp_path / "x.mcap").exists()


def test_a_start_time_without_a_scenario_is_refused(cli, tmp_path: Path) -> None:
    result = cli("record", "--start-time", START, "-o", tmp_path / "x.mcap", "--duration", "0.1")
    assert result.one_line_error() == ("eventlog: --start-time needs --scenario (a recording of the bus keeps "
                                       "its publishers' stamps and rates)")
    result = cli("record", "--seed", "5", "--trials", "2", "-o", tmp_path / "x.mcap", "--duration", "0.1")
    assert result.one_line_error() == ("eventlog: --seed, --trials needs --scenario (a recording of the bus keeps "
                                       "its publishers' stamps and rates)")
    result = cli("record", "--scenario", "teach", "--trials", "1", "foo/**", "-o", tmp_path / "x.mcap")
    assert "it does not take key expressions, --duration" in result.one_line_error()


def test_info_shows_when_the_session_started(recorded: Path, cli) -> None:
    assert "from 2026-12-19T17:30:00.250000000Z" in cli("info", recorded).ok().flat
