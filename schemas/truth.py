"""Ground truth on ``eventlog/truth/...``: evaluation may read it, no predicting consumer may."""

from __future__ import annotations

from ._base import Event
from .geometry import Pose, Vector3


class ShirtTruth(Event, kw_only=True):
    """The shirt of a teach trial: its pose, true collar box and the good grasp (u, v, z, theta)."""

    trial: int
    pose: Pose
    """Shirt frame in the world frame."""
    scale: float
    buttons: int
    collar_u0: int
    collar_v0: int
    collar_u1: int
    collar_v1: int
    grasp_u: float
    grasp_v: float
    grasp_z: float
    """Camera-frame depth of the good grasp, metres."""
    grasp_theta: float
    """Gripper yaw about the world vertical (the camera looks straight down it), radians."""
    grasp_position: Vector3
    """The good grasp in the world frame, metres."""


class ObjectTruth(Event, kw_only=True):
    """The target object of a laser trial and its pose in the world frame."""

    trial: int
    object_id: str
    name: str
    pose: Pose
    size: Vector3
    """Bounding-box extents, metres."""
