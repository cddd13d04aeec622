"""``eventlog bench all``: every registered bench, each in a process of its own, in one JSON document.

A bench runs as ``eventlog bench NAME`` with its defaults (or the arguments given for it, e.g. a
short soak) so its timing and memory do not depend on the benches before it. Its report loses the
machine and versions, which the combined document carries once.
"""

from __future__ import annotations

import json
import subprocess
import time
from collections.abc import Mapping, Sequence
from typing import Any

from eventlog.bench.record import recorder_command

SHARED_KEYS = ("bench", "machine", "versions")


def report_in(stdout: str) -> dict[str, Any]:
    """The JSON report a bench printed (libraries may print banners before it)."""
    start = stdout.find("{")
    if start < 0:
        raise ValueError("no JSON report in the output")
    report, _ = json.JSONDecoder().raw_decode(stdout[start:])
    return report


def run_bench(name: str, args: Sequence[str] = ()) -> dict[str, Any]:
    """``eventlog bench NAME ARGS`` in a process of its own: its report, or why it failed."""
    started = time.perf_counter()
    done = subprocess.run(recorder_command("bench", name, *args), capture_output=True, text=True)
    seconds = round(time.perf_counter() - started, 1)
    if done.returncode != 0:
        reason = (done.stderr.strip().splitlines() or [f"exit code {done.returncode}"])[-1]
        return {"error": reason, "exit_code": done.returncode, "wall_s": seconds}
    try:
        report = report_in(done.stdout)
    except ValueError as e:
        return {"error": str(e), "exit_code": 0, "wall_s": seconds}
    return {**{k: v for k, v in report.items() if k not in SHARED_KEYS}, "wall_s": seconds}


def run_all(names: Sequence[str], args: Mapping[str, Sequence[str]]) -> dict[str, Any]:
    """Every bench in ``names`` in turn; ``failed`` lists those that did not report."""
    results = {name: run_bench(name, args.get(name, ())) for name in names}
    return {"benches": list(names), "args": {k: list(v) for k, v in args.items() if k in names},
            "results": results, "failed": [name for name, r in results.items() if "error" in r]}
