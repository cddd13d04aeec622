"""The soak bench and the bench suite: a few seconds of the sensor set, reported as one JSON."""

from __future__ import annotations

import pytest

from eventlog.bench.suite import report_in, run_bench
from schemas import topics


def test_a_short_soak_records_the_sensor_set_at_its_rates_without_loss() -> None:
    report = run_bench("soak", ["--minutes", "0.05"])
    assert "error" not in report, report
    assert set(report["topics"]) == {topics.KINECT_DEPTH, topics.LEAP_HAND, topics.LASER_SAMPLE}
    depth = report["topics"][topics.KINECT_DEPTH]
    assert depth["sent"] == depth["recorded"] >= 80 and depth["mean_payload_bytes"] > 600_000
    assert report["drops"] == 0 and report["unaccounted"] == 0
    latency = report["write_latency_ms"]
    assert latency["count"] == sum(t["recorded"] for t in report["topics"].values())
    assert 0 < latency["p50"] <= latency["p99"] <= latency["max"]  # (how long depends on the load of the machine)
    assert report["memory"]["peak_rss_mib"] > 0 and "machine" not in report  # the suite keeps it once, above


def test_a_failing_bench_is_reported_not_raised() -> None:
    report = run_bench("soak", ["--minutes", "-1"])
    assert report["exit_code"] == 2 and "--minutes must be > 0" in report["error"]


def test_the_report_is_found_after_a_banner() -> None:
    assert report_in('pybullet build time: Jan 29 2025\n{\n  "bench": "x", "a": [1]\n}\n') == {"bench": "x", "a": [1]}
    with pytest.raises(ValueError):
        report_in("no report")
