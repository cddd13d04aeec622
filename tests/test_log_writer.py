"""The MCAP files LogWriter makes: JSON messages, jsonschema schemas, zstd chunks, every index, a summary."""

from __future__ import annotations

from pathlib import Path

import msgspec
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Footer, MessageIndex, SummaryOffset
from mcap.stream_reader import StreamReader

from eventlog import __version__
from eventlog.files.writer import CHUNK_SPAN_NS, LogWriter
from schemas import LaserSample, LeapGesture, topics
from tests.log_support import stream

PERIOD_NS = 10_000_000


def _log(path: Path, seconds: float = 3.5) -> Path:
    with LogWriter(path) as writer:
        for topic, event in stream(int(seconds * 1e9 / PERIOD_NS), PERIOD_NS):
            writer.write(topic, event, publish_time=event.header.stamp_ns + 7)
        writer.metadata("session", {"scenario": "test", "seed": "3"})
        writer.attachment("notes.txt", b"hello", "text/plain", log_time=5, create_time=4)
    return path


def test_the_file_has_json_messages_jsonschema_zstd_chunks_every_index_and_a_summary(tmp_path: Path) -> None:
    path = _log(tmp_path / "log.mcap")
    with open(path, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == "eventlog" and header.library == f"eventlog {__version__}"
        assert {c.topic: c.message_encoding for c in summary.channels.values()} == {
            topics.LASER_SAMPLE: "json", topics.LEAP_GESTURE: "json"}
        assert {s.name: s.encoding for s in summary.schemas.values()} == {
            LaserSample.__schema__: "jsonschema", LeapGesture.__schema__: "jsonschema"}
        stats = summary.statistics
        assert stats.message_count == 350 + 35 and stats.chunk_count == len(summary.chunk_indexes) >= 4
        by_topic = {summary.channels[c].topic: n for c, n in stats.channel_message_counts.items()}
        assert by_topic == {topics.LASER_SAMPLE: 350, topics.LEAP_GESTURE: 35}
        assert {i.compression for i in summary.chunk_indexes} == {"zstd"}
        for index in summary.chunk_indexes:
            assert index.compressed_size < index.uncompressed_size
            assert set(index.message_index_offsets) == set(summary.channels)
        assert [m.name for m in summary.metadata_indexes] == ["session"]
        assert [(a.name, a.log_time, a.create_time) for a in summary.attachment_indexes] == [("notes.txt", 5, 4)]
        f.seek(0)
        records = list(StreamReader(f, emit_chunks=True).records)
    footer = records[-1]
    assert isinstance(footer, Footer) and footer.summary_start > 0 and footer.summary_offset_start > 0
    grouped = {r.group_opcode for r in records if isinstance(r, SummaryOffset)}
    assert {Opcode.SCHEMA, Opcode.CHANNEL, Opcode.STATISTICS, Opcode.CHUNK_INDEX, Opcode.METADATA_INDEX,
            Opcode.ATTACHMENT_INDEX} <= grouped
    assert sum(isinstance(r, MessageIndex) for r in records) == 2 * len(summary.chunk_indexes)


def test_a_chunk_is_closed_at_least_every_second_of_log_time(tmp_path: Path) -> None:
    path = _log(tmp_path / "log.mcap", seconds=6)
    with open(path, "rb") as f:
        indexes = make_reader(f).get_summary().chunk_indexes
    assert len(indexes) >= 6
    assert all(i.message_end_time - i.message_start_time < CHUNK_SPAN_NS <= 1_000_000_000 for i in indexes)


def test_log_time_is_the_header_stamp_and_sequence_the_header_seq(tmp_path: Path) -> None:
    path = _log(tmp_path / "log.mcap", seconds=0.5)
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            event = LaserSample if channel.topic == topics.LASER_SAMPLE else LeapGesture
            header = msgspec.json.decode(message.data, type=event).header
            assert (message.log_time, message.publish_time, message.sequence) == (
                header.stamp_ns, header.stamp_ns + 7, header.seq)


def test_the_same_events_give_the_same_bytes(tmp_path: Path) -> None:
    assert _log(tmp_path / "a.mcap").read_bytes() == _log(tmp_path / "b.mcap").read_bytes()
