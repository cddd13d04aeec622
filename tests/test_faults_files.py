"""Fault 6: damaged and hostile input files for info, recover, replay, diff and view.

A small laser recording (several chunks, metadata, an attachment, foreign channels) is cut at
every record boundary and in the middle of every record, has bytes flipped (hypothesis), a chunk
with a bad CRC, and is replaced by zeros, random bytes or nothing; hostile variants carry JSON
nested deeper than a recursive decoder goes. Every function must return (a partial result) or
raise ``EventlogError`` with one line, within a time limit; never another exception. A sample
goes through the real command line too: exit 0, 1 or 2, at most one line on stderr, no traceback.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eventlog.errors import EventlogError
from eventlog.files.info import describe
from eventlog.files.recover import recover
from eventlog.files.writer import LogWriter, session_metadata
from eventlog.runtime.consumer_specs import specs_for
from eventlog.runtime.diff import diff_logs
from eventlog.runtime.replay import replay_file
from eventlog.view.convert import convert
from schemas import Header, LaserButton, LaserSample, TrialStart, topics
from tests.faults_support import one_line, record_offsets, run_cli

CALL_LIMIT_S = 20.0
DEEP = b'{"header":' * 50_000


def _laser_recording(path: Path, *, deep_on: str | None = None) -> None:
    """One laser trial with a drag; ``deep_on`` adds a deeply nested payload on that topic."""
    with LogWriter(path, chunk_bytes=2048) as writer:
        writer.metadata("session", session_metadata("laser", 3))
        writer.attachment("notes.txt", b"a short note", "text/plain")
        writer.write(topics.TRIAL, TrialStart(header=Header(seq=0, stamp_ns=0), trial=0, scenario="laser",
                                              object_id="A", drag_mode="right"))
        writer.write(topics.LASER_BUTTON, LaserButton(header=Header(seq=0, stamp_ns=1_000), pressed=True, mode="right"))
        for i in range(60):
            writer.write(topics.LASER_SAMPLE, LaserSample(header=Header(seq=i, stamp_ns=10_000_000 * (i + 1),
                                                                        frame_id="laser"),
                                                          pan_rad=0.2 + 0.004 * (i % 30),
                                                          tilt_rad=-0.6 + 0.004 * (i // 30),
                                                          range_m=1.2 + 0.001 * i))
        writer.write(topics.LASER_BUTTON, LaserButton(header=Header(seq=1, stamp_ns=700_000_000), pressed=False,
                                                      mode="right"))
        foreign = writer.channel("eventlog/foreign/json", "other.Thing")
        writer.write_bytes(foreign, b'{"a": [1, 2.5, {"b": null}]}', 710_000_000, 710_000_000, 0)
        binary = writer.channel("eventlog/foreign/cdr", "other.Cdr", schema_encoding="ros2msg", schema_data=b"int32 x",
                                message_encoding="cdr")
        writer.write_bytes(binary, b"\x00\x01\x00\x00\x07\x00\x00\x00", 720_000_000, 720_000_000, 0)
        if deep_on is not None:
            schema = LaserSample.__schema__ if deep_on == topics.LASER_SAMPLE else "other.Deep"
            channel = writer.channel(deep_on, schema)
            writer.write_bytes(channel, DEEP, 730_000_000, 730_000_000, 99)


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fuzz") / "laser.mcap"
    _laser_recording(path)
    return path


def _tools(original: Path, work: Path) -> dict[str, Callable[[Path], object]]:
    specs = specs_for(["laser.drag", "laser.grasp"], {})
    return {
        "info": describe,
        "recover": lambda p: recover(p, work / "recovered.mcap", force=True),
        "replay": lambda p: replay_file(p, work / "results.mcap", specs, force=True),
        "diff": lambda p: (diff_logs(original, p), diff_logs(p, original)),
        "view": lambda p: convert([p], work / "view.rrd", force=True),
    }


def _check_all(damaged: Path, original: Path, work: Path) -> dict[str, str]:
    """Run every tool on ``damaged``: "ok" or the one-line error; fail on anything else or a hang."""
    outcomes = {}
    with ThreadPoolExecutor(1) as pool:
        for name, tool in _tools(original, work).items():
            future = pool.submit(tool, damaged)
            try:
                future.result(timeout=CALL_LIMIT_S)
                outcomes[name] = "ok"
            except EventlogError as e:
                assert "\n" not in str(e).strip(), (name, str(e))
                outcomes[name] = str(e)
            except FutureTimeout:
                pytest.fail(f"{name} hangs on {damaged.name}")
            except Exception as e:  # noqa: BLE001 - exactly what must never happen
                pytest.fail(f"{name} on {damaged.name}: {type(e).__name__}: {e}")
    return outcomes


def test_every_tool_reads_the_whole_recording(recording: Path, tmp_path: Path) -> None:
    assert set(_check_all(recording, recording, tmp_path).values()) == {"ok"}


def test_cut_at_every_record_boundary_and_inside_every_record(recording: Path, tmp_path: Path) -> None:
    data = recording.read_bytes()
    offsets = record_offsets(data)
    assert len(offsets) > 20
    cuts = sorted({*offsets, *((a + b) // 2 for a, b in zip(offsets, offsets[1:])), 0, 4})  # all short of the end
    partial = 0
    for cut in cuts:
        damaged = tmp_path / f"cut-{cut}.mcap"
        damaged.write_bytes(data[:cut])
        outcomes = _check_all(damaged, recording, tmp_path)
        partial += outcomes["info"] == "ok"
        damaged.unlink()
    assert partial > len(cuts) // 2  # most cut files still describe what they hold


@settings(max_examples=40, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(flips=st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(1, 255)), min_size=1, max_size=4))
def test_flipped_bytes(recording: Path, tmp_path: Path, flips: list[tuple[float, int]]) -> None:
    data = bytearray(recording.read_bytes())
    for where, mask in flips:
        data[int(where * len(data))] ^= mask
    damaged = tmp_path / "flipped.mcap"
    damaged.write_bytes(bytes(data))
    _check_all(damaged, recording, tmp_path)


def test_chunk_with_a_bad_crc(recording: Path, tmp_path: Path) -> None:
    data = bytearray(recording.read_bytes())
    chunk = next(o for o in record_offsets(bytes(data)) if data[o] == 0x06)
    crc_at = chunk + 9 + 8 + 8 + 8  # opcode, length, start and end time, uncompressed size
    struct.pack_into("<I", data, crc_at, struct.unpack_from("<I", data, crc_at)[0] ^ 0xFFFF)
    damaged = tmp_path / "bad-crc.mcap"
    damaged.write_bytes(bytes(data))
    outcomes = _check_all(damaged, recording, tmp_path)
    assert "crc" in outcomes["replay"].lower() and "crc" in outcomes["diff"].lower()
    assert outcomes["recover"] == "ok"  # keeps what stands before the bad chunk


@pytest.mark.parametrize("content", [b"", bytes(4096), b"\x89MCAP0\r\n", bytes(range(256)) * 16],
                         ids=["empty", "zeros", "magic-only", "random"])
def test_files_that_are_not_recordings(content: bytes, recording: Path, tmp_path: Path) -> None:
    damaged = tmp_path / "junk.mcap"
    damaged.write_bytes(content)
    outcomes = _check_all(damaged, recording, tmp_path)
    assert outcomes["replay"] != "ok" and outcomes["diff"] != "ok"


@pytest.mark.parametrize("topic", [topics.LASER_SAMPLE, "eventlog/foreign/deep"])
def test_json_nested_deeper_than_a_decoder_goes(topic: str, recording: Path, tmp_path: Path) -> None:
    hostile = tmp_path / "deep.mcap"
    _laser_recording(hostile, deep_on=topic)
    outcomes = _check_all(hostile, recording, tmp_path)
    assert outcomes["info"] == outcomes["recover"] == "ok"


def test_command_line_sample(recording: Path, tmp_path: Path) -> None:
    data = recording.read_bytes()
    samples = {"cut": data[: len(data) // 2], "zeros": bytes(2048), "flipped": data[:300] + b"\xff" * 8 + data[308:]}
    for name, content in samples.items():
        damaged = tmp_path / f"{name}.mcap"
        damaged.write_bytes(content)
        for args in (["info", damaged], ["recover", damaged, "-o", tmp_path / f"{name}.recovered.mcap"],
                     ["replay", damaged, "-o", tmp_path / f"{name}.results.mcap", "--consumers", "laser.drag"],
                     ["diff", recording, damaged], ["view", damaged, "-o", tmp_path / f"{name}.rrd"]):
            result = run_cli(*args, timeout=CALL_LIMIT_S * 3)
            assert result.returncode in (0, 1, 2), (args, result.stderr)
            assert "Traceback" not in result.stderr and "internal error" not in result.stderr, (args, result.stderr)
            if result.returncode == 2:  # an error: one line
                assert one_line(result.stderr) and result.stderr.startswith("eventlog: "), (args, result.stderr)
