"""``eventlog demo``: a short teach and a short laser experiment end to end, and where it all went.

Each experiment records its simulated sensors over a real zenoh session into MCAP, replays the
recording through every consumer into a results file, prints its tables, and is turned into a
rerun recording (``.rrd``) with its results.
"""

from __future__ import annotations

import time
from pathlib import Path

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
    teach = experiment_teach.run(TEACH_TRIALS, seed, 2, teach_dir, frames_per_trial=1)
    laser = experiment_laser.run(seed, LASER_USERS, laser_dir)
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
