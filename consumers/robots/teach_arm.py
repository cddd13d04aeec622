"""The teach arm's planner (a Panda standing in for the paper's 7-DoF WAM): the baseline grasp and the filtered
teleoperation targets become joint trajectories by IK, the finger tap a gripper command.

The arm's own move to the baseline grasp is a minimum-jerk trajectory over ``move_s`` from the joints the robot
reported at the trial's start; teleoperation targets closer together than ``command_interval_s`` are merged
(the latest is taken, at 50 Hz) and each is reached at constant joint velocity within one interval. IK starts
from the last commanded joints. Grasp targets point the gripper straight down, its closing axis at the grasp's
yaw theta about the world vertical. A target IK cannot reach is reported on the skip topic and the arm keeps
its last target; so is a trial with no robot state.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Annotated

import msgspec
import numpy as np

from schemas import (
    Event,
    GraspPoint,
    GripperCommand,
    JointState,
    JointTrajectory,
    Pose,
    RobotCommand,
    TrialStart,
    topics,
)
from schemas.conventions.rotations import rotation
from schemas.conventions.transforms import array, homogeneous
from schemas.layout import TEACH_ARM_BASE
from schemas.teach import BASELINE_GRASP, TEACH_COMMAND

from ..base import Output
from ..teach.skips import TeachConsumer
from .panda import SPEC, URDF_PATH, Panda, PandaOwner
from .sim import connect
from .trajectory import constant_velocity_point, min_jerk_points

ROBOT = "teach_arm"
ARM_JOINTS = SPEC.joint_names[:len(SPEC.arm_joints)]


class TeachArmParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """How the teach arm's motions are planned."""

    move_s: Annotated[float, msgspec.Meta(gt=0.0, le=60.0)] = 2.0
    """Time to reach the baseline grasp (producers/teach.py ROBOT_MOVE)."""
    grasp_height_m: Annotated[float, msgspec.Meta(ge=0.0, le=1.0)] = 0.02
    """Sigma_G above the grasp point, so the finger tips (2 cm ahead of it) reach the cloth."""
    command_interval_s: Annotated[float, msgspec.Meta(gt=0.0, le=10.0)] = 0.02
    """Teleoperation targets closer together than this are merged."""
    ik_position_tol_m: Annotated[float, msgspec.Meta(gt=0.0, le=1.0)] = 0.01
    ik_orientation_tol_deg: Annotated[float, msgspec.Meta(gt=0.0, le=180.0)] = 5.0
    grip_force_n: Annotated[float, msgspec.Meta(gt=0.0, le=1000.0)] = 20.0
    settle_s: Annotated[float, msgspec.Meta(ge=0.0, le=60.0)] = 1.0
    """The robot keeps the closing fingers' dynamics running this long after the finger tap."""
    trajectory_hz: Annotated[float, msgspec.Meta(gt=0.0, le=1000.0)] = 50.0


def down_pose(position: np.ndarray, theta: float) -> np.ndarray:
    """Sigma_G pointing straight down at ``position``, closing axis x_G at yaw ``theta``
    (columns x_G = (cos, sin, 0), y_G = z_G x x_G, z_G = (0, 0, -1))."""
    c, s = math.cos(theta), math.sin(theta)
    return homogeneous(np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]]), position)


DOWN = down_pose(np.zeros(3), 0.0)[:3, :3]


class TeachArmPlanner(PandaOwner, TeachConsumer):
    """Plans the teach arm's motions and publishes them as trajectory and gripper commands."""

    name = "teach.arm"
    version = "2"
    model_files = (URDF_PATH,)
    Params = TeachArmParams
    params: TeachArmParams
    inputs = (topics.TRIAL, BASELINE_GRASP, TEACH_COMMAND, topics.TEACH_ARM_JOINTS)
    outputs = {topics.TEACH_ARM_TRAJECTORY: JointTrajectory, topics.TEACH_ARM_GRIPPER_COMMAND: GripperCommand}

    def __init__(self, params: msgspec.Struct | None = None, files: Mapping[str, bytes] | None = None) -> None:
        super().__init__(params, files)
        self._client: int | None = None
        self._arm: Panda | None = None
        self._state: JointState | None = None
        self._reset()

    def _reset(self) -> None:
        self._goal: np.ndarray | None = None
        """The joints last commanded this trial (None: take the robot's reported joints)."""
        self._pending: tuple[Pose, int] | None = None
        self._solved_ns = -(1 << 62)
        self._reported = False

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        if isinstance(event, TrialStart):
            self.start_trial(event)
            self._reset()
            return self.trial_left_out(event)
        if isinstance(event, JointState):
            if event.robot == ROBOT:
                self._state = event
            return ()
        if self.trial < 0:
            return ()
        stamp = event.header.stamp_ns
        if isinstance(event, GraspPoint) and event.source == "baseline" and event.trial == self.trial and event.found:
            target = down_pose(array(event.position) + np.array([0.0, 0.0, self.params.grasp_height_m]), event.theta)
            return self._move(topic, target, stamp, own=True)
        if isinstance(event, RobotCommand) and event.robot == ROBOT and event.trial == self.trial:
            if event.kind == "move_to" and event.target is not None:
                self._pending = (event.target, stamp)
                if stamp - self._solved_ns >= round(self.params.command_interval_s * 1e9):
                    return self._follow(topic)
            elif event.kind == "close_gripper":
                return [*self._follow(topic), (topics.TEACH_ARM_GRIPPER_COMMAND, GripperCommand(
                    header=self.header(topics.TEACH_ARM_GRIPPER_COMMAND, stamp), robot=ROBOT, trial=self.trial,
                    close=True, max_effort=self.params.grip_force_n, settle_s=self.params.settle_s, last=True))]
        return ()

    def _follow(self, topic: str) -> list[Output]:
        """Move to the latest teleoperation target, if one is waiting."""
        if self._pending is None:
            return []
        (pose, stamp_ns), self._pending = self._pending, None
        self._solved_ns = stamp_ns
        return self._move(topic, self._grasp_target(pose), stamp_ns, own=False)

    def _grasp_target(self, pose: Pose) -> np.ndarray:
        """Sigma_G for a teleoperation target: its yaw on the straight-down gripper, raised to grasp height;
        NaN where the pose is not finite or its quaternion is zero."""
        q, p = pose.orientation, pose.position
        values = np.array([q.x, q.y, q.z, q.w, p.x, p.y, p.z], dtype=float)
        if not np.all(np.isfinite(values)) or not np.any(values[:4]):
            return np.full((4, 4), np.nan)
        return homogeneous(rotation(q) @ DOWN, array(p) + np.array([0.0, 0.0, self.params.grasp_height_m]))

    def _move(self, topic: str, target: np.ndarray, stamp_ns: int, own: bool) -> list[Output]:
        """A trajectory to the IK solution of ``target``: minimum-jerk for the arm's own moves, at constant
        velocity for teleoperation; a skip report (once a trial) when there is none."""
        start = self._start()
        if isinstance(start, str):
            return self._once(topic, start, stamp_ns)
        if not np.all(np.isfinite(target)):
            return self._once(topic, "a target that is not finite is ignored", stamp_ns)
        solution = self._model().ik(target, start, restarts=own)
        if not solution.within(self.params.ik_position_tol_m, math.radians(self.params.ik_orientation_tol_deg)):
            return self._once(topic, f"IK found no joints within {self.params.ik_position_tol_m * 100:.0f} cm of a "
                                     f"target (best {solution.position_error * 100:.1f} cm): the arm keeps its last "
                                     "target", stamp_ns)
        self._goal = solution.q
        if own:
            points = min_jerk_points([start, solution.q], self.params.move_s, self.params.trajectory_hz)
        else:
            points = [constant_velocity_point(start, solution.q, self.params.command_interval_s)]
        return [(topics.TEACH_ARM_TRAJECTORY, JointTrajectory(
            header=self.header(topics.TEACH_ARM_TRAJECTORY, stamp_ns, "world"), robot=ROBOT, trial=self.trial,
            joint_names=list(ARM_JOINTS), points=points, purpose="move" if own else "follow"))]

    def _start(self) -> np.ndarray | str:
        """Where the next motion starts: the last commanded joints, else the robot's reported ones."""
        if self._goal is not None:
            return self._goal
        if self._state is None:
            return f"no robot state on {topics.TEACH_ARM_JOINTS}: the arm cannot be planned"
        values = dict(zip(self._state.names, self._state.position))
        if not all(n in values and math.isfinite(values[n]) for n in ARM_JOINTS):
            return f"bad robot state on {topics.TEACH_ARM_JOINTS}: the arm's joints are missing or not finite"
        return np.array([values[n] for n in ARM_JOINTS])

    def _once(self, topic: str, reason: str, stamp_ns: int) -> list[Output]:
        if self._reported:
            return []
        self._reported = True
        return [self.skip(topic, f"{reason} (reported once a trial)", stamp_ns)]

    def _model(self) -> Panda:
        """The planner's kinematic model of the arm: the arm alone, where it stands."""
        if self._arm is None:
            self._client = connect(0.004)
            self._arm = Panda(self._client, TEACH_ARM_BASE)
        return self._arm
