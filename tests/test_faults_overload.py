"""Fault 4: publishers faster than the disk.

A recorder process with a 32 MiB queue takes a flood of 0.64 MB depth payloads, far faster than it
can validate, compress and write them. The queue fills: drops are counted per topic, written in
the file's ``recording`` metadata and shown by ``info``; every published sample is either
recorded or counted as dropped; and the recorder's memory stays bounded: its Python objects
(tracemalloc) within the queue bytes plus the chunks being filled and compressed and two payloads, its resident
size (psutil) within those, the queue bytes again and 32 MiB of zenoh buffers and heap pages.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import psutil

from eventlog.bus.session import free_endpoint
from eventlog.files.compress import PENDING_PER_THREAD, default_threads
from eventlog.files.info import describe
from eventlog.files.writer import CHUNK_BYTES
from schemas import LaserSample, RawImage, topics
from tests.faults_support import ROOT, image_payload, laser_payload, publisher_to, tracked

QUEUE_BYTES = 32 * 1024 * 1024
FLOOD = 240
WIDTH = 600
WARM_UP = 12
RSS_SLACK = 32 * 2**20
"""Beyond the Python objects: zenoh's receive buffers and the heap's freed but unreturned pages."""

RECORDER = textwrap.dedent("""
    import dataclasses, json, signal, sys, threading, tracemalloc
    from eventlog.bus.session import open_session
    from eventlog.bus.recorder import Recorder
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    session = open_session([sys.argv[2]])
    recorder = Recorder(session, sys.argv[1], queue_bytes=int(sys.argv[3]))
    tracemalloc.start()
    sys.stderr.write("recording\\n"); sys.stderr.flush()
    stop.wait()
    stats = recorder.stop()
    session.close()
    print(json.dumps({"traced_peak": tracemalloc.get_traced_memory()[1],
                      "stats": {t: dataclasses.asdict(s) for t, s in stats.items()}}))
""")


def _sample_rss(process: psutil.Process, peak: list[int], done: threading.Event) -> None:
    while not done.is_set():
        try:
            peak[0] = max(peak[0], process.memory_info().rss)
        except psutil.NoSuchProcess:
            return
        done.wait(0.005)


def test_flood_fills_the_bounded_queue_and_counts_drops(tmp_path: Path) -> None:
    output = tmp_path / "flood.mcap"
    endpoint = free_endpoint()
    recorder = tracked(subprocess.Popen([sys.executable, "-c", RECORDER, str(output), endpoint, str(QUEUE_BYTES)],
                                        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    assert recorder.stderr.readline() == "recording\n"
    rng = np.random.default_rng(3)
    frames = [image_payload(seq, rng.integers(0, 65535, WIDTH * 400, dtype=np.uint16).tobytes(), width=WIDTH)
              for seq in range(FLOOD)]
    watched = psutil.Process(recorder.pid)
    with publisher_to(endpoint) as (_, publisher):
        for seq, frame in enumerate(frames):
            if seq == WARM_UP:  # the first frames at an easy pace: zenoh, zstd and the heap settle
                time.sleep(0.5)
                baseline = watched.memory_info().rss
                peak, done = [baseline], threading.Event()
                sampler = threading.Thread(target=_sample_rss, args=(watched, peak, done))
                sampler.start()
            publisher.publish_bytes(topics.KINECT_DEPTH, frame, RawImage.__schema__, "protobuf", seq)
            publisher.publish_bytes(topics.LASER_SAMPLE, laser_payload(seq), LaserSample.__schema__)
            if seq < WARM_UP:
                time.sleep(0.03)
        time.sleep(1.0)  # let the last samples arrive before the recorder stops listening
    recorder.send_signal(signal.SIGTERM)
    out, err = recorder.communicate(timeout=60)
    done.set()
    sampler.join()
    assert recorder.returncode == 0, err
    report = json.loads(out)
    stats = report["stats"]

    depth = stats[topics.KINECT_DEPTH]
    assert depth["dropped"] > 0 and depth["messages"] > 0
    assert depth["messages"] + depth["dropped"] == FLOOD
    laser = stats[topics.LASER_SAMPLE]
    assert laser["messages"] + laser["dropped"] == FLOOD
    info = {t["topic"]: t for t in describe(output)["topics"]}
    assert info[topics.KINECT_DEPTH]["losses"]["dropped"] == depth["dropped"]
    assert info[topics.KINECT_DEPTH]["messages"] == depth["messages"]

    frame_bytes = len(frames[0])
    # the queue; the chunk being filled and those compressing: their records and compressed data (each at most a
    # chunk and a payload); the payload being decoded and the one being copied in
    pending = PENDING_PER_THREAD * default_threads()
    live_bound = QUEUE_BYTES + (1 + 2 * pending) * (CHUNK_BYTES + frame_bytes) + 2 * frame_bytes
    resident_bound = live_bound + QUEUE_BYTES + RSS_SLACK  # and zenoh's copies of a queue's worth of samples
    growth = peak[0] - baseline
    print(f"\nflood of {FLOOD} x {frame_bytes / 1e6:.2f} MB: {depth['messages']} recorded, {depth['dropped']} dropped; "
          f"Python peak {report['traced_peak'] / 2**20:.1f} MiB (bound {live_bound / 2**20:.1f}); "
          f"peak RSS growth {growth / 2**20:.1f} MiB (bound {resident_bound / 2**20:.0f})")
    assert report["traced_peak"] <= live_bound
    assert growth <= resident_bound
