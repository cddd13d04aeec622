"""Replaying a recording gives byte-identical results: twice, in another process, and from a
recording whose messages arrived in a different interleaving."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from eventlog.files.reader import LogReader
from eventlog.runtime.consumer_specs import specs_for
from eventlog.runtime.recording import record_session
from eventlog.runtime.replay import PROVENANCE, replay_file
from eventlog.runtime.scenarios import ScenarioArgs, scenario_events

ARGS = ScenarioArgs("teach", seed=11, trials=2, frames_per_trial=1)


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("teach") / "teach.mcap"
    report = record_session(scenario_events(ARGS), path, scenario="teach", seed=ARGS.seed, extra=ARGS.metadata())
    assert not report.producer_error
    return path


def replay(recording: Path, output: Path) -> Path:
    with LogReader(recording) as reader:
        topics = [c.topic for c in reader.contents.channels.values()]
    replay_file(recording, output, specs_for(None, {}, topics))
    return output


def test_replaying_twice_gives_identical_bytes(recording: Path, tmp_path: Path) -> None:
    first = replay(recording, tmp_path / "a.mcap").read_bytes()
    second = replay(recording, tmp_path / "b.mcap").read_bytes()
    assert first == second
    with LogReader(tmp_path / "a.mcap") as reader:
        derived = list(reader.messages())
    assert {m.topic for m in derived} >= {"eventlog/teach/grasp/baseline", "eventlog/teach/grasp/user"}


def test_replay_in_another_process_gives_identical_bytes(recording: Path, tmp_path: Path) -> None:
    here = replay(recording, tmp_path / "here.mcap")
    there = tmp_path / "there.mcap"
    done = subprocess.run([sys.executable, "-m", "eventlog", "replay", str(recording), "-o", str(there)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert here.read_bytes() == there.read_bytes()


def test_a_different_arrival_interleaving_gives_the_same_results(recording: Path, tmp_path: Path) -> None:
    with LogReader(recording) as reader:
        events = list(reader.events())
    # The same events arriving topic by topic within each trial, instead of interleaved in time.
    trial_of, trial = [], -1
    for topic, _ in events:
        trial += topic == "eventlog/trial"
        trial_of.append(trial)
    shuffled = [e for _, _, e in sorted(zip(trial_of, [t for t, _ in events], events), key=lambda x: (x[0], x[1]))]
    assert [t for t, _ in shuffled] != [t for t, _ in events]
    other = tmp_path / "interleaved.mcap"
    record_session(iter(shuffled), other, scenario="teach", seed=ARGS.seed, extra=ARGS.metadata())
    assert other.read_bytes() != recording.read_bytes()

    a = replay(recording, tmp_path / "a.mcap")
    b = replay(other, tmp_path / "b.mcap")
    # Only the provenance's input hash may differ: it names a different input file.
    with LogReader(a) as ra, LogReader(b) as rb:
        assert [(m.topic, m.log_time, m.sequence, m.data) for m in ra.messages(raw=True)] == \
               [(m.topic, m.log_time, m.sequence, m.data) for m in rb.messages(raw=True)]
        pa, pb = ({m.name: dict(m.metadata) for m in r.contents.metadata}[PROVENANCE] for r in (ra, rb))
    assert pa.pop("input_sha256") != pb.pop("input_sha256")
    pa.pop("input_name"), pb.pop("input_name")
    assert pa == pb
