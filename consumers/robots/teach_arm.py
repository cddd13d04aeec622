"""The teach experiment's arm (a Panda standing in for the paper's 7-DoF WAM): it goes to the baseline
grasp, follows the filtered teleoperation targets and closes its gripper at the finger tap.

The arm acts on the simulated clock of its inputs: each input event first advances the physics to its
stamp, so every JointState is stamped no later than the event that follows it. Grasp targets point
the gripper straight down, its closing axis at the grasp's yaw theta about the world vertical.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import msgspec
import numpy as np
import pybullet as pb

from producers.scenes.objects import TABLE_HEIGHT, build_table
from schemas import Event, GraspPoint, JointState, Pose, RobotCommand, TrialStart, topics
from schemas.teach import BASELINE_GRASP, TEACH_COMMAND

from ..base import Consumer, Output
from ..laser.transforms import array, homogeneous, matrix_pose, rotation
from .arm import min_jerk
from .panda import SPEC, Panda
from .sim import connect, disconnect

ROBOT = "teach_arm"


class TeachArmParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The arm stands on the teach table (producers/teach.py: 1.4 x 1.0 m at the origin)."""

    base: tuple[float, float, float] = (-0.3, 0.0, TABLE_HEIGHT)
    """On the table top, about 0.5 m from where the shirts' collars lie (x 0.2-0.3 m)."""
    table_size: tuple[float, float] = (1.4, 1.0)
    time_step_s: float = 0.004
    joint_state_hz: float = 50.0
    move_s: float = 2.0
    """Time to reach the baseline grasp (producers/teach.py ROBOT_MOVE)."""
    grasp_height_m: float = 0.02
    """Sigma_G above the grasp point, so the finger tips (2 cm ahead of it) reach the cloth."""
    command_interval_s: float = 0.02
    """Teleoperation targets closer together than this are merged: the arm takes the latest at 50 Hz."""
    ik_position_tol_m: float = 0.01
    ik_orientation_tol_deg: float = 5.0
    close_speed_mps: float = 0.04
    grip_force_n: float = 20.0
    settle_s: float = 1.0
    """Simulated after the last command of a trial (the gripper closing)."""


def down_pose(position: np.ndarray, theta: float) -> np.ndarray:
    """Sigma_G pointing straight down at ``position``, closing axis x_G at yaw ``theta``."""
    x = np.array([math.cos(theta), math.sin(theta), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return homogeneous(np.column_stack([x, np.cross(z, x), z]), position)


class TeachArm(Consumer):
    """Executes the teach arm's motions in pybullet and publishes its commands and joint states."""

    name = "teach.arm"
    version = "1"
    Params = TeachArmParams
    inputs = (topics.TRIAL, BASELINE_GRASP, TEACH_COMMAND)
    outputs = {topics.TEACH_ARM_EXECUTED: RobotCommand, topics.TEACH_ARM_JOINTS: JointState}

    def __init__(self, params: msgspec.Struct | None = None, files: Mapping[str, bytes] | None = None) -> None:
        super().__init__(params, files)
        self._client: int | None = None
        self._arm: Panda | None = None
        self._trial = -1
        self._now_ns = 0
        self._steps = 0
        self._path: tuple[np.ndarray, np.ndarray, int, int] | None = None
        """(start q, goal q, start ns, duration ns) of the joint motion under way."""
        self._settle_until = 0
        self._pending: tuple[np.ndarray, int] | None = None
        """A teleoperation target not solved yet (it came within ``command_interval_s`` of the last)."""
        self._solved_ns = -(1 << 62)
        self._every = max(1, round(1.0 / (self.params.joint_state_hz * self.params.time_step_s)))

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        outputs = self._advance(event.header.stamp_ns)
        if isinstance(event, TrialStart):
            self._trial = event.trial if event.scenario == "teach" else -1
            if self._trial >= 0:
                self._reset(event.header.stamp_ns)
        elif self._trial < 0 or self._arm is None:
            return outputs
        elif isinstance(event, GraspPoint) and event.source == "baseline" and event.trial == self._trial and event.found:
            target = down_pose(array(event.position) + [0.0, 0.0, self.params.grasp_height_m], event.theta)
            outputs += self._move(target, event.header.stamp_ns, round(self.params.move_s * 1e9), own=True)
        elif isinstance(event, RobotCommand) and event.robot == ROBOT and event.trial == self._trial:
            if event.kind == "move_to" and event.target is not None:
                self._pending = (self._grasp_target(event.target), event.header.stamp_ns)
                if event.header.stamp_ns - self._solved_ns >= round(self.params.command_interval_s * 1e9):
                    outputs += self._follow()
            elif event.kind == "close_gripper":
                outputs += self._follow()
                self._arm.squeeze(self.params.close_speed_mps, self.params.grip_force_n)
                outputs.append(self._command("close_gripper", event.header.stamp_ns, None, self.params.grip_force_n))
        self._settle_until = max(self._settle_until, event.header.stamp_ns + round(self.params.settle_s * 1e9))
        return outputs

    def finish(self) -> Iterable[Output]:
        outputs = self._advance(self._settle_until) if self._arm is not None else []
        disconnect(self._client)
        self._client = self._arm = None
        return outputs

    def __del__(self) -> None:
        disconnect(getattr(self, "_client", None))

    def _reset(self, stamp_ns: int) -> None:
        """The trial starts with the arm at home, at rest, gripper open; the world (the table and the arm) is
        built once, for the first trial."""
        if self._client is None:
            self._client = connect(self.params.time_step_s)
            build_table(self._client, (0.0, 0.0), self.params.table_size)
            self._arm = Panda(self._client, self.params.base)
        self._arm.set_arm(SPEC.home)
        self._arm.set_fingers(SPEC.finger_travel)
        self._arm.hold(SPEC.home)
        self._arm.hold_fingers(SPEC.finger_travel, self.params.grip_force_n)
        self._now_ns, self._steps, self._path, self._pending = stamp_ns, 0, None, None
        self._settle_until = stamp_ns

    def _follow(self) -> list[Output]:
        """Move to the latest teleoperation target, if one is waiting."""
        if self._pending is None:
            return []
        (target, stamp_ns), self._pending = self._pending, None
        self._solved_ns = stamp_ns
        return self._move(target, stamp_ns, 0, own=False)

    def _grasp_target(self, pose: Pose) -> np.ndarray:
        """Sigma_G for a teleoperation target: its yaw on the straight-down gripper, raised to grasp height;
        NaN where the pose is not finite or its quaternion is zero."""
        q, p = pose.orientation, pose.position
        values = np.array([q.x, q.y, q.z, q.w, p.x, p.y, p.z], dtype=float)
        if not np.all(np.isfinite(values)) or not np.any(values[:4]):
            return np.full((4, 4), np.nan)
        return homogeneous(rotation(q) @ down_pose(np.zeros(3), 0.0)[:3, :3],
                           array(p) + [0.0, 0.0, self.params.grasp_height_m])

    def _move(self, target: np.ndarray, stamp_ns: int, duration_ns: int, own: bool) -> list[Output]:
        """Start a joint motion to the IK solution of ``target``; a target IK cannot reach stops the arm
        (the stop carries the target and the IK position error), so does one that is not finite (no target)."""
        arm = self._arm
        if not np.all(np.isfinite(target)):
            return [self._command("stop", stamp_ns, None, 0.0)]
        start = arm.arm_q()
        solution = arm.ik(target, self._path[1] if self._path is not None else start, restarts=own)
        arm.set_arm(start)
        outputs = [self._command("move_to", stamp_ns, target, 0.0)] if own else []
        if not solution.within(self.params.ik_position_tol_m, math.radians(self.params.ik_orientation_tol_deg)):
            outputs.append(self._command("stop", stamp_ns, target, solution.position_error))
            return outputs
        self._path = (start, solution.q, stamp_ns, duration_ns)
        return outputs

    def _advance(self, until_ns: int) -> list[Output]:
        """Step the physics up to ``until_ns``, tracking the current motion; JointState samples on the way."""
        outputs: list[Output] = []
        if self._arm is None:
            return outputs
        step_ns = round(self.params.time_step_s * 1e9)
        while self._now_ns + step_ns <= until_ns:
            self._now_ns += step_ns
            self._steps += 1
            if self._path is not None:
                q0, q1, t0, duration = self._path
                self._arm.hold(q0 + min_jerk(1.0 if duration <= 0 else (self._now_ns - t0) / duration) * (q1 - q0))
            pb.stepSimulation(physicsClientId=self._client)
            if self._steps % self._every == 0:
                position, velocity, effort = self._arm.joint_states()
                outputs.append((topics.TEACH_ARM_JOINTS, JointState(
                    header=self.header(topics.TEACH_ARM_JOINTS, self._now_ns, "world"), robot=ROBOT,
                    names=list(SPEC.joint_names), position=position, velocity=velocity, effort=effort)))
        return outputs

    def _command(self, kind: str, stamp_ns: int, target: np.ndarray | None, value: float) -> Output:
        pose: Pose | None = None if target is None else matrix_pose(target)
        return topics.TEACH_ARM_EXECUTED, RobotCommand(
            header=self.header(topics.TEACH_ARM_EXECUTED, stamp_ns, "world"), robot=ROBOT, kind=kind,
            trial=self._trial, target=pose, value=value)
