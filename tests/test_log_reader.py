"""LogReader: typed events in (log_time, topic, seq) order, filters, raw mode, foreign channels, bad files."""

from __future__ import annotations

import os
import random
import threading
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eventlog.errors import EventlogError
from eventlog.files.codec import encode
from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter
from schemas import LaserButton, LaserSample, LeapGesture, topics
from tests.log_support import START_NS, button, gesture, laser, sequences, stream, write_log

MAKERS = {topics.LASER_SAMPLE: laser, topics.LEAP_GESTURE: gesture, topics.LASER_BUTTON: button}
TYPES = {topics.LASER_SAMPLE: LaserSample, topics.LEAP_GESTURE: LeapGesture, topics.LASER_BUTTON: LaserButton}


def _order(topic: str, event) -> tuple[int, str, int]:
    return event.header.stamp_ns, topic, event.header.seq


def _shuffled_events(stamps: list[int], seed: int) -> list[tuple[str, object]]:
    """Events on three topics with many equal stamps, in a shuffled (not log-time) order."""
    rng = random.Random(seed)
    seqs = dict.fromkeys(MAKERS, 0)
    events = []
    for stamp in stamps:
        topic = rng.choice(list(MAKERS))
        events.append((topic, MAKERS[topic](seqs[topic], START_NS + stamp)))
        seqs[topic] += 1
    rng.shuffle(events)
    return events


def _cut_summary(path: Path) -> Path:
    """The same log without its summary and footer, so it has to be read by scanning."""
    with LogReader(path) as reader:
        start = reader.summary.chunk_indexes[-1].chunk_start_offset + reader.summary.chunk_indexes[-1].chunk_length
    cut = path.with_name(f"cut-{path.name}")
    cut.write_bytes(path.read_bytes()[:start + 200])
    return cut


@settings(max_examples=25, deadline=None)
@given(stamps=st.lists(st.integers(0, 4).map(lambda s: s * 400_000_000), min_size=1, max_size=60),
       seed=st.integers(0, 2**16), chunk_bytes=st.sampled_from([200, 4096]))
def test_messages_come_in_log_time_order_ties_by_topic_then_seq(tmp_path_factory, stamps, seed, chunk_bytes) -> None:
    path = tmp_path_factory.mktemp("order") / "log.mcap"
    events = _shuffled_events(stamps, seed)
    with LogWriter(path, chunk_bytes=chunk_bytes) as writer:
        for topic, event in events:
            writer.write(topic, event)
    expected = sorted(events, key=lambda e: _order(*e))
    with LogReader(path) as reader:
        assert reader.indexed
        assert [(m.topic, m.event) for m in reader.messages()] == expected
    with LogReader(_cut_summary(path), partial=True) as reader:
        assert not reader.indexed
        assert [(m.topic, m.event) for m in reader.messages()] == expected


@pytest.fixture
def log(tmp_path: Path) -> tuple[Path, list]:
    events = stream(100, 10_000_000)
    return write_log(tmp_path / "log.mcap", events), events


def test_typed_events_equal_what_was_written(log) -> None:
    path, events = log
    with LogReader(path) as reader:
        read = list(reader.messages())
        assert list(reader.events()) == [(m.topic, m.event) for m in read]
    assert [(m.topic, m.event) for m in read] == sorted(events, key=lambda e: _order(*e))
    for m in read:
        assert type(m.event) is TYPES[m.topic] and m.schema == TYPES[m.topic].__schema__
        assert (m.log_time, m.sequence, m.encoding) == (m.event.header.stamp_ns, m.event.header.seq, "json")


def test_topic_and_time_range_filters(log) -> None:
    path, events = log
    start, end = START_NS + 250_000_000, START_NS + 600_000_000
    with LogReader(path) as reader:
        only = [m.event for m in reader.messages([topics.LEAP_GESTURE])]
        window = [(m.topic, m.event) for m in reader.messages(start_ns=start, end_ns=end)]
        both = [m.event for m in reader.messages([topics.LASER_SAMPLE], start_ns=start, end_ns=end)]
        assert list(reader.messages(["eventlog/nothing"])) == []
    assert only == [e for t, e in events if t == topics.LEAP_GESTURE] and len(only) == 10
    assert window == sorted([(t, e) for t, e in events if start <= e.header.stamp_ns < end], key=lambda e: _order(*e))
    assert min(e.header.stamp_ns for _, e in window) == start and max(e.header.stamp_ns for _, e in window) < end
    assert both == [e for t, e in window if t == topics.LASER_SAMPLE] and len(both) == 35


def test_raw_mode_gives_the_bytes_without_decoding(log) -> None:
    path, events = log
    with LogReader(path) as reader:
        raw = list(reader.messages(raw=True))
    assert [m.data for m in raw] == [encode(e) for _, e in sorted(events, key=lambda e: _order(*e))]
    assert all(m.event is None for m in raw)


def test_channels_of_unknown_schemas_read_as_plain_data_and_foreign_encodings_raw(tmp_path: Path) -> None:
    path = tmp_path / "foreign.mcap"
    with LogWriter(path) as writer:
        unknown = writer.channel("other/thing", "other.Thing", schema_data=b'{"type":"object"}')
        schemaless = writer.channel("other/plain", "")
        cbor = writer.channel("other/cbor", "other.Cbor", schema_encoding="cddl", schema_data=b"thing = {}",
                              message_encoding="cbor")
        writer.write_bytes(unknown, b'{"a":1,"b":[true,null]}', 10, 11, 0)
        writer.write_bytes(schemaless, b'"just a string"', 20, 21, 0)
        writer.write_bytes(cbor, b"\xa1\x61a\x01", 30, 31, 0)
        writer.write(topics.LASER_SAMPLE, laser(0, 40))
    with LogReader(path) as reader:
        read = {m.topic: m for m in reader.messages()}
        schemas = {s.name: s for s in reader.contents.schemas.values()}
    assert read["other/thing"].event == {"a": 1, "b": [True, None]} and read["other/thing"].schema == "other.Thing"
    assert read["other/plain"].event == "just a string" and read["other/plain"].schema == ""
    assert read["other/cbor"].event is None and read["other/cbor"].data == b"\xa1\x61a\x01"
    assert read["other/cbor"].encoding == "cbor"
    assert read[topics.LASER_SAMPLE].event == laser(0, 40)
    assert (schemas["other.Cbor"].encoding, schemas["other.Cbor"].data) == ("cddl", b"thing = {}")


def test_a_payload_that_does_not_match_its_schema_is_a_one_line_error_typed_and_fine_raw(tmp_path: Path) -> None:
    path = tmp_path / "bad.mcap"
    with LogWriter(path) as writer:
        writer.write(topics.LASER_SAMPLE, laser(0, 5))
        writer.write_bytes(writer.channel(topics.LASER_SAMPLE, LaserSample.__schema__),
                           b'{"header":{"seq":1,"stamp_ns":6},"pan_rad":"left"}', 6, 6, 1)
    with LogReader(path) as reader:
        assert [m.sequence for m in reader.messages(raw=True)] == [0, 1]
        with pytest.raises(EventlogError, match="message 1 on eventlog/laser/sample does not match schema "
                                                "eventlog.LaserSample") as e:
            list(reader.messages())
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("content, reason", [
    (None, "no such file"),
    (b"", "not an MCAP file"),
    (b"PK\x03\x04 a zip archive, not a log", "not an MCAP file"),
    (b"version https://git-lfs.github.com/spec/v1\noid sha256:00\nsize 190\n", "Git LFS pointer"),
])
def test_files_that_are_not_logs_are_refused_in_one_line(tmp_path: Path, content: bytes | None, reason: str) -> None:
    path = tmp_path / "input.mcap"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(EventlogError, match=reason) as e:
        LogReader(path, partial=True)
    assert "\n" not in str(e.value)
    with pytest.raises(EventlogError, match="is a directory"):
        LogReader(tmp_path)


def test_a_cut_file_is_refused_strictly_and_read_up_to_the_cut_partially(tmp_path: Path) -> None:
    path = write_log(tmp_path / "log.mcap", stream(300, 10_000_000))
    with LogReader(path) as reader:
        second = reader.summary.chunk_indexes[1]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:second.chunk_start_offset + second.chunk_length // 2])
    with LogReader(cut) as reader, pytest.raises(EventlogError, match="cut short.*eventlog recover"):
        list(reader.messages())
    kept = sequences(cut, partial=True)
    assert 0 < len(kept[topics.LASER_SAMPLE]) < 300
    assert all(seqs == list(range(len(seqs))) for seqs in kept.values())
    with LogReader(cut, partial=True) as reader:
        list(reader.messages())
        assert "cut short" in reader.contents.cut


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_any_cut_or_corruption_reads_a_clean_prefix_or_fails_in_one_line(tmp_path_factory, data) -> None:
    directory = tmp_path_factory.mktemp("damage")
    whole = write_log(directory / "whole.mcap", stream(40, 50_000_000)).read_bytes()
    damaged = bytearray(whole[:data.draw(st.integers(0, len(whole)), label="cut")])
    flips = data.draw(st.lists(st.integers(0, max(0, len(damaged) - 1)), max_size=3), label="flips")
    for at in flips:
        if damaged:
            damaged[at] ^= 0xFF
    path = directory / "damaged.mcap"
    path.write_bytes(bytes(damaged))
    for partial in (True, False):
        try:
            with LogReader(path, partial=partial) as reader:
                read = list(reader.messages(raw=True))
                assert reader.contents is not None
        except EventlogError as e:
            assert "\n" not in str(e)
            continue
        if not flips:
            by_topic: dict[str, list[int]] = {}
            for m in read:
                by_topic.setdefault(m.topic, []).append(m.sequence)
            assert all(seqs == list(range(len(seqs))) for seqs in by_topic.values())


def test_threads_reading_at_once_each_get_the_whole_log(tmp_path: Path) -> None:
    """zstd's contexts and a file's position serve one caller at a time: readers in several threads, of the file
    and of one LogReader shared by all, each get every message."""
    events = stream(4000, 1_000_000)
    with LogWriter(tmp_path / "log.mcap", chunk_bytes=8 * 1024) as writer:
        for topic, event in events:
            writer.write(topic, event)
    with LogReader(tmp_path / "log.mcap") as reader:
        expected = list(reader.events())
    assert len(expected) == len(events)
    results: list[object] = []
    shared = LogReader(tmp_path / "log.mcap", partial=True)

    def read() -> None:
        try:
            for _ in range(3):
                with LogReader(tmp_path / "log.mcap") as reader:
                    results.append(list(reader.events()) == expected)
                results.append(list(shared.events()) == expected)
        except EventlogError as e:
            results.append(str(e))

    threads = [threading.Thread(target=read) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert results == [True] * 24
    assert shared.contents.cut == ""
    shared.close()
    with pytest.raises(EventlogError, match="the log is closed"):
        list(shared.events())


def test_a_log_refused_on_opening_leaves_no_file_open(tmp_path: Path) -> None:
    path = write_log(tmp_path / "log.mcap", stream(50, 10_000_000))
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:-40])
    before = len(os.listdir("/proc/self/fd"))
    for _ in range(20):
        with pytest.raises(EventlogError):
            list(LogReader(cut).events())
    assert len(os.listdir("/proc/self/fd")) == before
