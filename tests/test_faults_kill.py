"""Fault 1: the recorder killed with SIGKILL at a random moment, 20 times.

Each run records laser samples at 200 Hz and 40 KB depth images at 30 Hz from this process into
an ``eventlog record`` process, kills it at a seeded random moment, and recovers the file with
``eventlog recover``. Every file must recover, hold an unbroken prefix of each topic, and lose at
most the events of the last second before the kill. Five runs go at once.
"""

from __future__ import annotations

import os
import signal
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eventlog.files.reader import LogReader
from schemas import LaserSample, RawImage, topics
from tests.faults_support import assert_prefixes, image_payload, laser_payload, publisher_to, run_cli, start_recorder
from tests.log_support import sequences

KILLS = 20
AT_ONCE = 5
LASER_PERIOD_S = 0.005
IMAGE_EVERY = 7
"""One image per this many laser samples (about 30 Hz)."""
LOSS_BOUND_S = 1.0


@dataclass
class KillRun:
    kill_after_s: float
    published: dict[str, list[float]]
    """Publish times (monotonic) of each topic's events, by seq."""
    killed_at: float = 0.0
    recovered: dict[str, list[int]] | None = None
    recover_output: str = ""
    recover_code: int = -1

    def lost(self, topic: str) -> int:
        return len(self.published[topic]) - len(self.recovered.get(topic, []))

    def lost_window_s(self, topic: str) -> float:
        """How long before the kill the first lost event of ``topic`` was published (0 when none was lost)."""
        kept = len(self.recovered.get(topic, []))
        times = self.published[topic]
        return self.killed_at - times[kept] if kept < len(times) else 0.0


def _kill_run(tmp: Path, index: int, kill_after_s: float, image: bytes) -> KillRun:
    run = KillRun(kill_after_s, {topics.LASER_SAMPLE: [], topics.KINECT_DEPTH: []})
    output = tmp / f"killed-{index}.mcap"
    recorder, endpoint = start_recorder(output)
    with publisher_to(endpoint) as (_, publisher):
        start = time.monotonic()
        seq = 0
        while time.monotonic() - start < kill_after_s:
            publisher.publish_bytes(topics.LASER_SAMPLE, laser_payload(seq), LaserSample.__schema__)
            run.published[topics.LASER_SAMPLE].append(time.monotonic())
            if seq % IMAGE_EVERY == 0:
                n = len(run.published[topics.KINECT_DEPTH])
                publisher.publish_bytes(topics.KINECT_DEPTH, image_payload(n, image), RawImage.__schema__,
                                        "protobuf", n)
                run.published[topics.KINECT_DEPTH].append(time.monotonic())
            seq += 1
            time.sleep(max(0.0, start + seq * LASER_PERIOD_S - time.monotonic()))
        run.killed_at = time.monotonic()
        os.kill(recorder.pid, signal.SIGKILL)
        recorder.wait()
    recovered = tmp / f"recovered-{index}.mcap"
    result = run_cli("recover", output, "-o", recovered)
    run.recover_code, run.recover_output = result.returncode, result.stdout + result.stderr
    if result.returncode == 0:
        run.recovered = sequences(recovered)
        with LogReader(recovered) as reader:
            assert any(m.name == "session" for m in reader.contents.metadata)
    return run


def test_sigkill_at_random_moments_loses_at_most_the_last_second(tmp_path: Path) -> None:
    rng = np.random.default_rng(20240601)
    delays = rng.uniform(0.05, 1.6, KILLS)
    image = rng.integers(0, 4000, 100 * 200, dtype=np.uint16).tobytes()
    with ThreadPoolExecutor(AT_ONCE) as pool:
        runs = list(pool.map(lambda i: _kill_run(tmp_path, i, float(delays[i]), image), range(KILLS)))
    summary = []
    for run in runs:
        assert run.recover_code == 0, run.recover_output
        assert_prefixes(run.recovered, list(run.published))
        for topic, times in run.published.items():
            must_have = sum(t < run.killed_at - LOSS_BOUND_S for t in times)
            assert len(run.recovered.get(topic, [])) >= must_have, (topic, run.kill_after_s, run.lost(topic))
            assert run.lost_window_s(topic) <= LOSS_BOUND_S
        summary.append((run.kill_after_s, {t: run.lost(t) for t in run.published},
                        max(run.lost_window_s(t) for t in run.published)))
    worst = max(s[2] for s in summary)
    total_lost = sum(sum(s[1].values()) for s in summary)
    total = sum(len(times) for run in runs for times in run.published.values())
    print(f"\n{KILLS} kills: {total_lost} of {total} events lost, worst window {worst * 1000:.0f} ms")
