"""What the fault tests share: real ``eventlog`` processes on loopback, publishers, and MCAP record offsets."""

from __future__ import annotations

import atexit
import struct
import subprocess
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import zenoh

from eventlog.bench.record import recorder_command
from eventlog.bus.session import EventPublisher, free_endpoint, open_session
from eventlog.files.codec import encode
from eventlog.files.reader import MAGIC
from eventlog.runtime.recording import wait_until_connected
from schemas import Header, LaserSample, RawImage

ROOT = Path(__file__).resolve().parent.parent
STOP_TIMEOUT_S = 20.0
_children: list[subprocess.Popen[str]] = []
"""Every process started here; those a failed test left running are killed when the test process ends."""


@atexit.register
def _kill_leftovers() -> None:
    for process in _children:
        if process.poll() is None:
            process.kill()
            process.wait()


def tracked(process: subprocess.Popen[str]) -> subprocess.Popen[str]:
    """``process``, killed when the test process ends if a failed test left it running."""
    _children.append(process)
    return process


def start_recorder(output: Path, *extra: str, preexec_fn: Callable[[], None] | None = None
                   ) -> tuple[subprocess.Popen[str], str]:
    """An ``eventlog record`` process on a free loopback port, returned once it is subscribed."""
    endpoint = free_endpoint()
    process = tracked(subprocess.Popen(recorder_command("record", "-o", output, "--listen", endpoint, *extra),
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                        preexec_fn=preexec_fn))
    line = process.stderr.readline()
    assert line.startswith("recording"), line + process.stderr.read()
    return process, endpoint


def stop_recorder(process: subprocess.Popen[str], sig: int = 2) -> tuple[int, str, str]:
    """Signal the recorder (SIGINT by default) and return its exit code, stdout and stderr."""
    if process.poll() is None:
        process.send_signal(sig)
    out, err = process.communicate(timeout=STOP_TIMEOUT_S)
    return process.returncode, out, err


@contextmanager
def publisher_to(endpoint: str) -> Iterator[tuple[zenoh.Session, EventPublisher]]:
    """A zenoh session connected to ``endpoint`` (once it reaches a subscriber) and its publisher."""
    session = open_session([], [endpoint])
    publisher = EventPublisher(session)
    try:
        wait_until_connected(session)
        yield session, publisher
    finally:
        publisher.close()
        session.close()


def laser_payload(seq: int, period_ns: int = 5_000_000) -> bytes:
    return encode(LaserSample(header=Header(seq=seq, stamp_ns=seq * period_ns, frame_id="laser"),
                              pan_rad=0.01 * (seq % 100), tilt_rad=-0.5, range_m=1.0 + 0.001 * (seq % 500)))


def image_payload(seq: int, data: bytes, period_ns: int = 33_333_333, width: int = 100) -> bytes:
    """A 16UC1 RawImage of ``data`` (``2 * width`` bytes a row), protobuf-encoded: publish it with its ``seq``."""
    return encode(RawImage(header=Header(seq=seq, stamp_ns=seq * period_ns, frame_id="kinect"), width=width,
                           height=len(data) // (2 * width), encoding="16UC1", step=2 * width, data=data))


def start_producer(endpoint: str, topic: str, *, sensor: str = "laser", first_seq: int = 0,
                   seconds: float = 30.0) -> subprocess.Popen[str]:
    """A ``python -m eventlog.bench.sensors`` process publishing one sensor on ``topic``, once connected."""
    process = tracked(subprocess.Popen([sys.executable, "-m", "eventlog.bench.sensors", "--connect", endpoint,
                                         "--sensors", sensor, "--topic", topic, "--first-seq", str(first_seq),
                                         "--seconds", str(seconds)], cwd=ROOT, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True))
    lines = [process.stderr.readline() for _ in range(1)]
    while not lines[-1].startswith("publishing") and lines[-1] and len(lines) < 5:  # after pybullet's banner
        lines.append(process.stderr.readline())
    assert lines[-1].startswith("publishing"), "".join(lines)
    return process


def run_cli(*args: str | Path, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """``eventlog ARGS`` to its end."""
    return subprocess.run(recorder_command(*args), capture_output=True, text=True, timeout=timeout)


def record_offsets(data: bytes) -> list[int]:
    """The offset of every record boundary of an MCAP file, from the end of the magic to its end."""
    offsets = [len(MAGIC)]
    position = len(MAGIC)
    while position + 9 <= len(data) and data[position:] != MAGIC:
        (length,) = struct.unpack_from("<Q", data, position + 1)
        position += 9 + length
        offsets.append(position)
    return offsets


def one_line(stderr: str) -> bool:
    """Whether ``stderr`` is at most one line and no traceback."""
    return "Traceback" not in stderr and len(stderr.strip().splitlines()) <= 1


def assert_prefixes(found: dict[str, list[int]], topics: Sequence[str]) -> None:
    """Each topic's sequence numbers are 0, 1, 2, ... with nothing missing."""
    for topic in topics:
        seqs = found.get(topic, [])
        assert seqs == list(range(len(seqs))), f"{topic}: {seqs[:5]}...{seqs[-5:]}"
