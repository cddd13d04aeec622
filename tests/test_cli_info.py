"""``eventlog info``: duration, topics with counts and rates, schemas, chunks, metadata and attachments."""

from __future__ import annotations

import json
from pathlib import Path

from eventlog.files.writer import LogWriter
from schemas import Header, LaserSample, LeapGesture, Vector3, topics
from tests.log_support import START_NS, stream


def _log(path: Path) -> Path:
    with LogWriter(path) as writer:
        writer.metadata("session", {"scenario": "teach", "seed": "4"})
        for topic, event in stream(301, 10_000_000):  # 3 s: laser at 100 Hz, gestures at 10 Hz
            writer.write(topic, event)
        writer.attachment("model.json", b"{}", "application/json")
    return path


def test_info_json_describes_the_log(cli, tmp_path: Path) -> None:
    path = _log(tmp_path / "log.mcap")
    info = json.loads(cli("info", "--json", path).ok().stdout)
    assert (info["messages"], info["start_ns"], info["end_ns"]) == (301 + 31, START_NS, START_NS + 3_000_000_000)
    assert info["duration_s"] == 3.0 and info["indexed"] and info["cut"] == ""
    assert info["size_bytes"] == path.stat().st_size
    assert list(info["chunks"]) == ["zstd"] and info["chunks"]["zstd"] >= 3
    assert info["topics"] == [
        {"topic": topics.LASER_SAMPLE, "schema": LaserSample.__schema__, "schema_encoding": "jsonschema",
         "message_encoding": "json", "messages": 301, "rate_hz": 100.0, "losses": {}, "plugin": "", "tail_known": None},
        {"topic": topics.LEAP_GESTURE, "schema": LeapGesture.__schema__, "schema_encoding": "jsonschema",
         "message_encoding": "json", "messages": 31, "rate_hz": 10.0, "losses": {}, "plugin": "", "tail_known": None}]
    assert info["metadata"] == {"session": {"scenario": "teach", "seed": "4"}}
    assert info["attachments"] == [{"name": "model.json", "media_type": "application/json", "bytes": 2}]


def test_info_prints_the_same_as_a_table(cli, tmp_path: Path) -> None:
    result = cli("info", _log(tmp_path / "log.mcap")).ok()
    assert "332 messages over 3.000 s" in result.flat and "zstd" in result.flat
    rows = [[cell.strip() for cell in line.split("│")[1:-1]] for line in result.stdout.splitlines()
            if line.startswith("│")]
    assert rows == [[topics.LASER_SAMPLE, LaserSample.__schema__, "json/jsonschema", "301", "100.0", ""],
                    [topics.LEAP_GESTURE, LeapGesture.__schema__, "json/jsonschema", "31", "10.0", ""]]
    assert "session: scenario=teach, seed=4" in result.stdout
    assert "attachment model.json (application/json, 2 B)" in result.stdout


def test_a_topic_s_rate_is_over_its_own_span(cli, tmp_path: Path) -> None:
    """A 500 Hz sensor that ran for the last second of a 5 s file is at 500 Hz, as ``ros2 topic hz`` and Foxglove
    say, not at a fifth of it (its span is read from the message indexes, no chunk decompressed)."""
    path = tmp_path / "late.mcap"
    with LogWriter(path, chunk_bytes=4096) as writer:
        for i in range(51):  # 10 Hz over 5 s
            writer.write(topics.LEAP_GESTURE, LeapGesture(header=Header(seq=i, stamp_ns=START_NS + i * 100_000_000),
                                                          kind="key_tap", finger=1, position=Vector3(0, 0, 0)))
        for i in range(501):  # 500 Hz over the last second
            writer.write(topics.LASER_SAMPLE, LaserSample(header=Header(seq=i, stamp_ns=START_NS + 4 * 10**9
                                                                       + i * 2_000_000),
                                                          pan_rad=0.0, tilt_rad=0.0, range_m=1.0))
    rates = {t["topic"]: t["rate_hz"] for t in json.loads(cli("info", "--json", path).ok().stdout)["topics"]}
    assert rates == {topics.LEAP_GESTURE: 10.0, topics.LASER_SAMPLE: 500.0}
