"""The public API at ``import eventlog``: its names, what it imports, reading, writing and publishing."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import eventlog
from eventlog.bus.recorder import Recorder
from eventlog.bus.session import open_session
from eventlog.runtime.recording import wait_until_connected
from schemas import LaserSample, topics
from tests.log_support import START_NS, laser, stream, write_log

REPO = Path(__file__).resolve().parents[1]


def test_all_names_the_public_api_and_each_resolves() -> None:
    assert sorted(eventlog.__all__) == ["Consumer", "Event", "EventlogError", "Header", "Log", "Publisher",
                                        "Summary", "TopicInfo", "Writer", "__version__", "export", "open",
                                        "replay", "run"]
    for name in eventlog.__all__:
        assert getattr(eventlog, name) is not None
    assert (REPO / "eventlog" / "py.typed").is_file()
    with pytest.raises(AttributeError):
        eventlog.LogReader  # noqa: B018  (internals are not re-exported)


def test_opening_a_log_imports_no_zenoh_rerun_or_pybullet(tmp_path: Path) -> None:
    path = write_log(tmp_path / "a.mcap", stream(20, 10_000_000))
    code = ("import sys, eventlog\n"
            f"with eventlog.open({str(path)!r}) as log:\n"
            "    n = sum(1 for _ in log.events())\n"
            "print(n, sorted(m for m in ('zenoh', 'rerun', 'pybullet') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True,
                         env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert out.stdout.split("\n")[0] == "22 []", out.stdout + out.stderr


def test_topic_and_time_filters_select_events(tmp_path: Path) -> None:
    path = write_log(tmp_path / "a.mcap", stream(100, 10_000_000))  # 1 s of laser samples from START_NS
    with eventlog.open(path, topics=topics.LASER_SAMPLE, start=0.2, end=0.5) as log:
        events = list(log.events())
        assert [e.header.seq for _, e in events] == list(range(20, 50))
        assert {t for t, _ in events} == {topics.LASER_SAMPLE}
        assert log.topics[topics.LASER_SAMPLE].messages == 100
        assert log.topics[topics.LEAP_GESTURE].schema == "eventlog.LeapGesture"
        assert log.summary.messages == 110 and log.summary.start_ns == START_NS
        assert log.summary.duration_s == pytest.approx(0.99)
        assert log.array(topics.LASER_SAMPLE, "range_m").tolist() == pytest.approx([1 + 0.001 * s for s in
                                                                                  range(20, 50)])
        frame = log.to_pandas(topics.LASER_SAMPLE)
        assert list(frame["header.seq"]) == list(range(20, 50)) and "log_time" in frame.columns


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"start": float("nan")}, "start must be a finite"), ({"end": -1.0}, "end must be a finite"),
    ({"start": 2.0, "end": 1.0}, "before start"), ({"topics": ["nope"]}, "no topic nope"),
])
def test_bad_filters_are_one_line_errors(tmp_path: Path, kwargs: dict, message: str) -> None:
    path = write_log(tmp_path / "a.mcap", stream(5, 10_000_000))
    with pytest.raises(eventlog.EventlogError, match=message):
        eventlog.open(path, **kwargs)
    with pytest.raises(eventlog.EventlogError, match="no such file"):
        eventlog.open(tmp_path / "missing.mcap")


def test_writer_writes_what_open_reads_back(tmp_path: Path) -> None:
    with eventlog.Writer(tmp_path / "w.mcap") as writer:
        writer.metadata("lab", {"operator": "ada"})
        for seq in range(3):
            writer.write("lab/laser", laser(seq, START_NS + seq))
    with eventlog.open(tmp_path / "w.mcap") as log:
        assert log.metadata["lab"] == {"operator": "ada"}
        assert [e for _, e in log.events()] == [laser(s, START_NS + s) for s in range(3)]


def test_publisher_events_are_recorded(endpoint: str, tmp_path: Path) -> None:
    session = open_session([endpoint])  # the recorder listens; the publisher connects, like `eventlog play`
    recorder = Recorder(session, tmp_path / "p.mcap")
    try:
        with eventlog.Publisher("eventlog/lab/laser", LaserSample, connect=[endpoint]) as publisher:
            wait_until_connected(publisher.session)
            for _ in range(5):
                publisher.publish(LaserSample(header=publisher.header(START_NS), pan_rad=0, tilt_rad=0, range_m=1))
            with pytest.raises(eventlog.EventlogError, match="carries eventlog.LaserSample"):
                publisher.publish(stream(1, 1)[1][1])
            deadline = time.monotonic() + 5
            while "eventlog/lab/laser" not in recorder.stats or recorder.stats["eventlog/lab/laser"].messages < 5:
                assert time.monotonic() < deadline, recorder.stats
                time.sleep(0.05)
    finally:
        recorder.stop()
        session.close()
    with eventlog.open(tmp_path / "p.mcap") as log:
        assert [e.header.seq for _, e in log.events("eventlog/lab/laser")] == [0, 1, 2, 3, 4]


def test_publisher_refuses_bad_topics_and_schemas() -> None:
    with pytest.raises(eventlog.EventlogError, match="not an event schema"):
        eventlog.Publisher("lab/x", dict)  # type: ignore[arg-type]
    with pytest.raises(eventlog.EventlogError, match="not a topic"):
        eventlog.Publisher("lab/*", LaserSample)


def test_replay_from_python_equals_the_cli(cli, tmp_path: Path) -> None:
    recording = REPO / "recordings" / "laser.mcap"
    result = eventlog.replay(recording, tmp_path / "py.mcap", consumers="laser.drag,laser.grasp")
    cli("replay", recording, "-o", tmp_path / "cli.mcap", "--consumers", "laser.drag,laser.grasp").ok()
    assert result.events_out > 0
    assert (tmp_path / "py.mcap").read_bytes() == (tmp_path / "cli.mcap").read_bytes()
    with pytest.raises(eventlog.EventlogError, match="no consumer named nope"):
        eventlog.replay(recording, tmp_path / "x.mcap", consumers=["nope"])


def test_run_from_python_stops_after_its_duration(endpoint: str) -> None:
    peer = open_session([endpoint])
    try:
        started = time.monotonic()
        counts = eventlog.run("laser.drag", connect=[endpoint], duration=0.3)
        assert counts == {"in": 0, "out": 0, "undecodable": 0} and time.monotonic() - started < 10
        with pytest.raises(eventlog.EventlogError, match="duration"):
            eventlog.run("laser.drag", connect=[endpoint], duration=float("inf"), stop=threading.Event())
    finally:
        peer.close()
