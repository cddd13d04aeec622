"""Diff reports for CI: JUnit XML (one test case per topic) and a Markdown table for a pull-request comment."""

from __future__ import annotations

from typing import Any
from xml.etree import ElementTree as ET

REPORTS = ("junit", "markdown")


def outcome(t: dict[str, Any]) -> str:
    """One topic's result in words: same, only in A/B, schema changed, N differ, counts differ."""
    if t["same"]:
        return "same"
    if not t["schema_a"] and not t["count_a"]:
        return "only in B"
    if not t["schema_b"] and not t["count_b"]:
        return "only in A"
    if t["schema_changed"]:
        return "schema changed"
    return f"{t['differing_messages']} differ" if t["differing_messages"] else "counts differ"


def first_difference(t: dict[str, Any]) -> str:
    """Where a topic first differs: ``seq N field: a -> b`` ("" when it does not)."""
    first = t["first_difference"]
    return f"seq {first['seq']} {first['field']}: {first['a']!r} -> {first['b']!r}" if first else ""


def _details(t: dict[str, Any]) -> str:
    lines = [f"{outcome(t)}: {t['count_a']} messages in A, {t['count_b']} in B", first_difference(t)]
    lines += [f"{k}: max abs {v['max_abs']:.6g}, max rel {v['max_rel']:.6g}" for k, v in t["fields"].items()]
    return "\n".join(line for line in lines if line)


def junit(report: dict[str, Any], a: str, b: str) -> bytes:
    """A JUnit XML suite named after the two files, one test case per topic; a differing topic fails."""
    topics = report["topics"]
    suite = ET.Element("testsuite", name=f"eventlog diff {a} {b}", tests=str(len(topics)),
                       failures=str(sum(not t["same"] for t in topics)), errors="0", skipped="0")
    for t in topics:
        case = ET.SubElement(suite, "testcase", classname="eventlog.diff", name=t["topic"])
        if not t["same"]:
            failure = ET.SubElement(case, "failure", message=f"{t['topic']}: {outcome(t)}", type="difference")
            failure.text = _details(t)
    root = ET.Element("testsuites", name="eventlog diff", tests=suite.get("tests", "0"),
                      failures=suite.get("failures", "0"))
    root.append(suite)
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown(report: dict[str, Any], a: str, b: str) -> bytes:
    """A Markdown summary: verdict, then a table of topics with counts, result and first difference."""
    changed = [t for t in report["topics"] if not t["same"]]
    verdict = "**same**" if report["same"] else f"**different**: {len(changed)} of {len(report['topics'])} topics"
    lines = [f"### eventlog diff `{_cell(a)}` `{_cell(b)}`", "", verdict, "",
             "| topic | A | B | result | first difference |", "|---|---:|---:|---|---|"]
    for t in report["topics"]:
        result = "same" if t["same"] else f"**{outcome(t)}**"
        lines.append(f"| `{_cell(t['topic'])}` | {t['count_a']} | {t['count_b']} | {result} | "
                     f"{_cell(first_difference(t))} |")
    return ("\n".join(lines) + "\n").encode()


def render(kind: str, report: dict[str, Any], a: str, b: str) -> bytes:
    """The report of ``kind`` (``junit`` or ``markdown``)."""
    return junit(report, a, b) if kind == "junit" else markdown(report, a, b)
