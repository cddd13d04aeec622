"""The simulated clock of a session: nanosecond stamps and per-topic header sequences."""

from __future__ import annotations

from typing import Protocol

from schemas import Header

NS_PER_S = 1_000_000_000


def ns(seconds: float) -> int:
    """Simulated seconds as integer nanoseconds (rounded)."""
    return int(round(seconds * NS_PER_S))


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
