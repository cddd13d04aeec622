"""The simulated clock of a session: nanosecond stamps and per-topic header sequences."""

from __future__ import annotations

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
