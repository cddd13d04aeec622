"""The public API at ``import eventlog``: its names, what it imports, reading, writing and publishing."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import eventlog
from eventlog.bus.recorder import Recorder
from eventlog.bus.session import open_session
from eventlog.runtime.recording import wait_until_connected
from schemas import LaserSample, RawImage, topics
from tests.log_support import START_NS, laser, stream, write_log

REPO = Path(__file__).resolve().parents[1]


def test_all_names_the_public_api_and_each_resolves() -> None:
    assert sorted(eventlog.__all__) == ["Consumer", "Event", "EventlogError", "Header", "Log", "Output",
                                        "Publisher", "Summary", "TopicInfo", "Writer", "__version__", "export",
                                        "open", "replay", "run"]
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
            for i in range(5):
                publisher.publish(LaserSample(header=publisher.header(START_NS), pan_rad=0, tilt_rad=0, range_m=1))
                if i == 2:  # refused: its number goes to the next, so the recorder counts no loss
                    with pytest.raises(eventlog.EventlogError, match="got `null`"):
                        publisher.publish(LaserSample(header=publisher.header(START_NS), pan_rad=float("nan"),
                                                      tilt_rad=0, range_m=1))
            with pytest.raises(eventlog.EventlogError, match="carries eventlog.LaserSample"):
                publisher.publish(stream(1, 1)[1][1])
            deadline = time.monotonic() + 5
            while "eventlog/lab/laser" not in recorder.stats or recorder.stats["eventlog/lab/laser"].messages < 5:
                assert time.monotonic() < deadline, recorder.stats
                time.sleep(0.05)
    finally:
        stats = recorder.stop()
        session.close()
    assert stats["eventlog/lab/laser"].gaps == 0 and stats["eventlog/lab/laser"].invalid == 0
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


def _sample(seq: int, **fields: object) -> LaserSample:
    values: dict = {"pan_rad": 0.1, "tilt_rad": 0.2, "range_m": 1.0, **fields}
    return LaserSample(header=eventlog.Header(seq, START_NS + seq), **values)


@pytest.mark.parametrize(("bad", "message"), [
    (_sample(3, range_m=float("nan")), "Expected `float`, got `null`"),
    (_sample(3, pan_rad=float("inf")), "Expected `float`, got `null`"),
    (_sample(3, pan_rad="x"), "Expected `float`, got `str`"),
    (LaserSample(header=eventlog.Header(-1, START_NS), pan_rad=0, tilt_rad=0, range_m=1), "seq -1 does not fit"),
    (LaserSample(header=eventlog.Header(3, -5), pan_rad=0, tilt_rad=0, range_m=1), "stamp_ns -5 is not a time"),
    ({"header": 1}, "a dict is not an event"),
])
def test_the_writer_refuses_an_event_no_reader_could_read_and_keeps_what_it_had(
        tmp_path: Path, bad: object, message: str) -> None:
    """A Struct does not check its fields when built (JSON writes NaN as null): the writer refuses such an event in
    one line, writes nothing of it, and the file keeps every event before and after it."""
    with eventlog.Writer(tmp_path / "w.mcap") as writer:
        writer.write("lab/laser", _sample(0))
        with pytest.raises(eventlog.EventlogError, match=message):
            writer.write("lab/laser", bad)  # type: ignore[arg-type]
        writer.write("lab/laser", _sample(1))
    with eventlog.open(tmp_path / "w.mcap") as log:
        assert [e for _, e in log.events()] == [_sample(0), _sample(1)]


def test_a_writer_refuses_misuse_in_one_line_and_closes_once(tmp_path: Path) -> None:
    for kwargs, message in (({"compression": "gzip"}, "not one of zstd, lz4, none"),
                            ({"chunk_bytes": 0}, "chunk_bytes must be")):
        with pytest.raises(eventlog.EventlogError, match=message):
            eventlog.Writer(tmp_path / "x.mcap", **kwargs)
    with pytest.raises(eventlog.EventlogError, match="is a directory"):
        eventlog.Writer(tmp_path)
    with pytest.raises(eventlog.EventlogError, match="not a path, URL or binary file"):
        eventlog.Writer(None)  # type: ignore[arg-type]
    writer = eventlog.Writer(tmp_path / "w.mcap")
    writer.write("lab/laser", _sample(0))
    for call, message in ((lambda: writer.write(3, _sample(1)), "not a topic"),  # type: ignore[arg-type]
                          (lambda: writer.channel("c/d", "x", metadata={"a": 1}), "metadata must map strings"),
                          (lambda: writer.write_bytes(999, b"{}", 0, 0, 0), "no channel 999")):
        with pytest.raises(eventlog.EventlogError, match=message):
            call()
    writer.close()
    writer.close()
    with pytest.raises(eventlog.EventlogError, match="the writer is closed"):
        writer.write("lab/laser", _sample(1))
    with eventlog.open(tmp_path / "w.mcap") as log:
        assert [e for _, e in log.events()] == [_sample(0)]
    with pytest.raises(eventlog.EventlogError, match="already exists"):
        eventlog.Writer(tmp_path / "w.mcap")
    with eventlog.Writer(tmp_path / "w.mcap", overwrite=True) as writer:
        writer.write("lab/laser", _sample(5))
    with eventlog.open(tmp_path / "w.mcap") as log:
        assert [e for _, e in log.events()] == [_sample(5)]


def test_threads_writing_to_one_writer_make_a_whole_file(tmp_path: Path) -> None:
    with eventlog.Writer(tmp_path / "w.mcap", chunk_bytes=4096, compress_threads=2) as writer:
        def write(topic: str) -> None:
            for seq in range(1500):
                writer.write(topic, _sample(seq))

        threads = [threading.Thread(target=write, args=(f"lab/laser{i}",)) for i in range(4)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
    with eventlog.open(tmp_path / "w.mcap") as log:
        assert log.summary.messages == 6000 and not log.summary.cut
        assert sorted(e.header.seq for t, e in log.events() if t == "lab/laser2") == list(range(1500))


def test_a_log_refuses_topics_it_does_not_show_and_arrays_of_untyped_topics(tmp_path: Path) -> None:
    path = write_log(tmp_path / "a.mcap", stream(20, 10_000_000))
    with eventlog.open(path, topics=[topics.LASER_SAMPLE]) as log:
        with pytest.raises(eventlog.EventlogError, match="no topic eventlog/lep/hand"):
            list(log.events("eventlog/lep/hand"))
        with pytest.raises(eventlog.EventlogError, match="outside the topics this log was opened with"):
            list(log.events(topics.LEAP_GESTURE))
    with pytest.raises(eventlog.EventlogError, match="start must be a finite number"):
        eventlog.open(path, start=1e300)
    with eventlog.Writer(tmp_path / "foreign.mcap") as writer:
        channel = writer.channel("lab/foo", "lab.Unregistered")
        writer.write_bytes(channel, b'{"x": 1}', START_NS, START_NS, 0)
    with eventlog.open(tmp_path / "foreign.mcap") as log:
        for read in (lambda: log.array("lab/foo", "x"), lambda: list(log.events("lab/foo"))):
            with pytest.raises(eventlog.EventlogError, match="has no typed events .* is its plugin installed"):
                read()
        assert list(log.events()) == []  # every topic: the typed events only, as documented
        assert list(log.to_pandas("lab/foo")["x"]) == [1]


def test_a_publisher_refuses_what_the_recorder_would_and_closes_once(endpoint: str) -> None:
    with eventlog.Publisher("eventlog/lab/laser", LaserSample, connect=[endpoint]) as publisher:
        for bad, message in ((_sample(0, range_m=float("nan")), "got `null` - at `\\$.range_m` \\(a NaN or infinite"),
                             (_sample(0, range_m=np.float64(1.0)), "numpy.float64 is unsupported \\(numpy values go"),
                             (LaserSample(header=eventlog.Header(0, -5), pan_rad=0, tilt_rad=0, range_m=1),
                              "header out of range \\(seq 0, stamp_ns -5\\)"),
                             (LaserSample(header=eventlog.Header(0, 2**63), pan_rad=0, tilt_rad=0, range_m=1),
                              "header out of range")):
            with pytest.raises(eventlog.EventlogError, match=message):
                publisher.publish(bad)
        for timeout in (float("nan"), -1.0, float("inf")):
            with pytest.raises(eventlog.EventlogError, match="timeout must be a number of seconds"):
                publisher.wait_for_subscriber(timeout)
    publisher.close()
    with pytest.raises(eventlog.EventlogError, match="the publisher is closed"):
        publisher.publish(_sample(1))
    with eventlog.Publisher("eventlog/lab/depth", RawImage, connect=[endpoint]) as images:
        with pytest.raises(eventlog.EventlogError, match="seq 4294967296: a protobuf event's seq travels in"):
            images.publish(RawImage(header=eventlog.Header(2**32, START_NS), width=1, height=1, encoding="mono8",
                                    step=1, data=b"\0"))


def test_replay_refuses_settings_a_hash_cannot_tell_apart_and_special_files(tmp_path: Path) -> None:
    recording = REPO / "recordings" / "laser.mcap"
    for value in (float("nan"), float("inf")):
        with pytest.raises(eventlog.EventlogError, match="bad parameter"):
            eventlog.replay(recording, tmp_path / "r.mcap", consumers=["laser.drag", "laser.grasp"],
                            settings={"laser.grasp": {"max_gap_m": value}})
    fifo = tmp_path / "out.fifo"
    os.mkfifo(fifo)
    with pytest.raises(eventlog.EventlogError, match="not a regular file"):
        eventlog.replay(recording, fifo, consumers=["laser.drag"], force=True)
    assert stat.S_ISFIFO(fifo.stat().st_mode)
