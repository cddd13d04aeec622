"""Opening a written recording in the rerun viewer, when one is installed and there is a display."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from eventlog.errors import EventlogError


def has_display() -> bool:
    """Whether a window can open: always on macOS and Windows, with X11 or Wayland elsewhere."""
    return sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_viewer(recording: Path) -> int:
    """Start the rerun viewer on ``recording``, detached; its process id."""
    executable = shutil.which("rerun")
    if executable is None:
        raise EventlogError(f"--spawn: the rerun viewer is not installed; open {recording} with `rerun {recording}`")
    if not has_display():
        raise EventlogError(f"--spawn: no display to open the viewer on; {recording} is written, "
                            f"open it elsewhere with `rerun {recording}`")
    process = subprocess.Popen([executable, str(recording)], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True)
    return process.pid
