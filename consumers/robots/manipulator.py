"""The laser experiment's mobile manipulator as one pybullet multibody built from primitives.

A box platform (the kinematic base: static, driven by setting its pose), a 6-joint arm (shoulder
yaw and pitch, elbow, spherical wrist; the paper's arm has 5 degrees of freedom, Shintani et al.
2021 Sec. 4.1) and a slim parallel gripper opening to 12 cm (its hand only 2.4 cm thick, so a side
grasp clears the table a few centimetres below the grasp point). The base pose (x, y, yaw) is the
robot frame Sigma_R (the arm's first joint) projected on the floor; Sigma_R sits MOUNT_HEIGHT up.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
import pybullet as pb

from schemas.conventions.rotations import xyzw, yaw_matrix, yaw_quaternion
from schemas.conventions.transforms import homogeneous

from .arm import Arm, ArmSpec
from .sim import connect, disconnect

MOUNT_HEIGHT = 0.2
"""Arm base above the floor, m: just under the 0.22 m table top, so targets sit below the shoulder."""
PLATFORM_HALF = (0.25, 0.2, 0.5 * MOUNT_HEIGHT)
ARM_FORWARD = 0.15
"""The arm stands this far ahead of the platform centre (0.1 m behind its front edge)."""
FINGER_TRAVEL = 0.06
TOOL_OFFSET = 0.08
"""Sigma_G ahead of the hand joint: the fingers span 0.03-0.10 m, so 2 cm behind their tips."""

# link: (parent, joint origin in the parent frame, joint type, axis, shape, dims, shape centre, mass)
_LINKS = (
    (0, (ARM_FORWARD, 0.0, PLATFORM_HALF[2]), pb.JOINT_REVOLUTE, (0, 0, 1), pb.GEOM_CYLINDER, (0.06, 0.12),
     (0, 0, 0.06), 3.0),
    (1, (0.0, 0.0, 0.12), pb.JOINT_REVOLUTE, (0, 1, 0), pb.GEOM_BOX, (0.035, 0.035, 0.2), (0, 0, 0.2), 3.0),
    (2, (0.0, 0.0, 0.40), pb.JOINT_REVOLUTE, (0, 1, 0), pb.GEOM_BOX, (0.03, 0.03, 0.175), (0, 0, 0.175), 2.0),
    (3, (0.0, 0.0, 0.35), pb.JOINT_REVOLUTE, (0, 0, 1), pb.GEOM_CYLINDER, (0.025, 0.05), (0, 0, 0.025), 0.8),
    (4, (0.0, 0.0, 0.05), pb.JOINT_REVOLUTE, (0, 1, 0), pb.GEOM_CYLINDER, (0.015, 0.06), (0, 0, 0.03), 0.6),
    (5, (0.0, 0.0, 0.06), pb.JOINT_REVOLUTE, (0, 0, 1), pb.GEOM_BOX, (0.012, 0.075, 0.015), (0, 0, 0.015), 0.5),
    (6, (0.0, 0.0, 0.03), pb.JOINT_PRISMATIC, (0, 1, 0), pb.GEOM_BOX, (0.01, 0.006, 0.035), (0, 0.006, 0.035), 0.05),
    (6, (0.0, 0.0, 0.03), pb.JOINT_PRISMATIC, (0, -1, 0), pb.GEOM_BOX, (0.01, 0.006, 0.035), (0, -0.006, 0.035), 0.05),
)
FINGER_LINKS = (6, 7)
BASE_JOINT_NAMES = ("base_x", "base_y", "base_yaw")
"""The base pose (x, y, yaw) as the first three joints of the robot's JointState."""
SPEC = ArmSpec(
    arm_joints=(0, 1, 2, 3, 4, 5), finger_joints=FINGER_LINKS, hand_link=5, tool_offset=TOOL_OFFSET,
    finger_travel=FINGER_TRAVEL, home=(0.0, -0.3, 2.2, 0.0, 1.2, 0.0),
    joint_names=("shoulder_yaw", "shoulder_pitch", "elbow", "wrist_roll", "wrist_pitch", "hand_roll",
                 "finger_left", "finger_right"),
    limits=tuple((-math.radians(a), math.radians(a)) for a in (170, 120, 160, 175, 165, 175)),
    max_force=(200.0, 200.0, 150.0, 40.0, 40.0, 20.0),
)


def finger_corners(opening: float) -> np.ndarray:
    """The corners (16, 3) of both fingers in Sigma_G with each finger ``opening`` from the centre.

    Finger boxes from _LINKS: the hand axes map to Sigma_G as x_hand = -y_G, y_hand = x_G, z_hand = z_G.
    """
    corners = []
    for link, side in zip(FINGER_LINKS, (1.0, -1.0)):
        joint, half, centre = _LINKS[link][1], np.asarray(_LINKS[link][5]), _LINKS[link][6]
        for hx in (-half[0], half[0]):
            for hy in (-half[1], half[1]):
                for hz in (-half[2], half[2]):
                    corners.append((side * opening + centre[1] + hy, -(centre[0] + hx),
                                    joint[2] + centre[2] + hz - TOOL_OFFSET))
    return np.array(corners)


def robot_frame(base: Sequence[float]) -> np.ndarray:
    """Sigma_R in the world as a 4x4 transform for a base pose (x, y, yaw)."""
    x, y, yaw = base
    return homogeneous(yaw_matrix(yaw), np.array([x, y, MOUNT_HEIGHT]))


def footprint(base: Sequence[float]) -> np.ndarray:
    """The platform's four floor corners (4, 2) in the world for a base pose (x, y, yaw)."""
    hx, hy = PLATFORM_HALF[0], PLATFORM_HALF[1]
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]]) - [ARM_FORWARD, 0.0]
    return local @ yaw_matrix(base[2])[:2, :2].T + [base[0], base[1]]


class MobileManipulator(Arm):
    """The platform, arm and gripper in one client; ``drive_to`` sets the base pose."""

    def __init__(self, client: int, base: Sequence[float] = (0.0, 0.0, 0.0)):
        grey, dark = [0.3, 0.3, 0.35, 1.0], [0.15, 0.15, 0.15, 1.0]
        shapes, visuals = [], []
        for _, _, _, _, kind, dims, centre, _ in _LINKS:
            size = dict(halfExtents=list(dims)) if kind == pb.GEOM_BOX else dict(radius=dims[0], height=dims[1])
            length = {} if kind == pb.GEOM_BOX else dict(height=dims[1])
            shapes.append(pb.createCollisionShape(kind, collisionFramePosition=list(centre), physicsClientId=client,
                                                  **{k: v for k, v in size.items() if k != "height"}, **length))
            visuals.append(pb.createVisualShape(kind, visualFramePosition=list(centre), rgbaColor=dark,
                                                physicsClientId=client,
                                                **{k: v for k, v in size.items() if k != "height"},
                                                **({} if kind == pb.GEOM_BOX else dict(length=dims[1]))))
        body = pb.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=pb.createCollisionShape(pb.GEOM_BOX, halfExtents=list(PLATFORM_HALF),
                                                            physicsClientId=client),
            baseVisualShapeIndex=pb.createVisualShape(pb.GEOM_BOX, halfExtents=list(PLATFORM_HALF), rgbaColor=grey,
                                                      physicsClientId=client),
            linkMasses=[link[7] for link in _LINKS], linkCollisionShapeIndices=shapes,
            linkVisualShapeIndices=visuals, linkPositions=[list(link[1]) for link in _LINKS],
            linkOrientations=[[0.0, 0.0, 0.0, 1.0]] * len(_LINKS),
            linkInertialFramePositions=[list(link[6]) for link in _LINKS],
            linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * len(_LINKS),
            linkParentIndices=[link[0] for link in _LINKS], linkJointTypes=[link[2] for link in _LINKS],
            linkJointAxis=[list(link[3]) for link in _LINKS], physicsClientId=client,
        )
        super().__init__(client, body, SPEC)
        self.drive_to(base)

    def drive_to(self, base: Sequence[float]) -> None:
        """Put the base at (x, y, yaw): Sigma_R over (x, y), heading yaw."""
        x, y, yaw = base
        centre = np.array([x, y, PLATFORM_HALF[2]]) - ARM_FORWARD * np.array([math.cos(yaw), math.sin(yaw), 0.0])
        self.set_base(centre.tolist(), list(xyzw(yaw_quaternion(yaw))))


@functools.cache
def max_reach() -> float:
    """max ||R p_G(q)|| of the arm (paper Eq. 3): every joint offset lies along its link's z axis, so the
    straight arm (all joints at zero) is the farthest Sigma_G gets from Sigma_R."""
    client = connect(0.004)
    try:
        arm = MobileManipulator(client)
        return float(np.linalg.norm(arm.fk(np.zeros(len(SPEC.arm_joints)))[:3, 3] - arm.base_origin()))
    finally:
        disconnect(client)
