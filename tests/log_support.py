"""Helpers of the event log tests: small events, logs written from them, their sequence numbers."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter
from schemas import Event, Header, LaserButton, LaserSample, LeapGesture, Vector3, topics

START_NS = 1_000_000_000


def laser(seq: int, stamp_ns: int, frame_id: str = "laser") -> LaserSample:
    """A laser sample whose values follow from ``seq``."""
    return LaserSample(header=Header(seq=seq, stamp_ns=stamp_ns, frame_id=frame_id), pan_rad=0.01 * seq,
                       tilt_rad=-0.25, range_m=1.0 + 0.001 * seq)


def gesture(seq: int, stamp_ns: int) -> LeapGesture:
    return LeapGesture(header=Header(seq=seq, stamp_ns=stamp_ns, frame_id="leap"), kind="key_tap", finger=1,
                       position=Vector3(1.0, 2.0, float(seq)))


def button(seq: int, stamp_ns: int) -> LaserButton:
    return LaserButton(header=Header(seq=seq, stamp_ns=stamp_ns), pressed=seq % 2 == 0, mode="right")


def stream(count: int, period_ns: int, start_ns: int = START_NS) -> list[tuple[str, Event]]:
    """Laser samples every ``period_ns`` and a Leap gesture every tenth, in stamp order."""
    events: list[tuple[str, Event]] = []
    for seq in range(count):
        stamp = start_ns + seq * period_ns
        events.append((topics.LASER_SAMPLE, laser(seq, stamp)))
        if seq % 10 == 0:
            events.append((topics.LEAP_GESTURE, gesture(seq // 10, stamp)))
    return events


def write_log(path: Path, events: Iterable[tuple[str, Event]]) -> Path:
    """A log of ``events`` written with ``LogWriter`` (log time = header stamp)."""
    with LogWriter(path) as writer:
        for topic, event in events:
            writer.write(topic, event)
    return path


def sequences(path: Path, partial: bool = False) -> dict[str, list[int]]:
    """Each topic's message sequence numbers in log order."""
    found: dict[str, list[int]] = {}
    with LogReader(path, partial=partial) as reader:
        for m in reader.messages(raw=True):
            found.setdefault(m.topic, []).append(m.sequence)
    return found
