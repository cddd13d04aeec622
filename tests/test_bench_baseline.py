"""``eventlog bench X --baseline FILE.json``: a previous report's figures beside today's, with the ratio."""

from __future__ import annotations

import json
from pathlib import Path

from eventlog.bench.baseline import beside, figures


def test_every_shared_finite_number_is_set_beside_its_baseline() -> None:
    before = {"bench": "x", "machine": {"cpu_count": 2}, "a": 2.0, "gone": 1, "b": {"c": 0, "d": 4, "flag": True},
              "nan": float("nan")}
    now = {"bench": "x", "machine": {"cpu_count": 8}, "a": 3.0, "new": 5, "b": {"c": 1, "d": 2, "flag": False},
           "nan": 1.0}
    assert figures(now) == {"a": 3.0, "new": 5, "b.c": 1, "b.d": 2, "nan": 1.0}
    assert beside(now, before) == {"a": {"baseline": 2.0, "now": 3.0, "ratio": 1.5},
                                   "b.c": {"baseline": 0, "now": 1, "ratio": None},
                                   "b.d": {"baseline": 4, "now": 2, "ratio": 0.5}}


def test_bench_finddd_prints_the_baseline_figures_beside_todays(cli, tmp_path: Path) -> None:
    baseline = tmp_path / "finddd.json"
    baseline.write_text(json.dumps({"bench": "finddd", "machine": {"cpu_count": 1}, "dense_frame_ms": 80.0,
                                    "collar_box": {"ms": 4.0}, "retired_figure": 1.0}))
    report = json.loads(cli("bench", "finddd", "--runs", "1", "--baseline", str(baseline)).ok().stdout)
    compared = report["baseline"]["figures"]
    assert report["baseline"]["machine"] == {"cpu_count": 1}
    assert compared["dense_frame_ms"] == {"baseline": 80.0, "now": report["dense_frame_ms"],
                                          "ratio": round(report["dense_frame_ms"] / 80.0, 3)}
    assert compared["collar_box.ms"]["now"] == report["collar_box"]["ms"]
    assert "retired_figure" not in compared and "machine.cpu_count" not in compared


def test_a_missing_malformed_or_foreign_baseline_is_one_line_error(cli, tmp_path: Path) -> None:
    missing = tmp_path / "none.json"
    assert cli("bench", "finddd", "--baseline", str(missing)).one_line_error() == \
        f"eventlog: --baseline {missing}: No such file or directory"
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2")
    assert cli("bench", "finddd", "--baseline", str(bad)).one_line_error().startswith(
        f"eventlog: --baseline {bad}: not JSON")
    foreign = tmp_path / "record.json"
    foreign.write_text(json.dumps({"bench": "record"}))
    assert cli("bench", "finddd", "--baseline", str(foreign)).one_line_error() == \
        f"eventlog: --baseline {foreign}: a report of bench 'record', not 'finddd'"
    foreign.write_text(json.dumps([1]))
    assert cli("bench", "replay", "--baseline", str(foreign)).one_line_error() == \
        f"eventlog: --baseline {foreign}: not an eventlog bench report"
