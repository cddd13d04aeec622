"""``record``'s options: topic filters, compression, splitting into whole numbered files, snapshots, pause."""

from __future__ import annotations

import errno
import json
import signal
import time
from pathlib import Path

import pytest
import zenoh

from eventlog.bus.record_files import FilePlan
from eventlog.bus.recorder import Recorder
from eventlog.bus.session import EventPublisher
from eventlog.errors import EventlogError
from eventlog.files.reader import LogReader
from eventlog.files.writer import RECORDER_METADATA, RECORDING_METADATA, LogWriter
from eventlog.runtime.recording import wait_until_connected
from schemas import topics
from tests.faults_support import publisher_to, start_recorder, stop_recorder
from tests.log_support import START_NS, gesture, laser, sequences


def _publish(bus, recorder: Recorder, count: int, *, first: int = 0, pace_s: float = 0.0,
             gestures: bool = True) -> None:
    _, connector = bus
    taken = recorder.taken  # the ring keeps older samples, so only the count taken since says these arrived
    publisher = EventPublisher(connector)
    wait_until_connected(connector)
    for seq in range(first, first + count):
        publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq * 1_000_000))
        if seq % 10 == 0:
            publisher.publish(topics.LEAP_GESTURE, gesture(seq // 10, START_NS + seq * 1_000_000))
        time.sleep(pace_s)
    publisher.close()
    expected = count + gestures * len([s for s in range(first, first + count) if s % 10 == 0])
    deadline = time.monotonic() + 10
    while recorder.taken - taken < expected:
        assert time.monotonic() < deadline, recorder.status()
        time.sleep(0.01)


def _query(session: zenoh.Session, command: str) -> tuple[bool, dict]:
    replies = list(session.get(f"_eventlog/recorder/{command}", timeout=10))
    assert len(replies) == 1
    reply = replies[0]
    return (True, json.loads(reply.ok.payload.to_bytes())) if reply.ok is not None else \
        (False, json.loads(reply.err.payload.to_bytes()))


def test_a_split_recording_is_whole_numbered_files_that_lose_and_repeat_nothing(bus, tmp_path: Path) -> None:
    recorder = Recorder(bus[0], tmp_path / "s.mcap", plan=FilePlan(chunk_bytes=1024, max_bytes=6000))
    _publish(bus, recorder, 400)
    totals = recorder.stop()
    assert recorder.files == [tmp_path / f"s_{i}.mcap" for i in range(len(recorder.files))]
    assert len(recorder.files) >= 3 and not (tmp_path / "s.mcap").exists()
    laser_seqs, per_file = [], 0
    for path in recorder.files:
        assert path.stat().st_size <= 6000 + 2500  # the closing metadata records come on top
        with LogReader(path) as reader:
            assert reader.indexed and not reader.contents.cut
            recording = {m.name: m.metadata for m in reader.contents.metadata}[RECORDING_METADATA]
        per_file += json.loads(recording[topics.LASER_SAMPLE])["messages"]
        laser_seqs += sequences(path).get(topics.LASER_SAMPLE, [])
    assert laser_seqs == list(range(400)) and per_file == 400 == totals[topics.LASER_SAMPLE].messages
    assert totals[topics.LASER_SAMPLE].gaps == 0


def test_a_recording_splits_by_duration(bus, tmp_path: Path) -> None:
    recorder = Recorder(bus[0], tmp_path / "d.mcap", plan=FilePlan(max_duration_s=0.25))
    _publish(bus, recorder, 80, pace_s=0.01)
    recorder.stop()
    assert len(recorder.files) >= 2
    assert [s for f in recorder.files for s in sequences(f)[topics.LASER_SAMPLE]] == list(range(80))


@pytest.mark.parametrize("compression, chunks", [("lz4", "lz4"), ("none", "none"), ("zstd", "zstd")])
def test_compression_and_chunk_size_are_as_asked(bus, tmp_path: Path, compression: str, chunks: str) -> None:
    recorder = Recorder(bus[0], tmp_path / "c.mcap", plan=FilePlan(compression=compression, chunk_bytes=2048))
    _publish(bus, recorder, 200)
    recorder.stop()
    with LogReader(tmp_path / "c.mcap") as reader:
        assert set(reader.contents.chunk_compression) == {chunks}
        assert sum(reader.contents.chunk_compression.values()) >= 4  # 2 KiB chunks
    assert sequences(tmp_path / "c.mcap")[topics.LASER_SAMPLE] == list(range(200))


def test_regex_and_exclude_pick_the_topics(bus, cli, tmp_path: Path) -> None:
    from eventlog.cli.record_status import topic_filter

    recorder = Recorder(bus[0], tmp_path / "f.mcap", wanted=topic_filter("laser|leap", "gesture$"))
    _publish(bus, recorder, 30, gestures=False)
    assert sorted(recorder.stop()) == [topics.LASER_SAMPLE]
    assert "is not a regular expression" in cli("record", "--regex", "(", "-o", tmp_path / "x.mcap").one_line_error()


def test_a_snapshot_writes_the_last_seconds_on_a_zenoh_query_and_refuses_an_empty_buffer(bus, tmp_path: Path) -> None:
    listener, connector = bus
    recorder = Recorder(listener, tmp_path / "snap.mcap", plan=FilePlan(snapshot_s=0.4))
    wait_until_connected(connector)  # the recorder's queryable is declared before its subscribers
    assert _query(connector, "snapshot") == (False, {"error": "the snapshot buffer is empty: nothing received "
                                                               "in the last 0.4 s"})
    _publish(bus, recorder, 10)
    time.sleep(0.6)
    _publish(bus, recorder, 10, first=10)  # the first ten are older than the buffer keeps
    ok, reply = _query(connector, "snapshot")
    assert ok and reply == {"file": str(tmp_path / "snap_0.mcap"), "messages": 11}
    time.sleep(0.6)
    _publish(bus, recorder, 10, first=20)
    time.sleep(0.6)
    _publish(bus, recorder, 10, first=30)  # 20-29 fall out of the buffer: no loss, only outside the window
    time.sleep(0.15)  # _publish's count includes 20-29 still in the ring until 30-39 push them out: let all arrive
    ok, reply = _query(connector, "snapshot")  # a second file: no gap counted after the first file's last seq
    assert ok and reply["file"] == str(tmp_path / "snap_1.mcap")
    recorder.stop()
    assert recorder.files == [tmp_path / "snap_0.mcap", tmp_path / "snap_1.mcap"]
    assert sequences(tmp_path / "snap_0.mcap")[topics.LASER_SAMPLE] == list(range(10, 20))
    assert sequences(tmp_path / "snap_1.mcap")[topics.LASER_SAMPLE] == list(range(30, 40))
    with LogReader(tmp_path / "snap_1.mcap") as reader:
        recording = next(m for m in reader.contents.metadata if m.name == RECORDING_METADATA).metadata
    assert json.loads(recording[topics.LASER_SAMPLE])["gaps"] == 0


def test_start_paused_records_nothing_until_resumed_over_zenoh(bus, tmp_path: Path) -> None:
    listener, connector = bus
    recorder = Recorder(listener, tmp_path / "p.mcap", start_paused=True)
    publisher = EventPublisher(connector)
    wait_until_connected(connector)
    for seq in range(5):
        publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq))
    time.sleep(0.3)
    ok, status = _query(connector, "resume")
    assert ok and not status["paused"] and status["messages"] == 0
    _publish(bus, recorder, 5, first=5)
    assert _query(connector, "pause")[1]["paused"]
    publisher.close()
    recorder.stop()
    assert sequences(tmp_path / "p.mcap")[topics.LASER_SAMPLE] == list(range(5, 10))


@pytest.mark.parametrize("args, error", [
    (["--max-bytes", "100"], "--max-bytes must be from one chunk"),
    (["--max-bytes", str(2**63)], "to 2^63-1"),
    (["--compression", "gzip"], "--compression must be one of zstd, lz4, none"),
    (["--chunk-bytes", "0"], "--chunk-bytes must be from 1024"),
    (["--max-duration", "nan"], "--max-duration must be a number of seconds > 0"),
    (["--snapshot", "-1"], "--snapshot must be a number of seconds > 0"),
    (["--snapshot", "5", "--max-bytes", "10000000"], "--snapshot writes one file per trigger"),
    (["--duration", "inf"], "--duration must be a finite number"),
    (["bad//key"], "invalid key expression 'bad//key'"),
    (["--listen", "bogus"], "--listen 'bogus': an endpoint is"),
    (["--mode", "satellite"], "--mode must be one of peer, client, router"),
])
def test_bad_record_options_are_one_line_errors(cli, tmp_path: Path, args: list[str], error: str) -> None:
    assert error in cli("record", "-o", tmp_path / "x.mcap", *args).one_line_error()
    assert not list(tmp_path.iterdir())


def test_a_config_file_zenoh_rejects_is_a_one_line_error(cli, tmp_path: Path) -> None:
    config = tmp_path / "zenoh.json5"
    config.write_text('{ mode: "satellite" }')
    error = cli("record", "-c", config, "-o", tmp_path / "x.mcap", "--duration", "0").one_line_error()
    assert error.startswith(f"eventlog: {config}: zenoh refuses this configuration")


def test_killing_the_recorder_mid_split_leaves_every_earlier_file_whole(tmp_path: Path) -> None:
    output = tmp_path / "k.mcap"
    recorder, endpoint = start_recorder(output, "--max-bytes", "20000", "--chunk-bytes", "2048")
    with publisher_to(endpoint) as (_, publisher):
        for seq in range(1500):
            publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq * 1_000_000))
        time.sleep(1.5)  # past the flush period: all but the open chunk is on disk
        stop_recorder(recorder, signal.SIGKILL)
    files = sorted(tmp_path.glob("k_*.mcap"), key=lambda p: int(p.stem.split("_")[1]))
    assert len(files) >= 3
    kept = []
    for path in files[:-1]:
        with LogReader(path) as reader:
            assert reader.indexed and not reader.contents.cut
        kept += sequences(path)[topics.LASER_SAMPLE]
    kept += sequences(files[-1], partial=True).get(topics.LASER_SAMPLE, [])
    assert kept == list(range(len(kept))) and len(kept) >= 1400


def test_ctrl_backslash_writes_a_snapshot_and_sigterm_ends_cleanly(tmp_path: Path) -> None:
    output = tmp_path / "q.mcap"
    recorder, endpoint = start_recorder(output, "--snapshot", "30")
    with publisher_to(endpoint) as (_, publisher):
        for seq in range(50):
            publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq * 1_000_000))
        time.sleep(0.5)
        recorder.send_signal(signal.SIGQUIT)
        said = recorder.stderr.readline()
        code, out, err = stop_recorder(recorder, signal.SIGTERM)
    assert said.startswith(f"snapshot: 50 messages into {tmp_path / 'q_0.mcap'}"), said + err
    assert code == 0 and not output.exists(), err
    assert sequences(tmp_path / "q_0.mcap")[topics.LASER_SAMPLE] == list(range(50))
    assert f"files: {tmp_path / 'q_0.mcap'}" in " ".join(out.split())


def test_a_split_file_that_cannot_be_finished_stops_the_recording_there(bus, tmp_path: Path,
                                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """A full disk when a split file is being finished (injected: its closing metadata fails with ENOSPC): that
    file is cut back to its last flush and the recording stops, as a single file's does; it went on into files the
    disk could not hold either, and named only the last."""
    real = LogWriter.metadata

    def full_disk(self: LogWriter, name: str, values: dict[str, str]) -> None:
        if name == RECORDER_METADATA:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(self, name, values)

    monkeypatch.setattr(LogWriter, "metadata", full_disk)
    recorder = Recorder(bus[0], tmp_path / "s.mcap", plan=FilePlan(chunk_bytes=1024, max_bytes=6000))
    publisher = EventPublisher(bus[1])
    wait_until_connected(bus[1])
    for seq in range(400):
        publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq * 1_000_000))
    publisher.close()
    time.sleep(1.0)
    with pytest.raises(EventlogError, match=r"cannot finish .*s_0\.mcap: No space left on device; the file ends at "
                                            r"its last complete chunk"):
        recorder.stop()
    assert recorder.files == [tmp_path / "s_0.mcap"] and not (tmp_path / "s_1.mcap").exists()
    laser_totals = recorder.totals()[topics.LASER_SAMPLE]
    assert laser_totals.messages == len(sequences(tmp_path / "s_0.mcap", partial=True)[topics.LASER_SAMPLE])
    assert laser_totals.messages + laser_totals.dropped <= 400 and laser_totals.dropped > 0
