"""``eventlog view --live``: a real zenoh bus played into the live view, saved as a stream and read back."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import zenoh
from rerun.chunk import RrdReader

from eventlog.bus.player import play
from eventlog.bus.session import free_endpoint
from eventlog.runtime.recording import wait_until_connected
from eventlog.view import convert
from eventlog.view.command import view_live
from eventlog.view.live import FLUSH_SECONDS, LiveStats
from schemas import topics
from tests.conftest import CliResult
from tests.view_logs import write_session


def entities(rrd: Path) -> set[str]:
    return set(RrdReader(rrd).stream().collect().schema().entity_paths())


@pytest.fixture(scope="module")
def session_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_session(tmp_path_factory.mktemp("live") / "session.mcap")


def watch_while(bus: tuple[zenoh.Session, zenoh.Session], output: Path | None,
                publish: Callable[[zenoh.Session], int], view_topics: list[str] | None = None,
                viewer: str | None = None) -> LiveStats:
    """Run the live view on the connected peer into ``output`` while ``publish`` runs on the listening one, and
    stop it once the peer has received every sample ``publish`` says it sent on ``eventlog/**``."""
    publisher_session, viewer_session = bus
    stop, ready, result, arrived = threading.Event(), threading.Event(), {}, threading.Semaphore(0)
    thread = threading.Thread(target=lambda: result.update(stats=view_live(
        viewer_session, stop, view_topics, output=output, connect_viewer=viewer, ready=ready)))
    thread.start()
    counter = viewer_session.declare_subscriber("eventlog/**", lambda _: arrived.release())
    assert ready.wait(30)
    wait_until_connected(publisher_session)
    for _ in range(publish(publisher_session)):
        assert arrived.acquire(timeout=30)
    counter.undeclare()
    stop.set()
    thread.join(30)
    return result["stats"]


OUTSIDE_EVENTLOG = 5
"""Messages of ``write_session`` on topics outside ``eventlog/**`` (which the live view does not watch)."""


def test_live_view_draws_the_file_views_entities(bus: tuple[zenoh.Session, zenoh.Session], session_file: Path,
                                                 tmp_path: Path) -> None:
    """Played on the bus with a pause in the middle (the laser stops, then the rest follows), the live view
    keeps going and holds every entity the file view draws for the bus topics."""
    laser = [topics.LASER_SAMPLE, topics.LASER_BUTTON]

    def publish(session: zenoh.Session) -> int:
        sent = play(session_file, session, rate=0, topics=laser)
        threading.Event().wait(4 * FLUSH_SECONDS)
        sent_here.append(sent + play(session_file, session, rate=0, topics=None) - OUTSIDE_EVENTLOG)
        return sent_here[0]

    sent_here: list[int] = []
    stats = watch_while(bus, tmp_path / "live.rrd", publish)
    convert([session_file], tmp_path / "file.rrd")
    on_bus = {e for e in entities(tmp_path / "file.rrd")
              if not e.startswith(("/log/other", "/reports/files", "/world/kinect/poses/other"))}
    assert on_bus <= entities(tmp_path / "live.rrd")
    assert "/world/kinect/image/depth" in on_bus and "/plots/laser_range_m/range" in on_bus
    assert stats.messages == sent_here[0] and stats.dropped == 0
    assert stats.drawn["eventlog.LaserSample"] == 2 * 60


def test_live_view_topics_filter(bus: tuple[zenoh.Session, zenoh.Session], session_file: Path,
                                 tmp_path: Path) -> None:
    stats = watch_while(bus, tmp_path / "leap.rrd", lambda s: play(session_file, s, rate=0) - OUTSIDE_EVENTLOG,
                        ["eventlog/leap/*"])
    assert set(stats.drawn) == {"eventlog.LeapFrame", "eventlog.LeapGesture", "foxglove.FrameTransform"}
    assert "/world/leap/palm" in entities(tmp_path / "leap.rrd")


def test_a_rerun_grpc_server_receives_the_live_entities(bus: tuple[zenoh.Session, zenoh.Session],
                                                        session_file: Path, tmp_path: Path) -> None:
    """``--connect-viewer`` into rerun's own gRPC server (``rerun --port P --save FILE``, no window), which saves
    what it receives."""
    if shutil.which("rerun") is None:
        pytest.skip("the rerun viewer is not installed")
    port = free_endpoint().rsplit(":", 1)[1]
    saved = tmp_path / "received.rrd"
    server = subprocess.Popen(["rerun", "--port", port, "--save", str(saved)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env={**os.environ, "RERUN_ANALYTICS": "0"})
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                socket.create_connection(("127.0.0.1", int(port)), timeout=1).close()
                break
            except OSError:
                assert time.monotonic() < deadline, "rerun's gRPC server did not start"
                time.sleep(0.1)
        stats = watch_while(bus, None, lambda s: play(session_file, s, rate=0) - OUTSIDE_EVENTLOG,
                            viewer=f"rerun+http://127.0.0.1:{port}/proxy")
    finally:
        server.send_signal(signal.SIGINT)
        server.wait(30)
    assert stats.drawn["foxglove.RawImage"] > 0
    assert {"/world/kinect/image/depth", "/plots/laser_range_m/range", "/world/leap/palm"} <= entities(saved)


def test_live_cli_writes_a_stream(cli: Callable[..., CliResult], bus: tuple[zenoh.Session, zenoh.Session],
                                  endpoint: str, tmp_path: Path) -> None:
    result = cli("view", "--live", "--connect", endpoint, "-o", tmp_path / "out.rrd", "--duration", "0.5").ok()
    assert "viewed 0 live messages" in result.flat and (tmp_path / "out.rrd").is_file()


def test_live_cli_serves_on_a_host_name(cli: Callable[..., CliResult], bus: tuple[zenoh.Session, zenoh.Session],
                                       endpoint: str) -> None:
    """rerun's server binds an IP only: ``--serve-host localhost`` is resolved to one first."""
    port = free_endpoint().rsplit(":", 1)[1]
    result = cli("view", "--live", "--connect", endpoint, "--serve", "--serve-host", "localhost", "--serve-port", port,
                 "--duration", "0.5").ok()
    assert f":{port}/relay" in result.stderr and "viewed 0 live messages" in result.stdout


@pytest.fixture
def busy_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


@pytest.mark.parametrize(("args", "expected"), [
    (["--connect-viewer", "rerun+http://127.0.0.1:{free}/proxy"], "no viewer answers at 127.0.0.1:"),
    (["--connect-viewer", "http://nowhere"], "is not a viewer URL"),
    (["--serve", "--serve-port", "{busy}"], "--serve: cannot listen on 127.0.0.1:"),
    (["--serve-port", "0"], "--serve-port must be a port number"),
    (["--serve", "--serve-host", "no-such-host.invalid"], "--serve-host no-such-host.invalid: not an address"),
    (["--duration", "nan"], "--duration must be a finite number"),
    (["--duration", "-1"], "--duration must be > 0"),
    (["--spawn"], "drop --spawn"),
    (["-o", "{out}", "--serve"], "one of -o, --connect-viewer, --serve"),
])
def test_live_cli_bad_input(cli: Callable[..., CliResult], bus: tuple[zenoh.Session, zenoh.Session], endpoint: str,
                            busy_port: int, tmp_path: Path, args: list[str], expected: str) -> None:
    free = free_endpoint().rsplit(":", 1)[1]
    args = [a.format(free=free, busy=busy_port, out=tmp_path / "x.rrd") for a in args]
    assert expected in cli("view", "--live", "--connect", endpoint, "--duration", "5", *args).one_line_error()


def test_live_cli_nothing_on_the_endpoint(cli: Callable[..., CliResult]) -> None:
    error = cli("view", "--live", "--connect", free_endpoint(), "-o", "unused.rrd").one_line_error()
    assert "nothing answers on tcp/127.0.0.1:" in error


def test_live_and_files_do_not_mix(cli: Callable[..., CliResult], session_file: Path) -> None:
    assert "give no files" in cli("view", "--live", session_file).one_line_error()
    assert "go with --live" in cli("view", session_file, "--serve").one_line_error()
    assert "or --live" in cli("view").one_line_error()
