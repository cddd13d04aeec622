"""Fault 2: the file-size limit (RLIMIT_FSIZE) or a full disk hit while recording.

The recorder must stop taking samples, end with a valid file within the limit holding every
message before the stop, say why on one line and exit non-zero. A write that fails anyway (a
full disk, no limit known beforehand) cuts the file back to its last flush, which reads whole.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

from eventlog.files.info import describe
from eventlog.files.reader import LogReader
from schemas import LaserSample, RawImage, topics
from tests.faults_support import (
    assert_prefixes,
    image_payload,
    laser_payload,
    one_line,
    publisher_to,
    run_cli,
    start_recorder,
    stop_recorder,
)
from tests.log_support import sequences

LIMIT = 2_000_000
DEADLINE_S = 20.0


def _limit_file_size() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT, LIMIT))


def test_recorder_stops_inside_the_file_size_limit_with_a_whole_file(tmp_path: Path) -> None:
    output = tmp_path / "limited.mcap"
    recorder, endpoint = start_recorder(output, preexec_fn=_limit_file_size)
    rng = np.random.default_rng(7)
    published = 0
    with publisher_to(endpoint) as (_, publisher):
        deadline = time.monotonic() + DEADLINE_S
        while recorder.poll() is None and time.monotonic() < deadline:
            image = rng.integers(0, 65535, 100 * 100, dtype=np.uint16).tobytes()  # incompressible
            publisher.publish_bytes(topics.KINECT_DEPTH, image_payload(published, image), RawImage.__schema__,
                                    "protobuf", published)
            publisher.publish_bytes(topics.LASER_SAMPLE, laser_payload(published), LaserSample.__schema__)
            published += 1
            time.sleep(0.002)
    code, out, err = stop_recorder(recorder)
    assert code == 2, err
    assert one_line(err) and "file size limit (2000000 bytes) is reached" in err
    assert "laser/sample" in out  # the table of what was recorded is printed too
    assert output.stat().st_size <= LIMIT
    with LogReader(output) as reader:  # not partial: the file is whole, indexed, with its stats
        assert reader.indexed and not reader.contents.cut
        assert any(m.name == "recording" for m in reader.contents.metadata)
    found = sequences(output)
    assert_prefixes(found, [topics.KINECT_DEPTH, topics.LASER_SAMPLE])
    assert len(found[topics.KINECT_DEPTH]) > 0.8 * LIMIT / len(image_payload(0, image)) - 2
    info = describe(output)
    assert not info["cut"] and info["messages"] == sum(map(len, found.values()))
    print(f"\nlimit {LIMIT} B: file {output.stat().st_size} B, {info['messages']} messages of "
          f"{2 * published} published")


WRITE_UNTIL_FULL = textwrap.dedent("""
    import resource, signal, sys
    from eventlog.files.writer import LogWriter
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
    writer = LogWriter(sys.argv[1])
    channel = writer.channel("eventlog/laser/sample", "eventlog.LaserSample")
    flushed = 0
    try:
        for seq in range(10**6):
            writer.write_bytes(channel, b'{{"header":{{"seq":%d,"stamp_ns":%d}},"pan_rad":0.1,"tilt_rad":0.2,'
                                        b'"range_m":%d.5}}' % (seq, seq, seq), seq, seq, seq)
            if seq % 50 == 49:
                writer.flush()
                flushed = seq + 1
    except OSError as e:
        kept = writer.abandon()
        print(flushed, kept, e.strerror)
""")


def test_a_failed_write_cuts_the_file_back_to_its_last_flush(tmp_path: Path) -> None:
    output = tmp_path / "full.mcap"
    limit = 150_000
    result = subprocess.run([sys.executable, "-c", WRITE_UNTIL_FULL.format(limit=limit), str(output)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    flushed, kept, reason = result.stdout.split(maxsplit=2)
    assert "too large" in reason.lower()
    assert output.stat().st_size == int(kept) <= limit
    with LogReader(output, partial=True) as reader:
        assert reader.contents.cut.startswith("the file is cut short")
        assert [m.sequence for m in reader.messages(raw=True)] == list(range(int(flushed)))
    result = run_cli("recover", output, "-o", tmp_path / "recovered.mcap")
    assert result.returncode == 0 and f"recovered {flushed} messages" in result.stdout


def test_a_scenario_run_stops_at_the_file_size_limit_without_waiting(tmp_path: Path) -> None:
    output = tmp_path / "scenario.mcap"
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "eventlog", "record", "--scenario", "teach", "--trials", "50",
                           "--seed", "3", "-o", str(output)], capture_output=True, text=True, timeout=120,
                          preexec_fn=_limit_file_size)
    elapsed = time.monotonic() - started
    assert done.returncode == 2, done.stderr
    announce, *rest = done.stderr.strip().splitlines()
    assert announce.startswith("recording scenario teach") and one_line("\n".join(rest))
    assert "file size limit (2000000 bytes) is reached" in rest[0]
    assert output.stat().st_size <= LIMIT
    with LogReader(output) as reader:
        assert reader.indexed and not reader.contents.cut
    assert elapsed < 60, f"the producers kept waiting for {elapsed:.0f} s after the recorder stopped"
