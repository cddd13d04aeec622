"""``eventlog bench soak``: the sensor set recorded at real rates for minutes: drops, memory, write latency.

A real ``eventlog record`` process listens on a free loopback port; a ``python -m
eventlog.bench.sensors`` process publishes Kinect depth 640x480 16UC1 at 30 Hz, Leap hand frames at
~110 Hz and laser samples at 100 Hz into it (about 25 MB/s). This process samples the recorder's
resident memory and CPU once a second (psutil), stops it with SIGINT when the publisher is done,
and reads the file: messages and losses per topic (``recording`` metadata) and the write latency
percentiles, zenoh receive to flushed to the file (``recorder`` metadata).

The goal: no drop and flat memory, i.e. the resident size of the steady part (after the first
fifth) grows by less than ``FLAT_MIB`` over the run, on a least-squares line.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import psutil

from eventlog.bench.record import recorder_command
from eventlog.bench.sensors import SENSOR_SET
from eventlog.bus.session import free_endpoint
from eventlog.errors import EventlogError
from eventlog.files.info import json_values
from eventlog.files.reader import LogReader
from eventlog.files.writer import RECORDER_METADATA, RECORDING_METADATA

FLAT_MIB = 16.0
"""Resident growth over the steady part below which memory counts as flat."""
WARM_UP_SHARE = 0.2
SAMPLE_S = 1.0
STARTUP_LINES = 5
"""Lines a child may print on stderr before it says it is ready (pybullet prints a banner)."""
STOP_TIMEOUT_S = 120.0


def _ready(process: subprocess.Popen[str], word: str) -> None:
    """Wait for the child's ready line on stderr (``word`` first), or fail with what it said."""
    assert process.stderr is not None, "started with stderr=PIPE"
    lines = []
    for _ in range(STARTUP_LINES):
        lines.append(process.stderr.readline())
        if lines[-1].startswith(word) or not lines[-1]:
            break
    if not lines[-1].startswith(word):
        process.kill()
        raise EventlogError(f"the {word.split()[0]} process did not start: {''.join(lines).strip()}")


def _memory_trend(times: list[float], rss: list[int]) -> dict[str, Any]:
    """Peak and the least-squares growth of the resident size over the steady part."""
    t, r = np.array(times), np.array(rss, dtype=float) / 2**20
    steady = t >= t[0] + WARM_UP_SHARE * (t[-1] - t[0]) if len(t) > 1 else np.ones(len(t), bool)
    growth = 0.0
    if steady.sum() >= 3:
        slope, _ = np.polyfit(t[steady], r[steady], 1)
        growth = float(slope * (t[steady][-1] - t[steady][0]))
    return {"samples": len(r), "start_rss_mib": round(float(r[steady][0]), 1), "end_rss_mib": round(float(r[-1]), 1),
            "peak_rss_mib": round(float(r.max()), 1), "steady_growth_mib": round(growth, 1),
            "flat": growth < FLAT_MIB}


def _monitor(recorder: psutil.Process, publisher: subprocess.Popen[str], seconds: float
             ) -> tuple[list[float], list[int], list[float]]:
    """RSS and CPU % of the recorder once a second until the publisher ends."""
    times, rss, cpu = [], [], []
    recorder.cpu_percent()
    start = time.monotonic()
    while publisher.poll() is None and time.monotonic() - start < seconds + STOP_TIMEOUT_S:
        time.sleep(SAMPLE_S)
        times.append(time.monotonic() - start)
        rss.append(recorder.memory_info().rss)
        cpu.append(recorder.cpu_percent())
    return times, rss, cpu


def _recorded(path: Path) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """Per-topic recorder stats and the recorder's own figures, from the file's metadata."""
    with LogReader(path) as reader:
        metadata = {m.name: json_values(m.metadata) for m in reader.contents.metadata}
    return metadata.get(RECORDING_METADATA, {}), metadata.get(RECORDER_METADATA, {})


def soak(minutes: float, workdir: Path, seed: int = 0) -> dict[str, Any]:
    """Record the sensor set at real rates for ``minutes`` into ``workdir``; the measurements."""
    seconds = minutes * 60
    output = workdir / "soak.mcap"
    endpoint = free_endpoint()
    recorder = subprocess.Popen(recorder_command("record", "-o", output, "--listen", endpoint, "--force"),
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    publisher = None
    try:
        _ready(recorder, "recording")
        publisher = subprocess.Popen([sys.executable, "-m", "eventlog.bench.sensors", "--connect", endpoint,
                                      "--sensors", ",".join(SENSOR_SET), "--seconds", str(seconds),
                                      "--seed", str(seed)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _ready(publisher, "publishing")
        times, rss, cpu = _monitor(psutil.Process(recorder.pid), publisher, seconds)
        sent_out, publisher_err = publisher.communicate(timeout=STOP_TIMEOUT_S)
        if publisher.returncode != 0:
            raise EventlogError(f"the sensor publisher failed: {publisher_err.strip().splitlines()[-1:]}")
        sent = json.loads(sent_out.strip().splitlines()[-1])
        time.sleep(0.5)  # the last samples reach the recorder before it stops listening
        recorder.send_signal(signal.SIGINT)
        _, recorder_err = recorder.communicate(timeout=STOP_TIMEOUT_S)
        if recorder.returncode != 0:
            raise EventlogError(f"the recorder failed: {recorder_err.strip()}")
    finally:
        for process in (publisher, recorder):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait()
    stats, figures = _recorded(output)
    topics = {}
    for topic, count in sorted(sent.items()):
        s = stats.get(topic, {})
        topics[topic] = {"sent": count, "recorded": s.get("messages", 0), "dropped": s.get("dropped", 0),
                         "gaps": s.get("gaps", 0),
                         "mean_payload_bytes": round(s.get("bytes", 0) / max(1, s.get("messages", 0))),
                         "rate_hz": round(count / seconds, 1)}
    drops = sum(t["dropped"] for t in topics.values())
    unaccounted = sum(t["sent"] - t["recorded"] - t["dropped"] for t in topics.values())
    memory = _memory_trend(times, rss)
    payload = sum(stats.get(t, {}).get("bytes", 0) for t in topics)
    return {"drops": drops, "unaccounted": unaccounted, "topics": topics, "memory": memory,
            "write_latency_ms": figures.get("write_latency_ms", {}),
            "peak_queued_mib": round(int(figures.get("peak_queued_bytes", 0)) / 2**20, 1),
            "recorder_cpu_percent": {"mean": round(float(np.mean(cpu)), 1) if cpu else 0.0,
                                     "max": round(float(np.max(cpu)), 1) if cpu else 0.0},
            "payload_mb_per_s": round(payload / seconds / 1e6, 2),
            "file_bytes": output.stat().st_size,
            "goal": {"drops": 0, "flat_memory": True}, "meets_goal": drops == 0 and unaccounted == 0 and memory["flat"]}


def run(minutes: float, seed: int = 0) -> dict[str, Any]:
    """The results ``eventlog bench soak`` prints."""
    if minutes <= 0:
        raise EventlogError("--minutes must be > 0")
    with tempfile.TemporaryDirectory(prefix="eventlog-soak-") as tmp:
        return {"minutes": minutes, "seed": seed, **soak(minutes, Path(tmp), seed)}
