"""How a session waits for its robot between trials (the runtime's gate on the bus implements it)."""

from __future__ import annotations

from typing import Protocol


class RobotSync(Protocol):
    """The robot's state at a trial's start, then the stamp at which it reports the trial done, after which the
    next trial may start (simulated nanoseconds, as the session stamps its events)."""

    def ready(self, stamp_ns: int) -> None: ...

    def done(self, trial: int) -> int: ...
