"""The Kinect's calibration and pose as a consumer last saw them, and grasps placed with them."""

from __future__ import annotations

from typing import Literal

import numpy as np

from schemas import CameraCalibration, Event, FrameTransform, GraspPoint, Header, topics
from schemas.conventions.rotations import wrap_half_turn
from schemas.conventions.transforms import vector3

from .camera import InputError, Intrinsics, Rigid

CAMERA_TOPICS = (topics.KINECT_CALIBRATION, topics.KINECT_POSE)


class CameraState:
    """Latest Kinect intrinsics and camera-to-world pose; ``take`` returns an error message or ''."""

    def __init__(self) -> None:
        self.intrinsics: Intrinsics | None = None
        self.pose: Rigid | None = None
        self.world_frame = "world"

    def take(self, event: Event) -> str:
        """Update from a calibration or pose event; the reason it is unusable, or ''."""
        try:
            if isinstance(event, CameraCalibration):
                self.intrinsics = Intrinsics.from_calibration(event)
            elif isinstance(event, FrameTransform):
                self.pose = Rigid.from_transform(event)
                self.world_frame = event.parent_frame_id or self.world_frame
        except InputError as e:
            return str(e)
        return ""

    def missing(self) -> str:
        """Which of calibration and pose has not arrived ('' when both are in)."""
        if self.intrinsics is None:
            return f"no camera calibration on {topics.KINECT_CALIBRATION}"
        if self.pose is None:
            return f"no camera pose on {topics.KINECT_POSE}"
        return ""

    def world(self, u: float, v: float, z: float) -> np.ndarray:
        """The world point seen at pixel (u, v) at camera depth z."""
        assert self.intrinsics is not None and self.pose is not None
        return self.pose.apply(self.intrinsics.back_project(u, v, z))

    def image(self, p_world: np.ndarray) -> tuple[float, float, float]:
        """Pixel (u, v) and camera depth z of a world point."""
        assert self.intrinsics is not None and self.pose is not None
        return self.intrinsics.project(self.pose.inverse_apply(p_world))

    def grasp(self, header: Header, trial: int, source: Literal["baseline", "var", "user"], u: float, v: float,
              z: float, theta: float, found: bool = True, reason: str = "") -> GraspPoint:
        """A grasp event at pixel (u, v), depth z, yaw theta, with its world position."""
        return GraspPoint(header=header, trial=trial, source=source, u=float(u), v=float(v), z=float(z),
                          theta=wrap_half_turn(theta), position=vector3(self.world(u, v, z)),
                          found=found, reason=reason)
