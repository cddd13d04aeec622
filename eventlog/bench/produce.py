"""``eventlog bench produce``: how fast the simulated sensors run.

Simulated seconds per wall second for each scenario's producers alone, the wall time of recording
the paper's 50-trial teach session over zenoh (goal: under 2 minutes), and the Kinect's depth
render and per-frame noise times.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as pb

from eventlog.runtime.recording import record_session
from eventlog.runtime.scenarios import ScenarioArgs, scenario_events
from producers import kinect
from producers.scenes.objects import build_table
from producers.scenes.shirt import build_shirt, sample_shirt, shirt_surface
from producers.teach import TABLE_SIZE


def _simulated_rate(args: ScenarioArgs) -> dict[str, float]:
    start = time.perf_counter()
    first = last = None
    count = 0
    for _, event in scenario_events(args):
        stamp = event.header.stamp_ns
        first = stamp if first is None else first
        last = stamp
        count += 1
    wall = time.perf_counter() - start
    simulated = 0.0 if first is None or last is None else (last - first) / 1e9
    return {"events": count, "simulated_s": round(simulated, 2), "wall_s": round(wall, 3),
            "simulated_s_per_wall_s": round(simulated / wall, 1)}


def _depth_times(frames: int = 10) -> dict[str, float]:
    client = pb.connect(pb.DIRECT)
    try:
        rng = np.random.default_rng(0)
        params = sample_shirt(rng, 2)
        build_table(client, (0.0, 0.0), TABLE_SIZE)
        build_shirt(client, params, shirt_surface(params))
        start = time.perf_counter()
        rendered = [kinect.render_depth(client) for _ in range(3)]
        render_ms = (time.perf_counter() - start) / len(rendered) * 1000
        scene = kinect.analyse(rendered[0])
        start = time.perf_counter()
        for _ in range(frames):
            kinect.noisy_depth_mm(scene, rng)
        noise_ms = (time.perf_counter() - start) / frames * 1000
    finally:
        pb.disconnect(client)
    return {"render_ms": round(render_ms, 1), "noise_ms_per_frame": round(noise_ms, 1)}


def run(trials: int = 50) -> dict[str, Any]:
    """Producer rates per scenario, the 50-trial teach recording time, and depth frame costs."""
    teach = ScenarioArgs("teach", seed=1, trials=trials)
    laser = ScenarioArgs("laser", seed=1, users=4)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        report = record_session(scenario_events(teach), Path(tmp) / "teach.mcap", scenario="teach", seed=1,
                                extra=teach.metadata())
        record_s = time.perf_counter() - start
    return {
        "goals": {"teach_50_trials_record_s": "< 120"},
        "producers": {"teach": _simulated_rate(ScenarioArgs("teach", seed=1, trials=10)),
                      "laser": _simulated_rate(laser)},
        "teach_record": {"trials": trials, "wall_s": round(record_s, 2),
                         "messages": sum(s.messages for s in report.recorded.values()),
                         "dropped": sum(s.dropped for s in report.recorded.values())},
        "kinect": _depth_times(),
    }
