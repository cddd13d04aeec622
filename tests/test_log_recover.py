"""Recover: a cut log becomes a whole, indexed one with every complete message, metadata and attachment."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter
from schemas import topics
from tests.log_support import sequences, stream


def _log(path: Path) -> Path:
    with LogWriter(path) as writer:
        writer.metadata("session", {"scenario": "test", "seed": "1"})
        writer.attachment("calibration.yaml", b"fx: 589", "application/yaml", log_time=3, create_time=2)
        for topic, event in stream(400, 10_000_000):
            writer.write(topic, event)
    return path


@pytest.fixture
def cut(tmp_path: Path) -> tuple[Path, Path]:
    whole = _log(tmp_path / "whole.mcap")
    with LogReader(whole) as reader:
        third = reader.summary.chunk_indexes[2]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole.read_bytes()[:third.chunk_start_offset + 10])
    return whole, cut


def test_recover_keeps_every_message_before_the_cut_with_metadata_and_attachments(cli, cut, tmp_path: Path) -> None:
    whole, damaged = cut
    result = cli("recover", damaged, "-o", tmp_path / "recovered.mcap").ok()
    kept = sequences(damaged, partial=True)
    assert f"recovered {sum(map(len, kept.values()))} messages on 2 topics, 1 metadata, 1 attachments" in result.flat
    assert "(the file is cut short (its writer did not finish it))" in result.flat
    with LogReader(tmp_path / "recovered.mcap") as reader:
        assert reader.indexed and not reader.contents.cut
        recovered = [(m.topic, m.event) for m in reader.messages()]
        unknown = json.dumps({"tail_known": False})  # cut before any accounting: its losses are not known
        assert [(m.name, dict(m.metadata)) for m in reader.contents.metadata] == [
            ("session", {"scenario": "test", "seed": "1"}),
            ("recording", {topics.LASER_SAMPLE: unknown, topics.LEAP_GESTURE: unknown})]
        [attachment] = reader.contents.attachments
        assert (attachment.name, attachment.data, attachment.media_type, attachment.log_time,
                attachment.create_time) == ("calibration.yaml", b"fx: 589", "application/yaml", 3, 2)
    with LogReader(whole) as reader:
        first = [(m.topic, m.event) for m in reader.messages()][:len(recovered)]
    assert recovered == first and 200 <= len(recovered) < 440
    assert all(seqs == list(range(len(seqs))) for seqs in kept.values())


def test_recovering_a_whole_file_copies_it_all(cli, tmp_path: Path) -> None:
    whole = _log(tmp_path / "whole.mcap")
    result = cli("recover", whole, "-o", tmp_path / "copy.mcap").ok()
    assert "recovered 440 messages" in result.flat and "(input was whole)" in result.flat
    assert sequences(tmp_path / "copy.mcap") == sequences(whole)
    assert len(sequences(whole)[topics.LEAP_GESTURE]) == 40


def test_recover_refuses_an_existing_output_unless_forced_and_leaves_no_partial_file(cli, cut, tmp_path: Path) -> None:
    _, damaged = cut
    existing = tmp_path / "existing.mcap"
    existing.write_bytes(b"precious")
    assert "already exists (use --force to overwrite)" in cli("recover", damaged, "-o", existing).one_line_error()
    assert existing.read_bytes() == b"precious"
    cli("recover", damaged, "-o", existing, "--force").ok()
    assert sequences(existing) == sequences(damaged, partial=True)
    cli("recover", tmp_path / "missing.mcap", "-o", tmp_path / "never.mcap").one_line_error()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cut.mcap", "existing.mcap", "whole.mcap"]
