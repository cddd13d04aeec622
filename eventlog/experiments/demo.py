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
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from rich.table import Table

from eventlog.cli.console import err, out
from eventlog.errors import EventlogError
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
        teach, laser = _side_by_side(seed, teach_dir, laser_dir)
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


def _side_by_side(seed: int, teach_dir: Path, laser_dir: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The teach experiment here and the laser one in a process of its own beside it; the laser's printout after
    the teach's. The worker ends with this call, however it ends (an error, Ctrl-C, SIGTERM)."""
    context = multiprocessing.get_context("spawn")
    receiver, sender = context.Pipe(duplex=False)
    worker = context.Process(target=_laser_printed, args=(seed, laser_dir, out.width, err.width, sender),
                             name="eventlog-demo-laser", daemon=True)
    worker.start()
    sender.close()
    outcome = None
    try:
        with _sigterm_exits():
            teach = experiment_teach.run(TEACH_TRIALS, seed, 2, teach_dir, frames_per_trial=1)
            try:
                outcome = receiver.recv()
            except EOFError:  # it died without a word: its own traceback is on stderr
                pass
    finally:
        worker.terminate()  # nothing to do once it has sent its outcome
        worker.join()
    if outcome is None:
        raise EventlogError(f"the laser experiment's process ended without a result (exit code {worker.exitcode})")
    error, laser, printed, messages = outcome
    sys.stderr.write(messages)
    sys.stdout.write(printed)
    if error is not None:
        raise error
    return teach, laser


@contextmanager
def _sigterm_exits() -> Iterator[None]:
    """SIGTERM raises SystemExit (exit code 143) in the main thread while inside, so cleanups run."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def exit_(*_: object) -> None:
        raise SystemExit(128 + signal.SIGTERM)

    previous = signal.signal(signal.SIGTERM, exit_)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _laser_printed(seed: int, directory: Path, width: int, err_width: int, sender: Connection) -> None:
    """The laser experiment in the worker process: sends (error, report, what it printed, its messages), printed
    at the caller's console widths. Ctrl-C is the caller's to handle: it ends this process."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    printed, messages = io.StringIO(), io.StringIO()
    out.file, err.file = printed, messages
    out.width, err.width = width, err_width
    try:
        report, error = experiment_laser.run(seed, LASER_USERS, directory), None
    except EventlogError as e:
        report, error = None, e
    sender.send((error, report, printed.getvalue(), messages.getvalue()))
