"""``eventlog bench view``: seconds to turn a teach recording into a rerun .rrd, beside replaying it."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from eventlog.bench.replay import SCENARIOS, bench_file
from eventlog.runtime.recording import record_session
from eventlog.runtime.scenarios import scenario_events
from eventlog.view import convert


def run(runs: int = 3) -> dict[str, Any]:
    """Record the teach bench scenario, then time its conversion and its replay."""
    args = SCENARIOS["teach"]
    with tempfile.TemporaryDirectory() as tmp:
        recording = Path(tmp) / "teach.mcap"
        record_session(scenario_events(args), recording, scenario="teach", seed=args.seed, extra=args.metadata())
        best = float("inf")
        stats = None
        for _ in range(runs):
            start = time.perf_counter()
            stats = convert([recording], Path(tmp) / "teach.rrd", force=True)
            best = min(best, time.perf_counter() - start)
        replay = bench_file(recording, Path(tmp), runs)
    assert stats is not None, "runs >= 1"
    return {"teach": {"messages": stats.messages, "rrd_bytes": stats.bytes, "view_s": round(best, 4),
                      "replay_s": replay["replay_s"], "view_vs_replay": round(best / replay["replay_s"], 3)}}
