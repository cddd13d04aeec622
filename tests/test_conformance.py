"""Every eventlog verb that reads a file, on every file of the MCAP conformance suite.

The suite's files come from another writer, with a message encoding (``a``) and a schema encoding
(``c``) eventlog does not know: each verb must list them with the counts of the suite's listing,
show what it cannot decode raw, keep everything it copies, and never crash.
"""

from __future__ import annotations

import json
import re
from collections import Counter
from pathlib import Path

import pytest
from mcap.records import Attachment, Channel, Message, MessageIndex, Metadata, Schema
from mcap.stream_reader import StreamReader

from eventlog.bus.session import free_endpoint
from eventlog.files.reader import LogReader
from tests import conformance
from tests.conformance import Case

CASES = conformance.cases()
FAMILIES = {"NoData": 6, "OneAttachment": 14, "OneMessage": 154, "OneMetadata": 14}
by_name = pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])


def _expected_messages(case: Case) -> list[tuple[str, int, int, int, bytes]]:
    topic_of = {c.id: c.topic for c in case.of_type(Channel)}
    return sorted((topic_of[m.channel_id], m.log_time, m.publish_time, m.sequence, m.data)
                  for m in case.of_type(Message))


def _messages(path: Path, raw: bool) -> list[tuple[str, int, int, int, bytes]]:
    with LogReader(path) as reader:
        read = list(reader.messages(raw=raw))
    assert all(m.event is None and m.encoding == "a" and m.schema == "Example" for m in read)
    return [(m.topic, m.log_time, m.publish_time, m.sequence, m.data) for m in read]


def _check_contents(case: Case, path: Path) -> None:
    """Schemas, channels, metadata and attachments of ``path`` are those the case lists."""
    with LogReader(path) as reader:
        contents = reader.contents
    assert {(s.name, s.encoding, s.data) for s in contents.schemas.values()} == {
        (s.name, s.encoding, s.data) for s in case.of_type(Schema)}
    assert {(c.topic, c.message_encoding, tuple(c.metadata.items())) for c in contents.channels.values()} == {
        (c.topic, c.message_encoding, tuple(c.metadata.items())) for c in case.of_type(Channel)}
    assert [(m.name, m.metadata) for m in contents.metadata] == [(m.name, m.metadata) for m in case.of_type(Metadata)]
    assert [(a.name, a.media_type, a.data, a.log_time, a.create_time) for a in contents.attachments] == [
        (a.name, a.media_type, a.data, a.log_time, a.create_time) for a in case.of_type(Attachment)]


def _require(verb: str, verbs: frozenset[str]) -> None:
    """Every reading verb must handle these files: one that is not registered fails the test."""
    assert verb in verbs, f"`eventlog {verb}` is not registered in eventlog.cli.app"


def test_the_suite_is_all_there() -> None:
    assert Counter(c.listing.parent.name for c in CASES) == FAMILIES
    assert all(c.mcap.exists() for c in CASES)


@by_name
def test_the_vendored_file_holds_the_records_its_listing_gives(case: Case) -> None:
    with open(case.mcap, "rb") as f:
        found = [r for r in StreamReader(f).records if not isinstance(r, MessageIndex)]
    assert found == list(case.records)


@by_name
def test_reader_yields_every_message_raw_typed_or_not(case: Case) -> None:
    path = case.mcap
    expected = _expected_messages(case)
    assert _messages(path, raw=False) == expected
    assert _messages(path, raw=True) == expected
    _check_contents(case, path)


@by_name
def test_info_lists_the_counts_and_the_foreign_encodings(case: Case, cli) -> None:
    result = cli("info", case.mcap).ok()
    lines = result.stdout.splitlines()
    assert f"{sum(case.topics.values())} messages over 0.000 s" in lines[0]
    rows = [[cell.strip() for cell in line.split("│")[1:-1]] for line in lines if line.startswith("│")]
    assert rows == [[topic, "Example", "a/c", str(n), "", ""] for topic, n in sorted(case.topics.items())]
    for m in case.of_type(Metadata):
        assert f"{m.name}: " + ", ".join(f"{k}={v}" for k, v in m.metadata.items()) in lines
    for a in case.of_type(Attachment):
        assert f"attachment {a.name} ({a.media_type}, {len(a.data)} B)" in lines


@by_name
def test_info_json_lists_the_counts_and_the_foreign_encodings(case: Case, cli) -> None:
    result = cli("info", "--json", case.mcap).ok()
    info = json.loads(result.stdout)
    times = [m[1] for m in _expected_messages(case)]
    assert (info["messages"], info["start_ns"], info["end_ns"]) == (len(times), min(times, default=0),
                                                                    max(times, default=0))
    assert info["topics"] == [{"topic": topic, "schema": "Example", "schema_encoding": "c", "message_encoding": "a",
                               "messages": n, "rate_hz": None, "losses": {}, "plugin": "", "tail_known": None}
                              for topic, n in sorted(case.topics.items())]
    assert info["metadata"] == {m.name: m.metadata for m in case.of_type(Metadata)}
    assert info["attachments"] == [{"name": a.name, "media_type": a.media_type, "bytes": len(a.data)}
                                   for a in case.of_type(Attachment)]
    assert info["cut"] == "" and info["indexed"] == ("chx" in case.features)
    assert info["chunks"] == ({"none": 1} if "ch" in case.features else {})


@by_name
def test_recover_copies_everything_it_lists(case: Case, cli, tmp_path: Path) -> None:
    output = tmp_path / "recovered.mcap"
    result = cli("recover", case.mcap, "-o", output).ok()
    assert (f"recovered {sum(case.topics.values())} messages on {len(case.topics)} topics, "
            f"{len(case.of_type(Metadata))} metadata, {len(case.of_type(Attachment))} attachments") in result.flat
    assert "(input was whole)" in result.flat
    assert _messages(output, raw=True) == _expected_messages(case)
    _check_contents(case, output)


@by_name
def test_replay_derives_nothing_from_foreign_channels(case: Case, cli, verbs, tmp_path: Path) -> None:
    _require("replay", verbs)
    output = tmp_path / "results.mcap"
    result = cli("replay", case.mcap, "-o", output).ok()
    assert "0 derived" in result.flat
    with LogReader(output) as reader:
        assert list(reader.messages()) == []


@by_name
def test_diff_of_a_file_with_itself_is_the_same(case: Case, cli, verbs) -> None:
    _require("diff", verbs)
    path = case.mcap
    result = cli("diff", path, path, "--json").ok()
    report = json.loads(result.stdout)
    assert report["same"]
    assert {t["topic"]: (t["count_a"], t["count_b"]) for t in report["topics"]} == {
        topic: (n, n) for topic, n in case.topics.items()}


@by_name
def test_view_writes_a_rerun_recording(case: Case, cli, verbs, tmp_path: Path) -> None:
    _require("view", verbs)
    output = tmp_path / "view.rrd"
    cli("view", case.mcap, "-o", output).ok()
    assert output.stat().st_size > 0


@by_name
def test_play_publishes_every_message(case: Case, cli, verbs) -> None:
    _require("play", verbs)
    path = case.mcap
    result = cli("play", path, "--rate", "0", "--listen", free_endpoint()).ok()
    said = " ".join(result.stderr.split())  # after a warning that no subscriber listens, if none does
    assert said.endswith(f"published {sum(case.topics.values())} messages from {path}")


def test_nothing_under_tests_reads_outside_the_repository() -> None:
    tests = Path(__file__).resolve().parent
    pattern = re.compile(r"\.\./shared|[\"']shared[\"']")
    assert [p.name for p in tests.rglob("*.py") if pattern.search(p.read_text())] == []
