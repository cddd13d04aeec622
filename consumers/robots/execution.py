"""Executing a grasp plan in the simulated world: drive, pre-grasp, approach, close, lift.

The world (table, wooden base, object) is rebuilt from the trial's ObjectTruth: only this
simulation of the physical world reads truth; the plan it executes came from the laser grasp alone.
Every command and a JointState sample stream are recorded on the simulated clock.

The dynamics are stepped while they matter: while the object settles, and from the moment the arm
touches the object, or the gripper closes, on. Before that the arm moves in free space and follows
its joint path as an ideal position-controlled arm does (positions and velocities from the path,
torques from its inverse dynamics), the world's contacts still found every step for the emergency stop.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pybullet as pb

from producers.scenes.objects import build_floor, build_object, build_support, build_table
from schemas import ObjectTruth

from ..laser.transforms import array, homogeneous
from .arm import min_jerk_rates
from .manipulator import FINGER_LINKS, SPEC, MobileManipulator, robot_frame
from .planning import MobileParams, Plan
from .sim import configure

ROBOT_FRAME = "mobile_base"
"""Sigma_R, the frame of the arm targets."""
BASE_JOINT_NAMES = ("base_x", "base_y", "base_yaw")
NAMES = BASE_JOINT_NAMES + SPEC.joint_names
SETTLE_S = 0.25
HOLD_S = 0.5
CLOSED = 0.001
"""Finger opening (m, each) at which the gripper counts as closed on nothing."""


@dataclass(frozen=True)
class Command:
    """A command as the robot issued it: offset from the trial's start, kind, target and scalar."""

    t_ns: int
    kind: str
    target: np.ndarray | None
    frame: str
    value: float


@dataclass(frozen=True)
class Sample:
    """One JointState sample in NAMES order."""

    t_ns: int
    position: list[float]
    velocity: list[float]
    effort: list[float]


@dataclass
class Outcome:
    """What happened in the world."""

    success: bool = False
    reason: str = ""
    stage: str = "reach"
    grip_width: float = 0.0
    grip_load: float = 0.0
    lift: float = 0.0
    duration_s: float = 0.0
    commands: list[Command] = field(default_factory=list)
    samples: list[Sample] = field(default_factory=list)


def object_yaw(truth: ObjectTruth) -> float:
    """The object's rotation about the world z from its truth pose."""
    q = truth.pose.orientation
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class WorldRun:
    """One trial's world in one pybullet client: build it, then execute a plan step by step."""

    def __init__(self, client: int, params: MobileParams, truth: ObjectTruth, rng: np.random.Generator):
        self.params = params
        self.client = client
        configure(client, params.time_step_s)
        position, yaw = array(truth.pose.position), object_yaw(truth)
        build_floor(client)
        self.table = build_table(client, params.table_centre, params.table_size)
        self.support = build_support(client, truth.object_id, position, yaw)
        self.object = build_object(client, truth.object_id, position, yaw)
        self.base = tuple(params.start)
        self.arm = MobileManipulator(client, self.base)
        self.statics = tuple(body for body in (self.table, self.support) if body is not None)
        for static in self.statics:  # the kinematic base drives past furniture; the map keeps it off the table
            pb.setCollisionFilterPair(self.arm.body, static, -1, -1, 0, physicsClientId=client)
        self.arm.hold(SPEC.home)
        self.arm.hold_fingers(SPEC.finger_travel, params.grip_force_n)
        self.rng = rng
        self.steps = 0
        self.kinematic = False
        """Whether the arm follows its path exactly (free space) instead of the dynamics being stepped."""
        self.target = np.array(SPEC.home)
        self.rates = (np.zeros(len(SPEC.arm_joints)), np.zeros(len(SPEC.arm_joints)))
        """The arm's joint target and, on a kinematic path, its joint velocities and accelerations."""
        self.fingers = [SPEC.finger_travel] * 2
        self.every = max(1, round(1.0 / (params.joint_state_hz * params.time_step_s)))
        self.base_velocity = (0.0, 0.0, 0.0)
        self.outcome = Outcome()

    @property
    def t_ns(self) -> int:
        return round(self.steps * self.params.time_step_s * 1e9)

    def execute(self, plan: Plan) -> Outcome:
        """Run the plan to the end or to the first failure."""
        self._idle(SETTLE_S)
        start_z = self._object_z()
        self._free()
        self._drive(plan)
        grasp = plan.grasp_in_robot
        pregrasp = homogeneous(grasp[:3, :3], grasp[:3, 3] - self.params.pregrasp_m * grasp[:3, 2])
        self.outcome.stage = "approach"
        self._command("open_gripper", None, "", 2.0 * plan.opening)
        self.arm.hold_fingers(plan.opening, self.params.grip_force_n)
        self.fingers = [plan.opening] * 2
        self._command("move_to", pregrasp, ROBOT_FRAME, 0.0)
        if not self._track([plan.pregrasp], self._joint_time(np.array(SPEC.home), plan.pregrasp), estop=True):
            return self._finish()
        self._command("approach", grasp, ROBOT_FRAME, 0.0)
        if not self._track(plan.approach, self.params.pregrasp_m / self.params.approach_speed_mps, estop=True):
            return self._finish()
        self.outcome.stage = "grasp"
        self.kinematic = False
        self._command("close_gripper", None, "", self.params.load_threshold_n)
        if not self._close():
            return self._finish()
        self.outcome.stage = "lift"
        pb.setPhysicsEngineParameter(numSolverIterations=self.params.lift_solver_iterations,
                                     physicsClientId=self.client)
        self._command("lift", None, "world", self.params.lift_m)
        self._track(plan.lift, self.params.lift_m / self.params.lift_speed_mps)
        self._idle(HOLD_S)
        self.outcome.lift = self._object_z() - start_z
        held = all(pb.getContactPoints(self.object, self.arm.body, -1, link, physicsClientId=self.client)
                   for link in FINGER_LINKS)
        if held and self.outcome.lift >= self.params.min_lift_share * self.params.lift_m:
            self.outcome.success, self.outcome.stage = True, "done"
        elif held:
            self.outcome.reason = f"not lifted: the object rose only {self.outcome.lift * 100:.1f} cm"
        else:
            self.outcome.reason = (f"slipped: the object is not between the fingers after the lift "
                                   f"(rose {self.outcome.lift * 100:.1f} cm)")
        return self._finish()

    def _finish(self) -> Outcome:
        self.outcome.duration_s = self.steps * self.params.time_step_s
        return self.outcome

    def _drive(self, plan: Plan) -> None:
        """Drive straight to the planned base pose; the base ends off it by the localisation error."""
        p = self.params
        goal = np.array(plan.base)
        error = np.concatenate([self.rng.normal(0.0, p.localisation_sigma_m, 2),
                                self.rng.normal(0.0, math.radians(p.localisation_sigma_deg), 1)])
        actual = goal + error
        self._command("move_base", robot_frame(plan.base), "world", plan.travel)
        start = np.array(self.base)
        turn = (actual[2] - start[2] + math.pi) % (2 * math.pi) - math.pi
        distance = float(np.linalg.norm(actual[:2] - start[:2]))
        duration = max(distance / p.drive_speed_mps, abs(turn) / p.turn_speed_radps, p.time_step_s)
        steps = max(1, round(duration / p.time_step_s))
        delta = np.array([actual[0] - start[0], actual[1] - start[1], turn])
        self.base_velocity = tuple(float(v) for v in delta / (steps * p.time_step_s))
        for k in range(1, steps + 1):
            self._set_base(start + delta * (k / steps))
            self._step()
        self.base_velocity = (0.0, 0.0, 0.0)

    def _set_base(self, base: np.ndarray) -> None:
        self.base = (float(base[0]), float(base[1]), float(base[2]))
        self.arm.drive_to(self.base)

    def _joint_time(self, a: np.ndarray, b: np.ndarray) -> float:
        return max(float(np.max(np.abs(b - a))) / self.params.joint_speed_radps, 0.5)

    def _track(self, waypoints: Sequence[np.ndarray], duration: float, estop: bool = False) -> bool:
        """Follow joint waypoints with a minimum-jerk profile over ``duration``; False on an emergency stop."""
        path = np.vstack([self.arm.arm_q(), *waypoints])
        steps = max(1, round(duration / self.params.time_step_s))
        seconds, legs = steps * self.params.time_step_s, len(path) - 1
        progress, rate, acceleration = min_jerk_rates(np.arange(1, steps + 1) / steps)
        s = progress * legs
        i = np.minimum(s.astype(int), legs - 1)
        leg = np.diff(path, axis=0)[i]
        targets = path[i] + (s - i)[:, None] * leg
        velocities = leg * (rate * legs / seconds)[:, None]
        accelerations = leg * (acceleration * legs / seconds**2)[:, None]
        for k in range(steps):
            self.target, self.rates = targets[k], (velocities[k], accelerations[k])
            self._step()
            if estop and self._touching_static():
                self.outcome.reason = "emergency stop: the hand touched the table or the object's base"
                return False
        return True

    def _close(self) -> bool:
        """Close both fingers until the motor load passes the threshold; False if they close on nothing."""
        p = self.params
        steps = round((SPEC.finger_travel / p.close_speed_mps + 0.5) / p.time_step_s)
        for _ in range(steps):
            self.arm.squeeze(p.close_speed_mps, p.grip_force_n)
            self._step()
            widths, loads = self.arm.fingers()
            if min(loads) >= p.load_threshold_n:
                self.outcome.grip_width, self.outcome.grip_load = sum(widths), min(loads)
                return True
            if max(widths) <= CLOSED:
                break
        self.outcome.grip_width = sum(widths)
        self.outcome.reason = "the gripper closed on nothing: no motor load"
        return False

    def _touching_static(self) -> bool:
        for body in self.statics:
            if pb.getContactPoints(self.arm.body, body, physicsClientId=self.client):
                return True
        return False

    def _idle(self, seconds: float) -> None:
        for _ in range(round(seconds / self.params.time_step_s)):
            self._step()

    def _free(self) -> None:
        """The arm follows its path exactly from where the dynamics left it, at rest, until it touches the object."""
        position = self.arm.joint_states()[0]
        n = len(SPEC.arm_joints)
        self.target, self.fingers = np.array(position[:n]), position[n:]
        self.rates = (np.zeros(n), np.zeros(n))
        self.kinematic = True

    def _step(self) -> None:
        """One time step towards the arm's target: the dynamics, or (kinematic) the arm set on its path and the
        world's contacts found; a kinematic arm that touches the object hands over to the dynamics."""
        if self.kinematic:
            velocity, acceleration = self.rates
            self.arm.set_state([*self.target, *self.fingers], [*velocity, 0.0, 0.0])
            pb.performCollisionDetection(physicsClientId=self.client)
            self.kinematic = not pb.getContactPoints(self.arm.body, self.object, physicsClientId=self.client)
        if not self.kinematic:
            self.arm.hold(self.target)
            pb.stepSimulation(physicsClientId=self.client)
        self.steps += 1
        if self.steps % self.every == 0:
            if self.kinematic:
                position = [*self.target.tolist(), *self.fingers]
                velocity = [*velocity.tolist(), 0.0, 0.0]
                effort = self.arm.inverse_dynamics(position, velocity, [*acceleration.tolist(), 0.0, 0.0])
            else:
                position, velocity, effort = self.arm.joint_states()
            self.outcome.samples.append(Sample(self.t_ns, [*self.base, *position],
                                               [*self.base_velocity, *velocity], [0.0, 0.0, 0.0, *effort]))

    def _command(self, kind: str, target: np.ndarray | None, frame: str, value: float) -> None:
        self.outcome.commands.append(Command(self.t_ns, kind, target, frame, value))

    def _object_z(self) -> float:
        return pb.getBasePositionAndOrientation(self.object, physicsClientId=self.client)[0][2]
