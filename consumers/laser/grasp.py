"""Drag point group -> grasp pose: Gp, R_Obj and the grasp-part region (paper Sec. 3.3-3.4)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import msgspec
import numpy as np

from schemas import Event, FrameTransform, Header, Pose, topics
from schemas.conventions.rotations import quaternion
from schemas.conventions.transforms import checked_transform, homogeneous, matrix_pose, vector3
from schemas.laser import DragPoints, LaserGrasp

from ..base import Consumer, Output
from .instruction import Instruction, InstructionParams, drag_rng, instruct


class LaserGraspPose(Consumer):
    """Cleans each drag's spots, fits the plane, closes the region and derives the grasp frame.

    The pose is in the pan-tilt frame; with the pan-tilt pose (``topics.LASER_POSE``) it is also
    given in the world frame. A drag that fixes no grasp gives ``found=False`` and the reason.
    """

    name = "laser.grasp"
    version = "1"
    Params = InstructionParams
    params: InstructionParams
    inputs = (topics.LASER_POSE, topics.LASER_DRAG)
    outputs = {topics.LASER_GRASP: LaserGrasp}

    def __init__(self, params: msgspec.Struct | None = None, files: Mapping[str, bytes] | None = None) -> None:
        super().__init__(params, files)
        self._world_from_laser: np.ndarray | None = None

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        if isinstance(event, FrameTransform):
            self._world_from_laser = checked_transform(event)
            return ()
        if not isinstance(event, DragPoints):
            return ()
        points = np.array([[p.x, p.y, p.z] for p in event.points], dtype=float).reshape(-1, 3)
        result = instruct(points, event.mode, self.params, drag_rng(self.params.seed, event.trial, event.header.seq))
        grasp = _grasp_event(result, event, self._world_from_laser,
                             self.header(topics.LASER_GRASP, event.header.stamp_ns, event.header.frame_id))
        return [(topics.LASER_GRASP, grasp)]


def _grasp_event(result: Instruction, drag: DragPoints, world_from_laser: np.ndarray | None,
                 header: Header) -> LaserGrasp:
    """The grasp event of one drag's instruction; the world pose needs the pan-tilt pose."""
    rot = result.rotation
    pose = Pose(vector3(result.grasp_point), quaternion(rot)) if rot is not None else Pose(vector3(result.grasp_point))
    world_pose = None
    if rot is not None and world_from_laser is not None:
        world_pose = matrix_pose(world_from_laser @ homogeneous(rot, result.grasp_point))
    return LaserGrasp(
        header=header, trial=drag.trial, object_id=drag.object_id, mode=drag.mode,
        found=result.found, reason=result.reason, pose=pose, world_pose=world_pose,
        rotation=[] if rot is None else [float(v) for v in rot.ravel()],
        start=vector3(result.start), end=vector3(result.end), plane_normal=vector3(result.normal),
        plane_rms_m=result.rms, region=[vector3(p) for p in result.contour], region_area_m2=result.area,
        points=result.points, outliers=result.outliers,
    )
