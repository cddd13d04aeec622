"""The sensor set at its real rates, as synthetic streams: what the soak records and fault tests publish.

Kinect depth 640x480 16UC1 at 30 Hz (a pool of noisy frames of one table-and-shirt scene, from
``bench.record``), Leap Motion hand frames at ~110 Hz and laser range samples at 100 Hz (rates from
``producers/``). The events have the real schemas and sizes; stamps are simulated time, seq / rate,
so a stream restarted with ``first_seq`` carries on where it would have been.

``python -m eventlog.bench.sensors --connect EP --sensors depth,hand,laser --seconds S`` publishes
them from a process of its own and prints the counts sent as JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from eventlog.bench.record import depth_surface, kinect_depth
from eventlog.bus.session import EventPublisher, open_session
from eventlog.files.codec import encode, message_encoding
from eventlog.runtime.recording import wait_until_connected
from producers import kinect, laser, leap
from schemas import Header, LaserSample, LeapFrame, RawImage, topics

DEPTH_POOL = 8
"""Distinct depth frames cycled through (each with its own noise)."""


@dataclass(frozen=True)
class Stream:
    """One sensor's events: ``payload(seq)`` is the encoded event number ``seq``."""

    name: str
    topic: str
    rate_hz: float
    schema: str
    payload: Callable[[int], bytes]


def _depth(seed: int) -> Callable[[int], bytes]:
    rng = np.random.default_rng(seed)
    surface = depth_surface(rng)
    pool = [kinect_depth(surface, rng).tobytes() for _ in range(DEPTH_POOL)]

    def payload(seq: int) -> bytes:
        header = Header(seq=seq, stamp_ns=round(seq * 1e9 / kinect.RATE_HZ), frame_id=kinect.FRAME_ID)
        return encode(RawImage(header=header, width=kinect.WIDTH, height=kinect.HEIGHT, encoding="16UC1",
                               step=2 * kinect.WIDTH, data=pool[seq % DEPTH_POOL]))
    return payload


def _hand(seed: int) -> Callable[[int], bytes]:
    rng = np.random.default_rng(seed)

    def payload(seq: int) -> bytes:
        t = seq / leap.RATE_HZ
        palm = np.array([60 * math.sin(0.5 * t), 200 + 20 * math.sin(0.3 * t), 40 * math.cos(0.5 * t)])
        palm += rng.normal(0.0, leap.DYNAMIC_SIGMA_MM, 3)
        tips = palm + leap.FINGER_OFFSETS_MM[:, [1, 2, 0]] * np.array([1.0, -1.0, -1.0])
        frame: LeapFrame = leap.leap_frame(Header(seq=seq, stamp_ns=round(t * 1e9), frame_id=leap.FRAME_ID), palm,
                                           np.array([0.0, 0.0, -1.0]), np.array([0.0, -1.0, 0.0]), tips, 0.0, 0.0)
        return encode(frame)
    return payload


def _laser(seed: int) -> Callable[[int], bytes]:
    rng = np.random.default_rng(seed)

    def payload(seq: int) -> bytes:
        t = seq / laser.RATE_HZ
        return encode(LaserSample(header=Header(seq=seq, stamp_ns=round(t * 1e9), frame_id="laser"),
                                  pan_rad=round(0.3 * math.sin(0.4 * t), 5),
                                  tilt_rad=round(-0.5 + 0.1 * math.sin(t), 5),
                                  range_m=round(0.9 + 0.05 * math.sin(2 * t) + float(rng.normal(0, 0.002)), 3)))
    return payload


MAKERS: dict[str, tuple[str, float, str, Callable[[int], Callable[[int], bytes]]]] = {
    "depth": (topics.KINECT_DEPTH, kinect.RATE_HZ, RawImage.__schema__, _depth),
    "hand": (topics.LEAP_HAND, leap.RATE_HZ, LeapFrame.__schema__, _hand),
    "laser": (topics.LASER_SAMPLE, laser.RATE_HZ, LaserSample.__schema__, _laser),
}
"""Sensor name -> (topic, rate Hz, schema, payload maker from a seed)."""
SENSOR_SET = ("depth", "hand", "laser")


def streams(names: Sequence[str] = SENSOR_SET, seed: int = 0, topic: str | None = None) -> list[Stream]:
    """The named streams; ``topic`` puts a single one on another topic."""
    unknown = [n for n in names if n not in MAKERS]
    if unknown:
        raise ValueError(f"unknown sensor {', '.join(unknown)} (known: {', '.join(MAKERS)})")
    if topic is not None and len(names) != 1:
        raise ValueError("a topic can be given for one sensor only")
    seeds = np.random.SeedSequence(seed).spawn(len(names))
    return [Stream(name, topic or MAKERS[name][0], MAKERS[name][1], MAKERS[name][2],
                   MAKERS[name][3](int(s.generate_state(1)[0]))) for name, s in zip(names, seeds)]


def publish_at_rates(publisher: EventPublisher, selected: Sequence[Stream], seconds: float,
                     stop: threading.Event | None = None, first_seq: int = 0) -> dict[str, int]:
    """Publish every stream at its rate for ``seconds`` (or until ``stop``); the counts sent per topic.

    Each event is due at ``start + (seq - first_seq) / rate``; a late publisher catches up without sleeping.
    """
    stop = stop or threading.Event()
    sent = {s.topic: 0 for s in selected}
    start = time.monotonic()
    while not stop.is_set():
        due, stream = min(((start + sent[s.topic] / s.rate_hz, s) for s in selected), key=lambda d: d[0])
        if due - start >= seconds:
            break
        delay = due - time.monotonic()
        if delay > 0 and stop.wait(delay):
            break
        seq = first_seq + sent[stream.topic]
        publisher.publish_bytes(stream.topic, stream.payload(seq), stream.schema, message_encoding(stream.schema), seq)
        sent[stream.topic] += 1
    return sent


def main(argv: Sequence[str] | None = None) -> None:
    """Publish the sensor set from this process until ``--seconds`` pass or SIGTERM/SIGINT."""
    parser = argparse.ArgumentParser(prog="python -m eventlog.bench.sensors", description=__doc__.split("\n\n")[0])
    parser.add_argument("--connect", action="append", required=True, help="zenoh endpoint (repeatable)")
    parser.add_argument("--sensors", default=",".join(SENSOR_SET), help="comma-separated: depth, hand, laser")
    parser.add_argument("--topic", help="publish the one sensor given on this topic")
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--first-seq", type=int, default=0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        selected = streams(args.sensors.split(","), args.seed, args.topic)
    except ValueError as e:
        parser.error(str(e))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    session = open_session([], args.connect)
    publisher = EventPublisher(session)
    try:
        wait_until_connected(session)
        sys.stderr.write("publishing\n")
        sys.stderr.flush()
        sent = publish_at_rates(publisher, selected, args.seconds, stop, args.first_seq)
    finally:
        publisher.close()
        session.close()
    sys.stdout.write(json.dumps(sent) + "\n")


if __name__ == "__main__":
    main()
