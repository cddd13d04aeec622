"""``eventlog record`` as a process: SIGTERM leaves a whole indexed file, SIGKILL one that recovers."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest

from eventlog.files.codec import encode
from eventlog.files.reader import LogReader
from eventlog.runtime.recording import FlowControl
from schemas import LaserSample, topics
from tests.faults_support import STOP_TIMEOUT_S, publisher_to, start_recorder, stop_recorder
from tests.log_support import START_NS, gesture, laser, sequences


def _table(stdout: str) -> dict[str, list[str]]:
    """The rows of the recording table printed at the end, by topic."""
    lines = [line.replace("┃", "│") for line in stdout.splitlines()]
    rows = [[cell.strip() for cell in line.strip("│ ").split("│")] for line in lines if "│" in line]
    return {row[0]: row[1:] for row in rows}


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP (terminal closed)"])
def test_sigterm_leaves_a_whole_indexed_file_and_prints_per_topic_counts(tmp_path: Path, sig: int) -> None:
    output = tmp_path / "session.mcap"
    recorder, endpoint = start_recorder(output)
    with publisher_to(endpoint) as (session, publisher):
        flow = FlowControl(session, window=0)
        for seq in range(200):
            publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq * 5_000_000))
            if seq % 10 == 0:
                publisher.publish(topics.LEAP_GESTURE, gesture(seq // 10, START_NS + seq * 5_000_000))
        publisher.publish_bytes("eventlog/mystery", b'{"header":{"seq":0,"stamp_ns":1}}', "eventlog.Mystery")
        publisher.publish_bytes(topics.LASER_SAMPLE, b'{"header":{"seq":200}}', LaserSample.__schema__)
        flow.wait(222, timeout_s=STOP_TIMEOUT_S)
        code, stdout, stderr = stop_recorder(recorder, sig)
        flow.close()
    assert code == 0, stderr
    assert "Traceback" not in stdout + stderr
    table = _table(stdout)
    columns = table["topic"]
    counts = {topic: dict(zip(columns, row)) for topic, row in table.items() if topic != "topic"}
    assert counts[topics.LASER_SAMPLE]["messages"] == "200" and counts[topics.LASER_SAMPLE]["invalid"] == "1"
    assert counts[topics.LEAP_GESTURE]["messages"] == "20" and counts[topics.INVALID]["messages"] == "1"
    # a schema without a plugin here, with a valid header: kept as it came
    assert counts["eventlog/mystery"]["invalid"] == "0" and counts["eventlog/mystery"]["messages"] == "1"
    with LogReader(output) as reader:
        assert reader.indexed and not reader.contents.cut
        assert reader.summary.statistics.message_count == 222
        assert {"session", "recording"} <= {m.name for m in reader.contents.metadata}
    assert sequences(output)[topics.LASER_SAMPLE] == list(range(200))


def test_sigkill_leaves_a_file_that_recovers_all_but_at_most_the_last_second(cli, tmp_path: Path) -> None:
    output = tmp_path / "killed.mcap"
    recorder, endpoint = start_recorder(output)
    published: list[float] = []
    with publisher_to(endpoint) as (_, publisher):
        start = time.monotonic()
        for seq in range(250):  # 2.5 s at 100 Hz, at the pace of the stamps
            time.sleep(max(0.0, start + seq * 0.01 - time.monotonic()))
            publisher.publish_bytes(topics.LASER_SAMPLE, encode(laser(seq, START_NS + seq * 10_000_000)),
                                    LaserSample.__schema__)
            published.append(time.monotonic())
        killed_at = time.monotonic()
        stop_recorder(recorder, signal.SIGKILL)
    assert "damaged: the file is cut short" in cli("info", output).ok().flat
    cli("recover", output, "-o", tmp_path / "recovered.mcap").ok()
    kept = sequences(tmp_path / "recovered.mcap")[topics.LASER_SAMPLE]
    must_keep = sum(t < killed_at - 1.0 for t in published)
    assert kept == list(range(len(kept))) and must_keep <= len(kept) <= 250
    assert must_keep >= 140
    # the recorder died before its accounting: the recovered file says its losses are not known, not none
    assert "tail unknown" in cli("info", tmp_path / "recovered.mcap").ok().flat
    with LogReader(tmp_path / "recovered.mcap") as reader:
        assert reader.indexed and "session" in {m.name for m in reader.contents.metadata}


def test_record_refuses_an_existing_output_without_force(cli, tmp_path: Path) -> None:
    existing = tmp_path / "session.mcap"
    existing.write_bytes(b"yesterday's session")
    error = cli("record", "-o", existing, "--duration", "0.1").one_line_error()
    assert error == f"eventlog: {existing}: already exists (use --force to overwrite)"
    assert existing.read_bytes() == b"yesterday's session"


def test_a_second_recorder_on_the_same_file_is_refused_and_the_first_keeps_it_whole(cli, tmp_path: Path) -> None:
    """``--force`` replaces a finished file, not one another recorder is writing: that one would be emptied under
    it and both would report success over a corrupt file."""
    output = tmp_path / "same.mcap"
    first, endpoint = start_recorder(output)
    try:
        error = cli("record", "-o", output, "--force", "--duration", "0.5").one_line_error()
        assert error == f"eventlog: {output}: another writer has it open (a recorder writing it?)"
        with publisher_to(endpoint) as (_, publisher):
            for seq in range(20):
                publisher.publish(topics.LASER_SAMPLE, laser(seq, START_NS + seq * 1_000_000))
            time.sleep(1.5)  # flushed within a second
    finally:
        code, _, err = stop_recorder(first)
    assert code == 0, err
    with LogReader(output) as reader:
        assert [m.event.header.seq for m in reader.messages()] == list(range(20))

