"""The clock of a session: simulated nanosecond stamps on a UTC epoch, and per-topic header sequences."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Protocol

from schemas import Header

NS_PER_S = 1_000_000_000


def ns(seconds: float) -> int:
    """Simulated seconds as integer nanoseconds (rounded)."""
    return int(round(seconds * NS_PER_S))


def utc_ns(moment: datetime) -> int:
    """A timezone-aware datetime as integer UTC nanoseconds (exact to the microsecond)."""
    delta = moment - datetime(1970, 1, 1, tzinfo=UTC)
    return (delta.days * 86_400 + delta.seconds) * NS_PER_S + delta.microseconds * 1_000


def iso_utc(stamp_ns: int) -> str:
    """UTC nanoseconds as ISO 8601 with nanoseconds, e.g. ``2026-12-19T18:00:00.000000000Z``."""
    seconds, nanos = divmod(stamp_ns, NS_PER_S)
    return f"{datetime.fromtimestamp(seconds, UTC):%Y-%m-%dT%H:%M:%S}.{nanos:09d}Z"


class Stamper:
    """Hands out headers: each topic numbers its events 0, 1, 2, ... in the order they are stamped."""

    def __init__(self) -> None:
        self._seq: dict[str, int] = {}

    def header(self, topic: str, stamp_ns: int, frame_id: str = "") -> Header:
        """The next header on ``topic`` at simulated time ``stamp_ns``."""
        seq = self._seq.get(topic, 0)
        self._seq[topic] = seq + 1
        return Header(seq=seq, stamp_ns=stamp_ns, frame_id=frame_id)


class RobotSync(Protocol):
    """How a session waits for its robot (the runtime's gate on the bus): the robot's state at a trial's start,
    then the stamp at which it reports the trial done, after which the next trial may start."""

    def ready(self, stamp_ns: int) -> None: ...

    def done(self, trial: int) -> int: ...
