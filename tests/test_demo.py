"""The README's first command: ``eventlog demo`` runs both experiments end to end and says where it all went."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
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


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:  # gone meanwhile
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def test_sigterm_ends_the_demo_and_the_laser_experiment_beside_it(tmp_path: Path) -> None:
    demo = subprocess.Popen([sys.executable, "-m", "eventlog", "demo", "-o", str(tmp_path / "demo")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while len(_children(demo.pid)) < 2 and time.monotonic() < deadline:  # the worker and spawn's tracker
            time.sleep(0.1)
        assert len(_children(demo.pid)) >= 2, "the laser experiment did not start beside the teach one"
        time.sleep(2.0)  # both experiments under way
        demo.send_signal(signal.SIGTERM)
        assert demo.wait(60) == 128 + signal.SIGTERM
        gone = time.monotonic() + 30
        while time.monotonic() < gone:
            try:
                os.killpg(demo.pid, 0)  # anything of the demo's still running
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            raise AssertionError("a process of the demo outlived it")
        assert "Traceback" not in demo.stderr.read()  # type: ignore[union-attr]  # PIPE
    finally:
        try:
            os.killpg(demo.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
