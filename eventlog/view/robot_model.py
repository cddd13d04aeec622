"""Robot bodies rebuilt in a pybullet DIRECT client from their joint states: link shapes and link poses.

The mobile manipulator is built by the robot model both its planner and its simulated driver use, so the view
draws exactly the body that was simulated; its JointState carries the base pose as the ``base_x``, ``base_y``,
``base_yaw`` joints.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as pb
import rerun as rr

from consumers.robots.arm import Arm
from consumers.robots.manipulator import BASE_JOINT_NAMES, MobileManipulator, robot_frame
from consumers.robots.mobile import ROBOT_FRAME
from consumers.robots.panda import Panda
from consumers.robots.sim import connect, disconnect
from consumers.robots.teach_arm import ROBOT as TEACH_ROBOT
from schemas.conventions.rotations import quaternion
from schemas.layout import TEACH_ARM_BASE


def _teach_arm_frame(_: Sequence[float]) -> np.ndarray:
    frame = np.eye(4)
    frame[:3, 3] = TEACH_ARM_BASE
    return frame


BUILDERS: dict[str, Callable[[int], Arm]] = {"mobile_manipulator": MobileManipulator,
                                             TEACH_ROBOT: lambda client: Panda(client, TEACH_ARM_BASE)}
"""Robot name (JointState.robot) -> the builder of its body in a client."""
FRAMES: dict[str, tuple[str, Callable[[Sequence[float]], np.ndarray]]] = {
    "mobile_manipulator": (ROBOT_FRAME, robot_frame), TEACH_ROBOT: ("teach_arm_base", _teach_arm_frame)}
"""Robot name -> the name of its robot frame (Sigma_R, where its arm targets are given) and that frame's 4x4
pose in the world for a base pose (x, y, yaw)."""
TIME_STEP = 1.0 / 240.0
"""The client only does kinematics; any step works."""
BASE = -1
"""pybullet's link index of a body's base."""


@dataclass(frozen=True)
class LinkPose:
    """A link's frame in the world: translation and quaternion (x, y, z, w)."""

    link: int
    translation: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]


class RobotBody:
    """One robot's body in its own DIRECT client; ``pose`` sets joints and returns every link's world frame."""

    def __init__(self, robot: str):
        self.client = connect(TIME_STEP)
        try:
            self.arm = BUILDERS[robot](self.client)
        except BaseException:
            disconnect(self.client)
            raise
        spec = self.arm.spec
        self.joints = dict(zip(spec.joint_names, spec.arm_joints + spec.finger_joints))
        self.links = list(range(pb.getNumJoints(self.arm.body, physicsClientId=self.client)))
        self._link_names = {BASE: "base", **{j: n for n, j in self.joints.items()}}
        self.frame_name, self._frame = FRAMES[robot]
        self.base = [0.0, 0.0, 0.0]
        """The base pose (x, y, yaw) last set."""
        self._frame_pose: tuple[tuple[float, ...], LinkPose] = ((), LinkPose(BASE, (0.0, 0.0, 0.0),
                                                                              (0.0, 0.0, 0.0, 1.0)))

    def frame_pose(self) -> LinkPose:
        """The robot frame (Sigma_R) in the world for the base pose last set."""
        base = tuple(self.base)
        if base != self._frame_pose[0]:
            t = self._frame(base)
            q = quaternion(t[:3, :3])
            translation = (float(t[0, 3]), float(t[1, 3]), float(t[2, 3]))
            self._frame_pose = base, LinkPose(BASE, translation, (q.x, q.y, q.z, q.w))
        return self._frame_pose[1]

    def link_name(self, link: int) -> str:
        """A link is named after the joint that moves it; the base is ``base``."""
        return self._link_names.get(link, f"link{link}")

    def shapes(self) -> dict[int, list[Any]]:
        """The visual shapes of each link as rerun archetypes in the link's frame."""
        found: dict[int, list[Any]] = {}
        for shape in pb.getVisualShapeData(self.arm.body, physicsClientId=self.client):
            link, kind, dims, position, orientation, rgba = shape[1], shape[2], shape[3], shape[5], shape[6], shape[7]
            color = [int(round(255 * c)) for c in rgba]
            archetype: Any
            if kind == pb.GEOM_BOX:
                archetype = rr.Boxes3D(half_sizes=[np.asarray(dims) / 2], centers=[position], quaternions=[orientation],
                                       colors=[color], fill_mode="solid")
            elif kind == pb.GEOM_CYLINDER:
                archetype = rr.Cylinders3D(lengths=[dims[0]], radii=[dims[1]], centers=[position],
                                           quaternions=[orientation], colors=[color], fill_mode="solid")
            elif kind == pb.GEOM_SPHERE:
                archetype = rr.Ellipsoids3D(half_sizes=[[dims[0]] * 3], centers=[position], colors=[color],
                                            fill_mode="solid")
            else:
                continue
            found.setdefault(link, []).append(archetype)
        return found

    def pose(self, names: Sequence[str], positions: Sequence[float]) -> list[LinkPose]:
        """Put the joints (and base) at ``positions``; the world frame of the base and of every link."""
        values = dict(zip(names, positions))
        if isinstance(self.arm, MobileManipulator) and all(n in values for n in BASE_JOINT_NAMES):
            self.arm.drive_to([values[n] for n in BASE_JOINT_NAMES])
            self.base = [values[n] for n in BASE_JOINT_NAMES]
        for name, joint in self.joints.items():
            if name in values:
                pb.resetJointState(self.arm.body, joint, float(values[name]), physicsClientId=self.client)
        position, orientation = pb.getBasePositionAndOrientation(self.arm.body, physicsClientId=self.client)
        poses = [LinkPose(BASE, tuple(position), tuple(orientation))]
        states = pb.getLinkStates(self.arm.body, self.links, computeForwardKinematics=True,
                                  physicsClientId=self.client)
        poses += [LinkPose(link, tuple(s[4]), tuple(s[5])) for link, s in zip(self.links, states)]
        return poses

    def close(self) -> None:
        disconnect(self.client)
