"""Robot state and command events, shared by both experiments' arms."""

from __future__ import annotations

from typing import Literal

from ._base import Event
from .geometry import Pose


class JointState(Event, kw_only=True):
    """Joint positions (rad or m), velocities and efforts, in ``names`` order."""

    robot: str
    names: list[str]
    position: list[float]
    velocity: list[float]
    effort: list[float]


class RobotCommand(Event, kw_only=True):
    """One command to a robot. ``target`` is in ``header.frame_id`` where the kind needs one."""

    robot: str
    kind: Literal["move_base", "move_to", "approach", "close_gripper", "open_gripper", "lift", "stop"]
    trial: int
    target: Pose | None = None
    value: float = 0.0
    """Kind-specific scalar: lift height (m), gripper force threshold (N), base distance (m)."""
