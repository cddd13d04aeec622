"""``eventlog replay`` from the command line: outputs, parallel inputs, and every bad input it refuses."""

from __future__ import annotations

from pathlib import Path

import pytest

from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter
from eventlog.runtime.recording import record_session
from eventlog.runtime.scenarios import ScenarioArgs, scenario_events
from schemas import Header, TrialStart, topics
from tests.log_support import laser


def record(path: Path, seed: int) -> Path:
    args = ScenarioArgs("laser", seed=seed)
    record_session(scenario_events(args), path, scenario="laser", seed=seed, extra=args.metadata())
    return path


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    folder = tmp_path_factory.mktemp("laser")
    return [record(folder / "one.mcap", 1), record(folder / "two.mcap", 2)]


def test_replay_writes_derived_channels_and_provenance(cli, recordings: list[Path], tmp_path: Path) -> None:
    out = tmp_path / "one.results.mcap"
    result = cli("replay", recordings[0], "-o", out, "--consumers", "laser.drag,laser.grasp")
    assert result.code == 0, result.stderr
    with LogReader(out) as reader:
        names = {c.topic for c in reader.contents.channels.values()}
        provenance = {m.name: m.metadata for m in reader.contents.metadata}["provenance"]
        assert sum(1 for _ in reader.messages()) > 0
    assert names == {"eventlog/laser/drag", "eventlog/laser/grasp"}
    assert set(provenance) >= {"input_sha256", "eventlog_version", "consumer.laser.drag", "consumer.laser.grasp"}


def test_several_inputs_in_parallel_match_one_by_one(cli, recordings: list[Path], tmp_path: Path) -> None:
    (tmp_path / "par").mkdir()
    (tmp_path / "seq").mkdir()
    assert cli("replay", *recordings, "-o", tmp_path / "par", "-j", "2", "--consumers", "laser.drag").code == 0
    for recording in recordings:
        single = tmp_path / "seq" / f"{recording.stem}.results.mcap"
        assert cli("replay", recording, "-o", single, "--consumers", "laser.drag").code == 0
        assert (tmp_path / "par" / single.name).read_bytes() == single.read_bytes()


def test_a_parameter_changes_the_results(cli, recordings: list[Path], tmp_path: Path) -> None:
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    assert cli("replay", recordings[0], "-o", a, "--consumers", "laser.drag,laser.grasp").code == 0
    assert cli("replay", recordings[0], "-o", b, "--consumers", "laser.drag,laser.grasp",
               "--set", "laser.grasp.min_points=100000").code == 0
    assert a.read_bytes() != b.read_bytes()


@pytest.mark.parametrize("args, message", [
    (["--consumers", "no_such"], "no consumer named no_such"),
    (["--set", "laser.grasp.no_such=1"], "has no parameter no_such"),
    (["--set", "laser.grasp.seed=\"x\""], "bad parameter"),
    (["--set", "bad"], "expected consumer.param=value"),
])
def test_bad_consumers_and_parameters(cli, recordings: list[Path], tmp_path: Path, args: list[str],
                                      message: str) -> None:
    out = tmp_path / "out.mcap"
    assert message in cli("replay", recordings[0], "-o", out, *args).one_line_error()
    assert not out.exists() and not list(tmp_path.glob(".*partial"))


def test_a_results_file_is_not_a_recording(cli, recordings: list[Path], tmp_path: Path) -> None:
    results = tmp_path / "r.mcap"
    assert cli("replay", recordings[0], "-o", results, "--consumers", "laser.drag").code == 0
    assert "is a results file" in cli("replay", results, "-o", tmp_path / "again.mcap").one_line_error()


def test_inputs_with_different_schemas_for_one_topic(cli, tmp_path: Path) -> None:
    first, second = tmp_path / "first.mcap", tmp_path / "second.mcap"
    with LogWriter(first) as w:
        w.write(topics.LASER_SAMPLE, laser(0, 1))
    with LogWriter(second) as w:
        w.write(topics.LASER_SAMPLE, TrialStart(header=Header(seq=0, stamp_ns=1), trial=0, scenario="laser"))
    (tmp_path / "out").mkdir()
    line = cli("replay", first, second, "-o", tmp_path / "out").one_line_error()
    assert "has schema eventlog.LaserSample" in line and "eventlog.TrialStart" in line
    assert not list((tmp_path / "out").iterdir())


def test_an_existing_output_is_refused(cli, recordings: list[Path], tmp_path: Path) -> None:
    out = tmp_path / "exists.mcap"
    out.write_bytes(b"keep me")
    assert "already exists" in cli("replay", recordings[0], "-o", out).one_line_error()
    assert out.read_bytes() == b"keep me"
