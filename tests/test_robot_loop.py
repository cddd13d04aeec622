"""The loop closed live: record --scenario runs the planners and the simulated robot beside the producers over
zenoh; the recording replays to the same commands and results, and a simulated replay to the same robot."""

from __future__ import annotations

from pathlib import Path

import pytest

from eventlog.files.reader import LogReader
from eventlog.runtime.consumer_specs import specs_for
from eventlog.runtime.diff import diff_logs
from eventlog.runtime.replay import replay_file
from eventlog.runtime.scenarios import ScenarioArgs, record_scenario
from schemas import TaskResult, TrialStart, topics

ARGS = ScenarioArgs("laser", seed=5, objects="ABGI", start_ns=1_700_000_000 * 10**9)
"""A session of four objects, three of which the developer tries twice."""
COMMANDS = [topics.MOBILE_BASE_GOAL, topics.MOBILE_TRAJECTORY, topics.MOBILE_GRIPPER_COMMAND, topics.LASER_RESULT]
"""What the live planner put on the bus; its upstream consumers' outputs stay inside the live graph."""


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("loop") / "laser.mcap"
    report = record_scenario(ARGS, path)
    assert not report.producer_error
    return path


def _replay(recording: Path, output: Path, simulate: bool) -> Path:
    with LogReader(recording) as reader:
        available = [c.topic for c in reader.contents.channels.values()]
    replay_file(recording, output, specs_for(None, {}, available), simulate=simulate)
    return output


def test_the_recording_holds_commands_and_what_the_robot_reported_trial_after_trial(recording: Path) -> None:
    with LogReader(recording) as reader:
        events = list(reader.events([topics.TRIAL, topics.MOBILE_RESULT, topics.MOBILE_JOINTS, *COMMANDS]))
    starts = [e for _, e in events if isinstance(e, TrialStart)]
    done = {e.trial: e.header.stamp_ns for _, e in events if isinstance(e, TaskResult)}
    # one developer trial per object, two attempts on A, G and I (trial and error)
    assert len(starts) == 7 and len([1 for t, _ in events if t == topics.LASER_RESULT]) == 7
    assert [s.object_id for s in starts if s.attempt == 0] == list(ARGS.objects)
    assert [s.object_id for s in starts if s.attempt == 1] == ["A", "G", "I"]
    assert len(done) >= 4 and sum(1 for t, _ in events if t == topics.MOBILE_JOINTS) > 500
    with LogReader(recording) as reader:
        assert topics.LASER_GRASP not in {c.topic for c in reader.contents.channels.values()}
        (session,) = [m.metadata for m in reader.contents.metadata if m.name == "session"]
        assert session["objects"] == ARGS.objects
    for before, after in zip(starts, starts[1:]):  # the next trial starts once the robot is done
        assert done.get(before.trial, 0) < after.header.stamp_ns


def test_replay_rebuilds_the_recorded_commands_and_results(recording: Path, tmp_path: Path) -> None:
    results = _replay(recording, tmp_path / "laser.results.mcap", simulate=False)
    assert all(d.same for d in diff_logs(recording, results, topics=COMMANDS))


def test_a_simulated_replay_runs_the_robot_as_it_ran_live(recording: Path, tmp_path: Path) -> None:
    results = _replay(recording, tmp_path / "laser.simulated.mcap", simulate=True)
    robot = [topics.MOBILE_JOINTS, topics.MOBILE_GRIPPER, topics.MOBILE_RESULT, topics.LASER_RESULT]
    diffs = diff_logs(recording, results, topics=robot)
    assert len(diffs) == len(robot) and all(d.same for d in diffs), [d.topic for d in diffs if not d.same]
