"""The README's first command: ``eventlog demo`` runs both experiments end to end and says where it all went."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from eventlog.files.reader import LogReader


def test_demo_writes_recordings_results_reports_and_rerun_files(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    done = subprocess.run([sys.executable, "-m", "eventlog", "demo", "-o", str(out)], capture_output=True, text=True,
                          timeout=280)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    # the teach tables, then the laser ones (run beside it in a process of its own), then where it all went
    order = [done.stdout.find(line) for line in ("Baseline vs VAR on the test split", "developer (ideal user): ",
                                                 "eventlog demo: written in")]
    assert -1 not in order and order == sorted(order), order
    for name in ("teach", "laser"):
        folder = out / name
        for suffix in (".mcap", ".results.mcap", ".rrd"):
            assert (folder / f"{name}{suffix}").stat().st_size > 0
            assert str(folder / f"{name}{suffix}") in " ".join(done.stdout.split())
        with LogReader(folder / f"{name}.mcap") as reader:
            assert {m.name for m in reader.contents.metadata} >= {"session", "recording"}
    teach = json.loads((out / "teach" / "teach-experiment.json").read_text())
    summaries = {s["source"]: s for s in teach["evaluation"]["summaries"]}
    assert summaries["var"]["mean_error_cm"] < summaries["baseline"]["mean_error_cm"]
    laser = json.loads((out / "laser" / "laser-experiment.json").read_text())
    assert laser["evaluations"]["developer"]["trials"] == 12
