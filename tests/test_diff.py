"""``eventlog diff``: counts, first difference, numeric tolerances, schema changes, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import msgspec

from eventlog.files.writer import LogWriter
from schemas import Header, LaserSample, TrialStart, topics
from tests.log_support import laser, stream, write_log


def test_identical_files_are_the_same(cli, tmp_path: Path) -> None:
    a = write_log(tmp_path / "a.mcap", stream(50, 10_000_000))
    b = write_log(tmp_path / "b.mcap", stream(50, 10_000_000))
    result = cli("diff", a, b)
    assert result.code == 0, result.stdout
    assert result.stdout.strip().endswith("same")


def test_a_changed_number_is_found_with_its_seq_and_field(cli, tmp_path: Path) -> None:
    events = stream(50, 10_000_000)
    changed = [(t, msgspec.structs.replace(e, range_m=e.range_m + 0.004)
                if t == topics.LASER_SAMPLE and e.header.seq >= 7 else e) for t, e in events]
    a, b = write_log(tmp_path / "a.mcap", events), write_log(tmp_path / "b.mcap", changed)

    result = cli("diff", a, b)
    assert result.code == 1
    assert "seq 7 range_m" in result.stdout and "43 differ" in result.stdout and "different" in result.stdout

    report = json.loads(cli("diff", a, b, "--json").stdout)
    laser_topic = next(t for t in report["topics"] if t["topic"] == topics.LASER_SAMPLE)
    assert laser_topic["first_difference"]["seq"] == 7 and laser_topic["first_difference"]["field"] == "range_m"
    assert abs(laser_topic["fields"]["range_m"]["max_abs"] - 0.004) < 1e-9
    assert next(t for t in report["topics"] if t["topic"] == topics.LEAP_GESTURE)["same"]

    assert cli("diff", a, b, "--atol", "0.005").code == 0
    assert cli("diff", a, b, "--atol", "0.001").code == 1
    assert cli("diff", a, b, "--rtol", "0.01").code == 0
    assert cli("diff", a, b, "--topics", topics.LEAP_GESTURE).code == 0


def test_counts_and_schema_changes_are_reported(cli, tmp_path: Path) -> None:
    a = write_log(tmp_path / "a.mcap", stream(30, 10_000_000))
    b = write_log(tmp_path / "b.mcap", stream(20, 10_000_000))
    report = json.loads(cli("diff", a, b, "--json").stdout)
    laser_topic = next(t for t in report["topics"] if t["topic"] == topics.LASER_SAMPLE)
    assert (laser_topic["count_a"], laser_topic["count_b"], laser_topic["same"]) == (30, 20, False)

    c = tmp_path / "c.mcap"
    with LogWriter(c) as writer:
        writer.write(topics.LASER_SAMPLE, TrialStart(header=Header(seq=0, stamp_ns=1), trial=0, scenario="laser"))
    d = write_log(tmp_path / "d.mcap", [(topics.LASER_SAMPLE, laser(0, 1))])
    result = cli("diff", c, d)
    assert result.code == 1 and "schema changed" in result.stdout


def test_bad_input_exits_2_with_one_line(cli, tmp_path: Path) -> None:
    a = write_log(tmp_path / "a.mcap", stream(5, 10_000_000))
    assert "no such file" in cli("diff", a, tmp_path / "missing.mcap").one_line_error()
    assert "matches" in cli("diff", a, a, "--topics", "eventlog/nothing").one_line_error()
    (tmp_path / "text.mcap").write_text("not a log")
    assert "not an MCAP file" in cli("diff", a, tmp_path / "text.mcap").one_line_error()


def test_same_value_samples_differ_only_in_time(cli, tmp_path: Path) -> None:
    base = LaserSample(header=Header(seq=0, stamp_ns=100), pan_rad=0.0, tilt_rad=0.0, range_m=1.0)
    a = write_log(tmp_path / "a.mcap", [(topics.LASER_SAMPLE, base)])
    moved = msgspec.structs.replace(base, header=Header(seq=0, stamp_ns=200))
    b = write_log(tmp_path / "b.mcap", [(topics.LASER_SAMPLE, moved)])
    report = json.loads(cli("diff", a, b, "--json").stdout)
    assert report["topics"][0]["first_difference"]["field"] == "log_time"


def test_thousands_of_topics_are_compared_in_one_pass(tmp_path: Path) -> None:
    from eventlog.runtime.diff import diff_logs

    count = 4000  # one pass per topic made this take minutes
    with LogWriter(tmp_path / "a.mcap") as a, LogWriter(tmp_path / "b.mcap") as b:
        for i in range(count):
            sample = LaserSample(header=Header(seq=0, stamp_ns=i * 1000, frame_id="laser"), pan_rad=0.0,
                                 tilt_rad=0.0, range_m=1.0)
            a.write(f"eventlog/many/{i}", sample)
            b.write(f"eventlog/many/{i}", msgspec.structs.replace(sample, range_m=1.0 + (i == 17)))
    diffs = diff_logs(tmp_path / "a.mcap", tmp_path / "b.mcap")
    assert len(diffs) == count and all(d.count_a == d.count_b == 1 for d in diffs)
    assert [d.topic for d in diffs if d.differing] == ["eventlog/many/17"]
