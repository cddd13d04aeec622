"""``eventlog bench replay``: replay speed through all consumers, and typed reading beside bare mcap.

For a teach and a laser recording (recorded here from their seeds): events per second and how
many times faster than real (simulated) time the whole consumer graph runs, and how fast the
typed reader goes compared with iterating the same file with ``mcap`` alone. Each is measured
again on a copy of the recording all in JSON (``<scenario>_json``): ``protobuf_vs_json`` gives
the file size, replay and read speed of Foxglove's types in protobuf against the JSON they replace.
``teach_full_rate`` is a teach session with the Kinect at 30 Hz for the whole trial (issue 18.2: replayed at
>= 10x real time with every consumer). ``replay_peak_rss_mb`` is the peak resident memory of an
``eventlog replay`` process of the file (issue 18.2: a streamed replay's stays flat in the file's length).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from mcap.reader import make_reader

from eventlog.errors import EventlogError
from eventlog.files.codec import JSON
from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter
from eventlog.runtime.consumer_specs import specs_for
from eventlog.runtime.diff import diff_logs
from eventlog.runtime.recording import record_session
from eventlog.runtime.replay import replay_file
from eventlog.runtime.scenarios import ScenarioArgs, scenario_events
from schemas import Event

SCENARIOS = {
    "teach": ScenarioArgs("teach", seed=1, trials=10),
    "laser": ScenarioArgs("laser", seed=1),
}
FULL_RATE = ScenarioArgs("teach", seed=1, trials=3, full_rate=True)
"""A full-rate teach session (about 180 depth frames a trial), timed without a JSON copy."""


def _best_of(runs: int, work) -> float:
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - start)
    return best


def replay_peak_rss_mb(recording: Path, output: Path) -> float:
    """Peak resident memory (MB) of an ``eventlog replay`` process replaying ``recording`` through all consumers."""
    report = output.with_suffix(".peak")
    replay = subprocess.run([sys.executable, "-m", "eventlog.bench.peak_memory", str(report), "eventlog", "replay",
                             str(recording), "-o", str(output), "--force"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if replay.returncode != 0:
        raise EventlogError(f"eventlog replay {recording} failed: {replay.stderr.strip()}")
    return round(int(report.read_text()) / 1024, 1)


def bench_file(recording: Path, workdir: Path, runs: int = 3) -> dict[str, Any]:
    """Replay and read timings of one recording."""
    with LogReader(recording) as reader:
        topics = [c.topic for c in reader.contents.channels.values()]
        stats = reader.contents.statistics
    specs = specs_for(None, {}, topics)
    counts: dict[str, int] = {}

    def replay() -> None:
        result = replay_file(recording, workdir / "results.mcap", specs, force=True)
        counts.update(events_in=result.events_in, events_out=result.events_out, span_ns=result.span_ns)

    def typed() -> None:
        with LogReader(recording) as r:
            for _ in r.messages():
                pass

    def bare() -> None:
        with open(recording, "rb") as f:
            for _ in make_reader(f).iter_messages(log_time_order=True):
                pass

    def diff() -> None:
        diff_logs(recording, recording)

    replay_s = _best_of(runs, replay)
    typed_s, bare_s = _best_of(runs, typed), _best_of(runs, bare)
    diff_s = _best_of(runs, diff)
    simulated_s = (stats.message_end_time - stats.message_start_time) / 1e9
    return {
        "file_bytes": recording.stat().st_size,
        "messages": stats.message_count,
        "consumers": sorted(s.cls.name for s in specs),
        "derived_events": counts["events_out"],
        "replay_s": round(replay_s, 4),
        "replay_events_per_s": round(counts["events_in"] / replay_s, 1),
        "simulated_s": round(simulated_s, 3),
        "x_real_time": round(simulated_s / replay_s, 1),
        "replay_peak_rss_mb": replay_peak_rss_mb(recording, workdir / "results-rss.mcap"),
        "typed_read_s": round(typed_s, 4),
        "bare_mcap_read_s": round(bare_s, 4),
        "typed_vs_bare_ratio": round(bare_s / typed_s, 3),
        "diff_s": round(diff_s, 4),
        "diff_vs_two_reads_ratio": round(2 * typed_s / diff_s, 3),
    }


def as_json(recording: Path, output: Path) -> None:
    """The same log with every event in JSON, Foxglove's types as they were written before they were protobuf."""
    with LogReader(recording) as reader, LogWriter(output, overwrite=True) as writer:
        for record in reader.contents.metadata:
            writer.metadata(record.name, record.metadata)
        for m in reader.messages():
            if isinstance(m.event, Event):
                writer.write(m.topic, m.event, publish_time=m.publish_time, message_encoding=JSON)


def protobuf_vs_json(protobuf: dict[str, Any], json: dict[str, Any]) -> dict[str, float]:
    """A recording with Foxglove's types in protobuf over the same recording all in JSON."""
    return {"file_bytes_ratio": round(protobuf["file_bytes"] / json["file_bytes"], 3),
            "replay_speed_ratio": round(json["replay_s"] / protobuf["replay_s"], 3),
            "typed_read_speed_ratio": round(json["typed_read_s"] / protobuf["typed_read_s"], 3)}


def run(runs: int = 3) -> dict[str, Any]:
    """Record each scenario once, copy it all in JSON, then time replay and reading of both."""
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in SCENARIOS.items():
            recording, json_copy = Path(tmp) / f"{name}.mcap", Path(tmp) / f"{name}-json.mcap"
            record_session(scenario_events(args), recording, scenario=name, seed=args.seed, extra=args.metadata())
            as_json(recording, json_copy)
            results[name] = bench_file(recording, Path(tmp), runs)
            results[f"{name}_json"] = bench_file(json_copy, Path(tmp), runs)
            results[name]["protobuf_vs_json"] = protobuf_vs_json(results[name], results[f"{name}_json"])
        recording = Path(tmp) / "teach-full-rate.mcap"
        record_session(scenario_events(FULL_RATE), recording, scenario="teach", seed=FULL_RATE.seed,
                       extra=FULL_RATE.metadata())
        results["teach_full_rate"] = bench_file(recording, Path(tmp), runs)
    return {"goals": {"x_real_time": ">= 50", "teach_full_rate.x_real_time": ">= 10", "typed_vs_bare_ratio": ">= 0.5",
                      "diff_vs_two_reads_ratio": ">= 0.5"}, "scenarios": results}
