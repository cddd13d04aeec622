"""filter, merge and convert: the messages asked for, in log-time order, with every metadata record and attachment."""

from __future__ import annotations

import json
from pathlib import Path

from eventlog.files.info import describe
from eventlog.files.reader import LogReader
from eventlog.files.writer import RECORDING_METADATA, LogWriter
from schemas import topics
from tests.log_support import START_NS, laser, stream
from tests.test_play_record_roundtrip import _channels, _foreign_log

EVENTS = stream(100, 10_000_000)


def _log(path: Path, events=EVENTS, name: str = "a") -> Path:
    with LogWriter(path) as writer:
        writer.metadata("session", {"scenario": name})
        for topic, event in events:
            writer.write(topic, event)
        writer.attachment(f"{name}.txt", b"notes " + name.encode(), "text/plain", START_NS)
    return path


def _read(path: Path) -> tuple[list[tuple[str, int, bytes]], list[tuple[str, dict]], list[tuple[str, bytes]], dict]:
    with LogReader(path) as reader:
        messages = [(m.topic, m.log_time, m.data) for m in reader.messages(raw=True)]
        contents = reader.contents
        return (messages, [(m.name, dict(m.metadata)) for m in contents.metadata],
                [(a.name, a.data) for a in contents.attachments], contents.chunk_compression)


def test_filter_keeps_the_topics_and_window_asked_for_and_all_metadata(cli, tmp_path: Path) -> None:
    source = _log(tmp_path / "in.mcap")
    result = cli("filter", source, "-o", tmp_path / "out.mcap", "--topics", topics.LASER_SAMPLE, "--start", "0.2",
                 "--end", "0.5").ok()
    messages, metadata, attachments, _ = _read(tmp_path / "out.mcap")
    expected = [(t, e.header.stamp_ns) for t, e in EVENTS if t == topics.LASER_SAMPLE
                and START_NS + 200_000_000 <= e.header.stamp_ns < START_NS + 500_000_000]
    assert [(t, lt) for t, lt, _ in messages] == expected and len(expected) == 30
    assert metadata == [("session", {"scenario": "a"})] and attachments == [("a.txt", b"notes a")]
    assert result.flat == (f"kept 30 of 110 messages on 1 topics, 1 schemas, 1 metadata, 1 attachments into "
                           f"{tmp_path / 'out.mcap'}")


def test_merge_interleaves_in_log_time_and_stores_each_schema_once(cli, tmp_path: Path) -> None:
    a = _log(tmp_path / "a.mcap", [(topics.LASER_SAMPLE, laser(i, START_NS + 2 * i)) for i in range(50)], "a")
    b = _log(tmp_path / "b.mcap", [(topics.LASER_SAMPLE, laser(i, START_NS + 2 * i + 1)) for i in range(50)], "b")
    result = cli("merge", a, b, "-o", tmp_path / "ab.mcap").ok()
    messages, metadata, attachments, _ = _read(tmp_path / "ab.mcap")
    assert [lt for _, lt, _ in messages] == [START_NS + i for i in range(100)]
    assert metadata == [("session", {"scenario": "a"}), ("session", {"scenario": "b"})]
    assert attachments == [("a.txt", b"notes a"), ("b.txt", b"notes b")]
    with LogReader(tmp_path / "ab.mcap") as reader:
        assert len(reader.contents.schemas) == 1 and len(reader.contents.channels) == 1
    assert "kept 100 of 100 messages on 1 topics, 1 schemas, 2 metadata, 2 attachments" in result.flat


def test_convert_changes_compression_and_chunks_and_nothing_else(cli, tmp_path: Path) -> None:
    source = _log(tmp_path / "in.mcap")
    cli("convert", source, "-o", tmp_path / "lz4.mcap", "--compression", "lz4", "--chunk-bytes", "2048").ok()
    before, after = _read(source), _read(tmp_path / "lz4.mcap")
    assert after[:3] == before[:3] and set(after[3]) == {"lz4"} and sum(after[3].values()) > sum(before[3].values())


def test_a_foreign_file_converts_with_its_encodings_and_schemas(cli, tmp_path: Path) -> None:
    source = _foreign_log(tmp_path / "foreign.mcap")
    cli("convert", source, "-o", tmp_path / "plain.mcap", "--compression", "none").ok()
    assert _channels(tmp_path / "plain.mcap") == _channels(source)
    assert _read(tmp_path / "plain.mcap")[1] == _read(source)[1]


def test_bad_rewrites_are_one_line_errors(cli, tmp_path: Path) -> None:
    source = _log(tmp_path / "in.mcap")
    out = tmp_path / "out.mcap"
    assert "--end (0.1 s) must come after --start (0.2 s)" in \
        cli("filter", source, "-o", out, "--start", "0.2", "--end", "0.1").one_line_error()
    assert "no input has topic eventlog/nosuch" in \
        cli("filter", source, "-o", out, "--topics", "eventlog/nosuch").one_line_error()
    assert "--compression must be one of" in cli("convert", source, "-o", out, "--compression", "gz").one_line_error()
    assert "--start must be a finite number" in cli("filter", source, "-o", out, "--start", "nan").one_line_error()
    cli("filter", source, "-o", source, "--force").one_line_error()
    other = _log(tmp_path / "other.mcap", [(topics.LASER_SAMPLE, laser(0, START_NS))], "o")
    with LogWriter(tmp_path / "clash.mcap") as writer:
        writer.write_bytes(writer.channel(topics.LASER_SAMPLE, "eventlog.Other"), b"{}", START_NS, START_NS, 0)
    assert f"topic {topics.LASER_SAMPLE} is written as eventlog.LaserSample (json) and eventlog.Other" in \
        cli("merge", other, tmp_path / "clash.mcap", "-o", out).one_line_error()
    assert not out.exists() and _read(source)[0]


def test_merge_refuses_the_same_input_twice_by_path_or_link(cli, tmp_path: Path) -> None:
    source = _log(tmp_path / "in.mcap")
    (tmp_path / "link.mcap").symlink_to(source)
    (tmp_path / "hard.mcap").hardlink_to(source)
    out = tmp_path / "out.mcap"
    assert f"{source}: given twice; merging it would duplicate every message" in \
        cli("merge", source, source, "-o", out).one_line_error()
    for alias in ("link.mcap", "hard.mcap"):
        assert f"(as {source}, the same file)" in cli("merge", source, tmp_path / alias, "-o", out).one_line_error()
    assert not out.exists()


def test_info_of_a_merged_file_sums_every_input_s_losses(cli, tmp_path: Path) -> None:
    """A merged file keeps each input's ``recording`` record (the split parts of one session, or two sessions):
    ``info`` counts the losses of all of them, not the first one's."""
    def recorded(path: Path, offset: int, gaps: int, dropped: int) -> Path:
        with LogWriter(path) as writer:
            account = {"schema": "eventlog.LaserSample", "gaps": gaps, "dropped": dropped, "tail_known": True}
            writer.metadata(RECORDING_METADATA, {topics.LASER_SAMPLE: json.dumps(account)})
            for i in range(10):
                writer.write(topics.LASER_SAMPLE, laser(i, START_NS + 2 * i + offset))
        return path

    a, b = recorded(tmp_path / "a.mcap", 0, 4, 0), recorded(tmp_path / "b.mcap", 1, 1, 2)
    cli("merge", a, b, "-o", tmp_path / "ab.mcap").ok()
    (topic,) = describe(tmp_path / "ab.mcap")["topics"]
    assert topic["losses"] == {"gaps": 5, "dropped": 2} and topic["tail_known"] is True


def test_filter_by_topic_keeps_the_accounts_of_the_topics_it_keeps(cli, tmp_path: Path) -> None:
    """A topic filtered out takes its loss account with it: ``info`` of the output lists no topic it lacks."""
    with LogWriter(tmp_path / "in.mcap") as writer:
        writer.metadata(RECORDING_METADATA, {topics.LASER_SAMPLE: json.dumps({"gaps": 3}),
                                             topics.LEAP_GESTURE: json.dumps({"gaps": 7})})
        for topic, event in EVENTS:
            writer.write(topic, event)
    cli("filter", tmp_path / "in.mcap", "-o", tmp_path / "out.mcap", "--topics", topics.LASER_SAMPLE).ok()
    assert {t["topic"]: t["losses"] for t in describe(tmp_path / "out.mcap")["topics"]} == {
        topics.LASER_SAMPLE: {"gaps": 3}}
