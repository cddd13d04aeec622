"""Grasp points in the image and in the world, shared by the teach producers and consumers."""

from __future__ import annotations

from typing import Literal

from ._base import Event
from .geometry import Vector3


class GraspPoint(Event, kw_only=True):
    """A grasp on the shirt: pixel (u, v), camera depth z (m), gripper yaw theta (rad)
    about the world vertical, the direction of the closing axis, wrapped to [-pi/2, pi/2).

    ``position`` is the same grasp in the world (robot) frame, metres. ``found`` is False
    when the source could not place a grasp (e.g. outside the collar box); ``reason`` says why.
    """

    trial: int
    source: Literal["baseline", "var", "user"]
    u: float
    v: float
    z: float
    theta: float
    position: Vector3
    found: bool = True
    reason: str = ""
