"""``eventlog diff --report junit|markdown -o FILE``: a test case per topic for CI, a table for a PR comment."""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree as ET

import msgspec
import pytest

from schemas import topics
from tests.log_support import stream, write_log


def _pair(tmp_path: Path) -> tuple[Path, Path]:
    events = stream(30, 10_000_000)
    changed = [(t, msgspec.structs.replace(e, range_m=9.0) if t == topics.LASER_SAMPLE and e.header.seq == 4 else e)
               for t, e in events]
    return write_log(tmp_path / "a.mcap", events), write_log(tmp_path / "b.mcap", changed)


def test_junit_has_one_case_per_topic_and_a_failure_where_it_differs(cli, tmp_path: Path) -> None:
    a, b = _pair(tmp_path)
    result = cli("diff", a, b, "--report", "junit", "-o", tmp_path / "diff.xml")
    assert result.code == 1
    suite = ET.parse(tmp_path / "diff.xml").getroot().find("testsuite")
    assert suite is not None and suite.get("tests") == "2" and suite.get("failures") == "1"
    cases = {c.get("name"): c for c in suite.iter("testcase")}
    assert set(cases) == {topics.LASER_SAMPLE, topics.LEAP_GESTURE}
    failure = cases[topics.LASER_SAMPLE].find("failure")
    assert failure is not None and "1 differ" in failure.get("message") and "seq 4 range_m" in failure.text
    assert cases[topics.LEAP_GESTURE].find("failure") is None


def test_markdown_is_a_table_with_the_verdict(cli, tmp_path: Path) -> None:
    a, b = _pair(tmp_path)
    assert cli("diff", a, b, "--report", "markdown", "-o", tmp_path / "diff.md").code == 1
    text = (tmp_path / "diff.md").read_text()
    assert "**different**: 1 of 2 topics" in text
    assert f"| `{topics.LASER_SAMPLE}` | 30 | 30 | **1 differ** | seq 4 range_m: 1.004 -> 9.0 |" in text
    assert f"| `{topics.LEAP_GESTURE}` | 3 | 3 | same |  |" in text
    cli("diff", a, a, "--report", "markdown", "-o", tmp_path / "same.md").ok()
    assert "**same**" in (tmp_path / "same.md").read_text()


@pytest.mark.parametrize(("args", "message"), [
    (["--report", "html", "-o", "r.html"], "--report must be one of junit, markdown"),
    (["--report", "junit"], "--report and -o go together"),
    (["-o", "r.xml"], "--report and -o go together"),
])
def test_bad_report_options_are_one_line_errors(cli, tmp_path: Path, args: list[str], message: str) -> None:
    a, b = _pair(tmp_path)
    assert message in cli("diff", a, b, *args).one_line_error()


def test_an_existing_report_is_kept_without_force(cli, tmp_path: Path) -> None:
    a, b = _pair(tmp_path)
    (tmp_path / "r.xml").write_text("old")
    assert "already exists" in cli("diff", a, b, "--report", "junit", "-o", tmp_path / "r.xml").one_line_error()
    assert cli("diff", a, b, "--report", "junit", "-o", tmp_path / "r.xml", "--force").code == 1
    assert (tmp_path / "r.xml").read_text().startswith("<?xml")
