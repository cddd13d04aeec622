"""Events that structure a session: where each trial starts."""

from __future__ import annotations

from typing import Literal

from ._base import Event


class TrialStart(Event, kw_only=True):
    """Marks the start of a trial; every event after it, up to the next, belongs to it."""

    trial: int
    scenario: Literal["teach", "laser"]
    buttons: int = 0
    """Teach: shirt buttons closed (1 or 2)."""
    object_id: str = ""
    """Laser: the target object, "A" to "L"."""
    drag_mode: Literal["right", "left", ""] = ""
    """Laser: the drag strategy the user applies."""
