"""Fault 7: nothing listens beyond loopback, and no output path is built from a topic name.

``record`` with no ``--listen`` listens on 127.0.0.1 only; ``play``, ``run`` and the sensor
publisher connect and listen nowhere. Every path-building call in ``eventlog/``, ``producers/``
and ``consumers/`` is checked for a topic among its arguments (the live side, hostile topic names
such as ``..`` written into view and recover outputs, is in ``test_faults_garbage``).
"""

from __future__ import annotations

import ast
import ipaddress
import signal
import subprocess
import time
from pathlib import Path

import psutil

from eventlog.bench.record import recorder_command
from eventlog.bus.session import DEFAULT_LISTEN
from eventlog.files.writer import LogWriter
from schemas import Header, LaserSample, topics
from tests.faults_support import ROOT, start_producer, start_recorder, stop_recorder, tracked

PATH_CALLS = {"Path", "PurePath", "open", "join", "joinpath", "with_name", "with_suffix", "with_stem", "mkdir",
              "makedirs", "rename", "replace", "save", "mktemp", "NamedTemporaryFile"}
SOURCE_DIRS = ("eventlog", "producers", "consumers")


def _addresses(pid: int) -> tuple[list[str], list[str]]:
    """(listening addresses, local addresses of every other inet socket) of a process."""
    sockets = psutil.Process(pid).net_connections(kind="inet")
    listening = [s.laddr.ip for s in sockets if s.status == psutil.CONN_LISTEN or (s.type == 2 and not s.raddr)]
    others = [s.laddr.ip for s in sockets if s.laddr]
    return listening, others


def _loopback(address: str) -> bool:
    return ipaddress.ip_address(address).is_loopback


def test_record_listens_on_loopback_by_default(tmp_path: Path) -> None:
    assert DEFAULT_LISTEN.startswith("tcp/127.0.0.1:")
    process = tracked(subprocess.Popen(recorder_command("record", "-o", tmp_path / "default.mcap"),
                                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    try:
        assert process.stderr.readline().startswith("recording"), process.stderr.read()
        listening, _ = _addresses(process.pid)
    finally:
        stop_recorder(process)
    assert listening and all(map(_loopback, listening)), listening


def _small_log(path: Path) -> None:
    with LogWriter(path) as writer:
        for i in range(50):
            writer.write(topics.LASER_SAMPLE, LaserSample(header=Header(seq=i, stamp_ns=i * 10_000_000), pan_rad=0.0,
                                                          tilt_rad=0.0, range_m=1.0))


def test_play_run_and_publishers_only_connect(tmp_path: Path) -> None:
    log = tmp_path / "small.mcap"
    _small_log(log)
    recorder, endpoint = start_recorder(tmp_path / "recorded.mcap")
    clients = [
        tracked(subprocess.Popen(recorder_command("play", log, "--loop", "--connect", endpoint),
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)),
        tracked(subprocess.Popen(recorder_command("run", "--consumers", "laser.drag", "--connect", endpoint),
                                 cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)),
        start_producer(endpoint, "eventlog/faults/exposure"),
    ]
    try:
        deadline = time.monotonic() + 20
        seen: dict[int, tuple[list[str], list[str]]] = {}
        while len(seen) < len(clients) and time.monotonic() < deadline:
            for client in clients:
                listening, others = _addresses(client.pid)
                if others:  # connected
                    seen[client.pid] = (listening, others)
            time.sleep(0.1)
    finally:
        for client in clients:
            client.send_signal(signal.SIGINT)
            client.communicate(timeout=20)
        stop_recorder(recorder)
    assert len(seen) == len(clients)
    for listening, others in seen.values():
        assert listening == [] and all(map(_loopback, others)), (listening, others)


def _mentions_topic(node: ast.AST) -> bool:
    return any((isinstance(n, ast.Name) and "topic" in n.id.lower()) or
               (isinstance(n, ast.Attribute) and "topic" in n.attr.lower()) for n in ast.walk(node))


def _path_from_topic(tree: ast.AST) -> list[int]:
    """Lines where a path is built (a path call, or ``/`` on a path) from something named after a topic."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            name = func.id if isinstance(func, ast.Name) else func.attr if isinstance(func, ast.Attribute) else ""
            on_text = isinstance(func, ast.Attribute) and isinstance(func.value, ast.Constant)  # ", ".join(...)
            arguments = [*node.args, *(k.value for k in node.keywords)]
            if name in PATH_CALLS and not on_text and any(_mentions_topic(a) for a in arguments):
                found.append(node.lineno)
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) and _mentions_topic(node.right) \
                and not isinstance(node.left, ast.Constant) and _looks_like_path(node.left):
            found.append(node.lineno)
    return found


def _looks_like_path(node: ast.AST) -> bool:
    return any(isinstance(n, (ast.Name, ast.Attribute))
               and any(w in (n.id if isinstance(n, ast.Name) else n.attr).lower()
                       for w in ("path", "dir", "output", "root", "tmp"))
               for n in ast.walk(node))


def test_the_scan_finds_a_path_built_from_a_topic() -> None:
    tree = ast.parse("out = output_dir / topic\nopen(f'{m.topic}.mcap', 'wb')\nPath(root, channel.topic)\n"
                     "os.path.join(d, topic)\n', '.join(topics)\n")
    assert _path_from_topic(tree) == [1, 2, 3, 4]


def test_no_output_path_is_built_from_a_topic_name() -> None:
    offenders = []
    for folder in SOURCE_DIRS:
        for source in sorted((ROOT / folder).rglob("*.py")):
            lines = _path_from_topic(ast.parse(source.read_text()))
            offenders += [f"{source.relative_to(ROOT)}:{line}" for line in lines]
    assert offenders == []
