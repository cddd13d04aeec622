"""Where a recording goes to be seen: a spawned rerun viewer, a remote one, or a gRPC server viewers connect to."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path
from urllib.parse import urlsplit

import rerun as rr

from eventlog.bus.endpoints import resolve_ip
from eventlog.errors import EventlogError

VIEWER_SCHEMES = ("rerun", "rerun+http", "rerun+https")
DEFAULT_VIEWER_PORT = 9876
"""The port a rerun viewer takes gRPC streams on."""
PROBE_SECONDS = 2.0


def has_display() -> bool:
    """Whether a window can open: always on macOS and Windows, with X11 or Wayland elsewhere."""
    return sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def viewer_executable(option: str, recording: Path | None = None) -> str:
    """The rerun viewer's executable, when there is one and a display to open it on; a one-line error otherwise."""
    executable = shutil.which("rerun")
    hint = f"; open {recording} with `rerun {recording}`" if recording is not None else ""
    if executable is None:
        raise EventlogError(f"{option}: the rerun viewer is not installed{hint}")
    if not has_display():
        raise EventlogError(f"{option}: no display to open the viewer on{hint}")
    return executable


def open_viewer(recording: Path) -> int:
    """Start the rerun viewer on ``recording``, detached; its process id."""
    executable = viewer_executable("--spawn", recording)
    process = subprocess.Popen([executable, str(recording)], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True)
    return process.pid


def spawn(rec: rr.RecordingStream) -> None:
    """Stream into a newly started local viewer."""
    viewer_executable("--spawn")
    rec.spawn(port=DEFAULT_VIEWER_PORT)


def connect_viewer(rec: rr.RecordingStream, url: str) -> None:
    """Stream into the viewer at ``url`` (``rerun+http://host:port/proxy``), refusing one that does not answer."""
    parts = urlsplit(url)
    try:
        port = parts.port or DEFAULT_VIEWER_PORT
    except ValueError:
        port = -1
    if parts.scheme not in VIEWER_SCHEMES or not parts.hostname or port < 0:
        raise EventlogError(f"--connect-viewer: {url!r} is not a viewer URL like "
                            f"rerun+http://127.0.0.1:{DEFAULT_VIEWER_PORT}/proxy")
    try:
        socket.create_connection((parts.hostname, port), timeout=PROBE_SECONDS).close()
    except OSError as e:
        raise EventlogError(f"--connect-viewer: no viewer answers at {parts.hostname}:{port} ({e.strerror or e})"
                            ) from None
    rec.connect_grpc(url)


def serve(rec: rr.RecordingStream, host: str, port: int) -> str:
    """Serve the stream over gRPC on ``host:port`` for viewers to connect to; the URL they connect with."""
    ip = resolve_ip("--serve-host", host)
    try:
        return rec.serve_relay(bind_ip=ip, grpc_port=port)
    except RuntimeError as e:
        raise EventlogError(f"--serve: cannot listen on {host}:{port}: {e}") from None
