"""``eventlog demo``: a short teach and a short laser experiment end to end, and where it all went.

Each experiment records its simulated sensors over a real zenoh session into MCAP, replays the
recording through every consumer into a results file, prints its tables, and is turned into a
rerun recording (``.rrd``) with its results. On a machine with two cores or more the laser experiment
runs in a process of its own beside the teach one (each on its own loopback port), its tables printed
after the teach ones.
"""

from __future__ import annotations

import io
import multiprocessing
import os
import sys
import time
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any

from rich.table import Table

from eventlog.cli.console import err, out
from eventlog.experiments import laser as experiment_laser
from eventlog.experiments import teach as experiment_teach
from eventlog.view import convert

TEACH_TRIALS = 30
"""Enough trials for the 80/20 split to fit the 16-value VAR map; one depth frame each."""
LASER_USERS = 1


def run(directory: Path, seed: int = 1) -> dict[str, Path]:
    """Run both experiments into ``directory``; return every file written, by what it is."""
    started = time.monotonic()
    teach_dir, laser_dir = directory / "teach", directory / "laser"
    for d in (teach_dir, laser_dir):
        d.mkdir(parents=True, exist_ok=True)
    if (os.cpu_count() or 1) < 2:
        teach = experiment_teach.run(TEACH_TRIALS, seed, 2, teach_dir, frames_per_trial=1)
        laser = experiment_laser.run(seed, LASER_USERS, laser_dir)
    else:
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
            beside: Future[tuple[dict[str, Any], str, str]] = pool.submit(_laser_printed, seed, laser_dir,
                                                                           out.width, err.width)
            teach = experiment_teach.run(TEACH_TRIALS, seed, 2, teach_dir, frames_per_trial=1)
            laser, printed, messages = beside.result()
        sys.stderr.write(messages)
        sys.stdout.write(printed)
    files: dict[str, Path] = {}
    for name, report, folder in (("teach", teach, teach_dir), ("laser", laser, laser_dir)):
        rrd = folder / f"{name}.rrd"
        err.print(f"writing the rerun recording {rrd}")
        convert([Path(report["recording"]), Path(report["results"])], rrd, force=True)
        files |= {f"{name} recording": Path(report["recording"]), f"{name} results": Path(report["results"]),
                  f"{name} report": folder / f"{name}-experiment.json", f"{name} plot": Path(report["plot"]),
                  f"{name} rerun": rrd}
    table = Table(title=f"eventlog demo: written in {time.monotonic() - started:.0f} s")
    table.add_column("what")
    table.add_column("where")
    for what, path in files.items():
        table.add_row(what, str(path))
    out.print(table)
    out.print(f"open the viewer with: rerun {files['teach rerun']}   (or {files['laser rerun']})")
    return files


def _laser_printed(seed: int, directory: Path, width: int, err_width: int) -> tuple[dict[str, Any], str, str]:
    """The laser experiment in a worker process: its report, and what it printed (results, messages) at the
    caller's console widths."""
    printed, messages = io.StringIO(), io.StringIO()
    out.file, err.file = printed, messages
    out.width, err.width = width, err_width
    report = experiment_laser.run(seed, LASER_USERS, directory)
    return report, printed.getvalue(), messages.getvalue()
