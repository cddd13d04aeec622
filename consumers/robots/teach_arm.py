"""The teach experiment's arm (a Panda standing in for the paper's 7-DoF WAM): it goes to the baseline
grasp, follows the filtered teleoperation targets and closes its gripper at the finger tap.

The arm acts on the simulated clock of its inputs: each input event first advances the arm to its
stamp, so every JointState is stamped no later than the event that follows it. In free space the arm
follows its joint path as an ideal position-controlled arm does: positions and velocities from the path,
joint torques from the arm's inverse dynamics (gravity and inertia). From the finger tap on, for
``settle_s``, pybullet steps the dynamics: the arm holds its path under its motors' force limits while
the fingers squeeze at their force limit against whatever they meet; then the arm stands still where the
dynamics left it, a stalled finger motor still pushing. Grasp targets point the gripper straight down,
its closing axis at the grasp's yaw theta about the world vertical.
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
from .joint_path import JointPath
from .panda import SPEC, Panda
from .sim import connect, disconnect

ROBOT = "teach_arm"


class TeachArmParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The arm stands on the teach table (producers/teach.py: 1.4 x 1.0 m at the origin)."""

    base: tuple[float, float, float] = (-0.3, 0.0, TABLE_HEIGHT)
    """On the table top, about 0.5 m from where the shirts' collars lie (x 0.2-0.3 m)."""
    table_size: tuple[float, float] = (1.4, 1.0)
    time_step_s: float = 0.004
    """Physics step while the gripper closes (250 Hz)."""
    joint_state_hz: float = 50.0
    move_s: float = 2.0
    """Time to reach the baseline grasp (producers/teach.py ROBOT_MOVE)."""
    grasp_height_m: float = 0.02
    """Sigma_G above the grasp point, so the finger tips (2 cm ahead of it) reach the cloth."""
    command_interval_s: float = 0.02
    """Teleoperation targets closer together than this are merged: the arm takes the latest at 50 Hz and
    reaches it at constant joint velocity within one interval."""
    ik_position_tol_m: float = 0.01
    ik_orientation_tol_deg: float = 5.0
    close_speed_mps: float = 0.04
    grip_force_n: float = 20.0
    settle_s: float = 1.0
    """Dynamics simulated from the finger tap (the gripper closing), and after the last command of a trial."""


def down_pose(position: np.ndarray, theta: float) -> np.ndarray:
    """Sigma_G pointing straight down at ``position``, closing axis x_G at yaw ``theta``
    (columns x_G = (cos, sin, 0), y_G = z_G x x_G, z_G = (0, 0, -1))."""
    c, s = math.cos(theta), math.sin(theta)
    return homogeneous(np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]]), position)


DOWN = down_pose(np.zeros(3), 0.0)[:3, :3]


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
        self._origin_ns = self._now_ns = 0
        """The trial's start (JointState samples fall on a grid from it) and the arm's clock."""
        self._path = JointPath.hold(np.array(SPEC.home), 0)
        self._fingers = [SPEC.finger_travel] * 2
        """Finger openings while the dynamics are not stepped."""
        self._finger_load: list[float] | None = None
        """The stalled finger motors' loads once the gripper has closed (None: the fingers are free)."""
        self._dynamic_until = 0
        self._settle_until = 0
        self._pending: tuple[Pose, int] | None = None
        """A teleoperation target not solved yet (it came within ``command_interval_s`` of the last)."""
        self._solved_ns = -(1 << 62)
        self._step_ns = round(self.params.time_step_s * 1e9)
        self._sample_ns = self._step_ns * max(1, round(1.0 / (self.params.joint_state_hz * self.params.time_step_s)))

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        outputs = self._advance(event.header.stamp_ns)
        if isinstance(event, TrialStart):
            self._trial = event.trial if event.scenario == "teach" else -1
            if self._trial >= 0:
                self._reset(event.header.stamp_ns)
        elif self._trial < 0 or self._arm is None:
            return outputs
        elif (isinstance(event, GraspPoint) and event.source == "baseline" and event.trial == self._trial
              and event.found):
            target = down_pose(array(event.position) + [0.0, 0.0, self.params.grasp_height_m], event.theta)
            outputs += self._move(target, event.header.stamp_ns, round(self.params.move_s * 1e9), own=True)
        elif isinstance(event, RobotCommand) and event.robot == ROBOT and event.trial == self._trial:
            if event.kind == "move_to" and event.target is not None:
                self._pending = (event.target, event.header.stamp_ns)
                if event.header.stamp_ns - self._solved_ns >= round(self.params.command_interval_s * 1e9):
                    outputs += self._follow()
            elif event.kind == "close_gripper":
                self._start_dynamics(event.header.stamp_ns + round(self.params.settle_s * 1e9))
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
        self._arm.hold(SPEC.home)
        self._arm.hold_fingers(SPEC.finger_travel, self.params.grip_force_n)
        self._origin_ns = self._now_ns = self._settle_until = self._dynamic_until = stamp_ns
        self._path, self._pending = JointPath.hold(np.array(SPEC.home), stamp_ns), None
        self._fingers, self._finger_load = [SPEC.finger_travel] * 2, None

    def _follow(self) -> list[Output]:
        """Move to the latest teleoperation target, if one is waiting."""
        if self._pending is None:
            return []
        (pose, stamp_ns), self._pending = self._pending, None
        self._solved_ns = stamp_ns
        return self._move(self._grasp_target(pose), stamp_ns, round(self.params.command_interval_s * 1e9), own=False)

    def _grasp_target(self, pose: Pose) -> np.ndarray:
        """Sigma_G for a teleoperation target: its yaw on the straight-down gripper, raised to grasp height;
        NaN where the pose is not finite or its quaternion is zero."""
        q, p = pose.orientation, pose.position
        values = np.array([q.x, q.y, q.z, q.w, p.x, p.y, p.z], dtype=float)
        if not np.all(np.isfinite(values)) or not np.any(values[:4]):
            return np.full((4, 4), np.nan)
        return homogeneous(rotation(q) @ DOWN, array(p) + [0.0, 0.0, self.params.grasp_height_m])

    def _move(self, target: np.ndarray, stamp_ns: int, duration_ns: int, own: bool) -> list[Output]:
        """Start a joint motion to the IK solution of ``target``: minimum-jerk for the arm's own moves, at
        constant velocity for teleoperation. A target IK cannot reach stops the arm (the stop carries the
        target and the IK position error), so does one that is not finite (no target)."""
        arm = self._arm
        if not np.all(np.isfinite(target)):
            return [self._command("stop", stamp_ns, None, 0.0)]
        dynamic = self._now_ns < self._dynamic_until
        state = arm.joint_states() if dynamic else None
        start = np.array(state[0][:len(SPEC.arm_joints)]) if state else self._path.at(self._now_ns)[0]
        solution = arm.ik(target, self._path.goal, restarts=own)
        if state:
            arm.set_state(state[0], state[1])  # IK moved the joints: back to where the dynamics are
        outputs = [self._command("move_to", stamp_ns, target, 0.0)] if own else []
        if not solution.within(self.params.ik_position_tol_m, math.radians(self.params.ik_orientation_tol_deg)):
            outputs.append(self._command("stop", stamp_ns, target, solution.position_error))
            return outputs
        self._path = JointPath(start, solution.q, stamp_ns, duration_ns, smooth=own)
        return outputs

    def _start_dynamics(self, until_ns: int) -> None:
        """Step the dynamics until ``until_ns``, starting from the joint path's state now."""
        if self._now_ns >= self._dynamic_until:
            q, qd, _ = self._path.at(self._now_ns)
            self._arm.set_state([*q, *self._fingers], [*qd, 0.0, 0.0])
        self._dynamic_until = max(self._dynamic_until, until_ns)

    def _advance(self, until_ns: int) -> list[Output]:
        """Move the arm's clock up to ``until_ns``: physics steps while the dynamics run, else straight from
        sample to sample of the joint path; JointState samples on the way."""
        outputs: list[Output] = []
        if self._arm is None:
            return outputs
        while self._now_ns + self._step_ns <= until_ns:
            if self._now_ns < self._dynamic_until:
                self._now_ns += self._step_ns
                self._arm.hold(self._path.at(self._now_ns)[0])
                pb.stepSimulation(physicsClientId=self._client)
                if (self._now_ns - self._origin_ns) % self._sample_ns == 0:
                    outputs.append(self._joint_state(*self._arm.joint_states()))
                if self._now_ns >= self._dynamic_until:
                    self._stand()
                continue
            sample_ns = self._now_ns + self._sample_ns - (self._now_ns - self._origin_ns) % self._sample_ns
            if sample_ns > until_ns:
                self._now_ns += (until_ns - self._now_ns) // self._step_ns * self._step_ns
                break
            self._now_ns = sample_ns
            outputs.append(self._kinematic_state())
        return outputs

    def _stand(self) -> None:
        """The dynamics end: the arm stands where they left it, the fingers' motors keep their loads."""
        position, _, effort = self._arm.joint_states()
        n = len(SPEC.arm_joints)
        self._path = JointPath.hold(np.array(position[:n]), self._now_ns)
        self._fingers, self._finger_load = position[n:], effort[n:]

    def _kinematic_state(self) -> Output:
        """The JointState of the joint path now: its positions and velocities, torques by inverse dynamics."""
        q, qd, qdd = self._path.at(self._now_ns)
        position, velocity = [*q.tolist(), *self._fingers], [*qd.tolist(), 0.0, 0.0]
        effort = self._arm.inverse_dynamics(position, velocity, [*qdd.tolist(), 0.0, 0.0])
        if self._finger_load is not None:
            effort[len(q):] = self._finger_load
        return self._joint_state(position, velocity, effort)

    def _joint_state(self, position: list[float], velocity: list[float], effort: list[float]) -> Output:
        return topics.TEACH_ARM_JOINTS, JointState(
            header=self.header(topics.TEACH_ARM_JOINTS, self._now_ns, "world"), robot=ROBOT,
            names=list(SPEC.joint_names), position=position, velocity=velocity, effort=effort)

    def _command(self, kind: str, stamp_ns: int, target: np.ndarray | None, value: float) -> Output:
        pose: Pose | None = None if target is None else matrix_pose(target)
        return topics.TEACH_ARM_EXECUTED, RobotCommand(
            header=self.header(topics.TEACH_ARM_EXECUTED, stamp_ns, "world"), robot=ROBOT, kind=kind,
            trial=self._trial, target=pose, value=value)
