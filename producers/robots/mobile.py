"""The simulated mobile manipulator (laser experiment): takes base goals, gripper commands and joint trajectories,
executes them in the trial's pybullet world and reports joint states, the gripper, faults and the task's result.

The world (floor, table, wooden base, object) is built from the trial's ObjectTruth: this is the simulator, the
one place that knows the world. Commands run in the order they arrive, each starting when the robot is done with
the one before (or at its stamp, if later); the robot's clock is the simulated clock, and it publishes its state
at ``joint_state_hz`` while it acts. The base drives straight to its goal and ends off it by the localisation
error; it reports the pose it believes it reached (the goal), so the planner never learns the error. Likewise each
arm joint stands off what its encoder reads by the session's zero error, and the robot reports the readings. The
dynamics are stepped while they matter: while the object settles, and from the moment the arm touches the object,
or the gripper closes, on. Before that the arm moves in free space and follows its trajectory as an ideal
position-controlled arm does (positions and velocities from it, torques from its inverse dynamics), the world's
contacts still found every step for the emergency stop of a guarded motion: a link touching the table or the
object's base stops the robot with a RobotFault, as the paper's robot stopped on L (Shintani et al. 2021, Sec. 4.2).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from consumers.robots.manipulator import BASE_JOINT_NAMES, FINGER_LINKS, SPEC, MobileManipulator
from consumers.robots.mobile import ROBOT
from consumers.robots.sim import configure, connect, disconnect
from consumers.robots.trajectory import FollowedTrajectory, trajectory_problem
from schemas import (
    BaseGoal,
    Event,
    GripperCommand,
    GripperState,
    JointState,
    JointTrajectory,
    ObjectTruth,
    RobotFault,
    TaskResult,
    TrialStart,
    topics,
)
from schemas.conventions.rng import seeded_rng
from schemas.conventions.rotations import quaternion_yaw
from schemas.layout import LASER_TABLE_CENTRE, LASER_TABLE_SIZE, MOBILE_START
from schemas.robot import TaskStage

from ..scenes.foam import foam_contact
from ..scenes.objects import OBJECTS, build_floor, build_object, build_support, build_table
from .driver import CLOSED, Driver, Output, gripper_problem
from .gears import twist

NAMES = BASE_JOINT_NAMES + SPEC.joint_names
_LOCALISATION = 7
"""The random stream of the base's self-localisation error: seeded_rng(seed, _LOCALISATION, trial)."""
_JOINT_ZEROS = 8
"""The random stream of the arm's joint zero errors, one draw a session: seeded_rng(seed, _JOINT_ZEROS)."""
CSF_SIZES = (8, 25, 17, 8, 8, 8)
"""The arm's gears by ``gears.smallest_size`` of each joint's largest gravity torque anywhere in its range: 33 Nm
at the shoulder, 12 at the elbow, under 1 at the wrist, none about the yaw and roll axes (tested)."""
OPEN_FORCE_N = 20.0
"""The fingers' motor force holding them open between trials."""


@dataclass(frozen=True)
class MobileRobotParams:
    """The simulated robot's own figures (its planner has its own, consumers/robots/planning.py)."""

    time_step_s: float = 0.005
    """200 Hz physics: a whole number of steps per JointState sample and per nanosecond stamp."""
    joint_state_hz: float = 50.0
    drive_speed_mps: float = 0.4
    turn_speed_radps: float = 1.0
    close_speed_mps: float = 0.04
    localisation_sigma_m: float = 0.005
    localisation_sigma_deg: float = 0.5
    """Where the base ends off its goal (σ per axis and of the heading): LIDAR self-localisation of mobile
    manipulators stays within "less than a centimeter in translation error and less than a degree in rotation
    error" (Costa, Sobreira, Sousa & Veiga 2015, "Robust and accurate localization system for mobile manipulators
    in cluttered environments", IEEE ICIT), read here as two σ; the paper names its base's position and attitude
    accuracy as a failure cause (Shintani et al. 2021, Sec. 4.1, 4.3.2) without a figure."""
    joint_zero_sigma_deg: float = 0.015
    """How far each arm joint's true zero lies off the one its encoder reads (σ, drawn once a session, the
    planner never learns it). Over grasp poses at the table the tool moves 13.5 mm per degree of σ on every joint
    (tests/test_robot_mobile.py), so 0.015 degree is a mean tool error of 0.2 mm: the figure of an arm whose
    kinematics were calibrated; uncalibrated factory models of collaborative arms are off "from the order of
    10 mm" (Franzese, Spahn, Kober & Della Santina 2025, "MUKCa: Accurate and Affordable Cobot Calibration
    Without External Measurement Devices", arXiv:2503.12584), 0.74 degree here. The paper's arm is the more
    accurate part of its robot, its base's error the larger (Shintani et al. 2021, Sec. 4.3.2), and the base's
    error here is below 1 cm, so the calibrated figure is the one taken; docs/fidelity.md shows both."""
    gear_sizes: tuple[int, ...] | None = None
    """Each arm joint's strain-wave gear (a Harmonic Drive CSF size, ratio 1/50, ``gears``; ``CSF_SIZES`` this
    arm's), or None: rigid gears. With gears, each link sags under the arm's own weight by its gear's torsion,
    which the encoder on the motor never sees, so the tool stands 0.4-0.8 mm lower at the table than the planner's
    kinematics put it. Off by default: the calibrated arm's residual of ``joint_zero_sigma_deg`` was measured
    under gravity, so it holds what calibration leaves of the sag; the twist on top of it is an arm calibrated
    without its weight (docs/fidelity.md, "Why L fails", measures both)."""
    settle_s: float = 0.25
    """The object settles on the table before the trial's first command."""
    hold_s: float = 0.5
    """The robot holds still after its last motion before it reports the result."""
    lift_solver_iterations: int = 30
    """Constraint-solver iterations while holding an object (50 before, consumers/robots/sim.py): the closing
    fingers' load is read with the solver fully iterated; a held object's few contacts settle with fewer."""
    max_goal_m: float = 10.0
    """A base goal farther than this from the base is refused."""
    max_jump_rad: float = 0.3
    """A trajectory whose first point is farther than this from the joints is refused."""


class MobileDriver(Driver):
    """The simulated mobile manipulator on the laser experiment's bus topics."""

    name = "robot.mobile"
    robot = ROBOT
    inputs = (topics.TRIAL, topics.TRUTH_OBJECT, topics.MOBILE_BASE_GOAL, topics.MOBILE_GRIPPER_COMMAND,
              topics.MOBILE_TRAJECTORY)
    outputs = {topics.MOBILE_JOINTS: JointState, topics.MOBILE_GRIPPER: GripperState, topics.MOBILE_FAULT: RobotFault,
               topics.MOBILE_RESULT: TaskResult}
    fault_topic = topics.MOBILE_FAULT
    result_topic = topics.MOBILE_RESULT

    def __init__(self, seed: int = 0, params: MobileRobotParams = MobileRobotParams()) -> None:
        super().__init__(seed)
        self.params = params
        self.client: int | None = None
        self.world: _World | None = None
        self.trial = -1
        self.now_ns = 0
        self.started_ns: int | None = None
        """When the trial's first command started (its task's duration runs from there)."""
        sigma = math.radians(params.joint_zero_sigma_deg)
        self.zero_error = seeded_rng(seed, _JOINT_ZEROS).normal(0.0, sigma, len(SPEC.arm_joints))
        """Where each arm joint really stands when its encoder reads zero, rad: homed once a session."""

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        if isinstance(event, TrialStart):
            if event.scenario != "laser":
                return ()
            self.trial, self.world, self.started_ns = event.trial, None, None
            self.now_ns = max(self.now_ns, event.header.stamp_ns)
            return self._reset(event.header.stamp_ns)
        if isinstance(event, ObjectTruth):
            if event.trial == self.trial and event.object_id in OBJECTS:
                self.world = _World(self._client(), self.params, event, self.zero_error)
            return ()
        if not isinstance(event, (BaseGoal, GripperCommand, JointTrajectory)) or event.robot != ROBOT:
            return ()
        if event.trial != self.trial or event.trial in self.done:
            return ()
        self.now_ns = max(self.now_ns, event.header.stamp_ns)
        self.started_ns = self.now_ns if self.started_ns is None else self.started_ns
        if self.world is None:
            return self.refuse(event, event.trial, "no world: no object truth for this trial", self.now_ns)
        return self._execute(event)

    def finish(self) -> Iterable[Output]:
        disconnect(self.client)
        self.client = self.world = None
        return ()

    def __del__(self) -> None:
        disconnect(getattr(self, "client", None))

    def _client(self) -> int:
        if self.client is None:
            self.client = connect(self.params.time_step_s)
        return self.client

    def _reset(self, stamp_ns: int) -> list[Output]:
        """Every trial starts with the robot at its start pose, at home, gripper open (it was driven back)."""
        home = [*MOBILE_START, *SPEC.home, SPEC.finger_travel, SPEC.finger_travel]
        zeros = [0.0] * len(home)
        return [(topics.MOBILE_JOINTS, JointState(header=self.stamper.header(topics.MOBILE_JOINTS, stamp_ns, "world"),
                                                  robot=ROBOT, names=list(NAMES), position=home, velocity=zeros,
                                                  effort=zeros)),
                (topics.MOBILE_GRIPPER, GripperState(header=self.stamper.header(topics.MOBILE_GRIPPER, stamp_ns),
                                                     robot=ROBOT, width_m=2 * SPEC.finger_travel, load_n=0.0))]

    def _execute(self, command: BaseGoal | GripperCommand | JointTrajectory) -> list[Output]:
        world, trial = self.world, command.trial
        assert world is not None  # on_event refuses commands while there is no world
        problem = world.problem(command)
        if problem:
            return self.refuse(command, trial, problem, self.now_ns, self._elapsed())
        samples: list[tuple[int, JointState | GripperState]] = []
        start_step = world.steps
        outcome: tuple[bool, TaskStage, str] | None = None
        if isinstance(command, BaseGoal):
            world.drive(command, seeded_rng(self.seed, _LOCALISATION, trial))
        elif isinstance(command, GripperCommand):
            outcome = world.grip(command)
        else:
            outcome = world.follow(command)
        for step, position, velocity, effort, gripper in world.take_samples():
            stamp = self.now_ns + (step - start_step) * world.step_ns
            samples.append((stamp, JointState(header=self.stamper.header(topics.MOBILE_JOINTS, stamp, "world"),
                                              robot=ROBOT, names=list(NAMES), position=position, velocity=velocity,
                                              effort=effort)))
            samples.append((stamp, GripperState(header=self.stamper.header(topics.MOBILE_GRIPPER, stamp),
                                                robot=ROBOT, width_m=gripper[0], load_n=gripper[1],
                                                contacts=gripper[2])))
        self.now_ns += (world.steps - start_step) * world.step_ns
        outputs: list[Output] = [(topics.MOBILE_JOINTS if isinstance(e, JointState) else topics.MOBILE_GRIPPER, e)
                                 for _, e in samples]
        if outcome is not None:
            success, stage, reason = outcome
            if stage == "approach":  # an emergency stop: the robot reports the stop as a fault
                fault = RobotFault(header=self.stamper.header(topics.MOBILE_FAULT, self.now_ns), robot=ROBOT,
                                   trial=trial, command=type(command).__schema__, reason=reason)
                outputs.append((topics.MOBILE_FAULT, fault))
            outputs.append(self.result(trial, self.now_ns, success, stage, reason, **self._measured()))
        return outputs

    def _elapsed(self) -> float:
        return (self.now_ns - (self.started_ns or self.now_ns)) / 1e9

    def _measured(self) -> dict[str, float]:
        world = self.world
        assert world is not None
        return {"grip_width_m": world.grip_width, "grip_load_n": world.grip_load, "object_lift_m": world.lift(),
                "duration_s": self._elapsed()}


class _World:
    """One trial's world in one pybullet client, and the robot acting in it step by step."""

    def __init__(self, client: int, params: MobileRobotParams, truth: ObjectTruth, zero_error: np.ndarray):
        self.params, self.client = params, client
        self.zero_error = zero_error
        """The joints' true angles are their readings plus this (the robot knows only the readings)."""
        configure(client, params.time_step_s)
        position = np.array([truth.pose.position.x, truth.pose.position.y, truth.pose.position.z])
        yaw = quaternion_yaw(truth.pose.orientation)
        build_floor(client)
        self.object = build_object(client, truth.object_id, position.tolist(), yaw)
        self.bodies = {"table": build_table(client, LASER_TABLE_CENTRE, LASER_TABLE_SIZE),
                       "support": build_support(client, truth.object_id, position.tolist(), yaw),
                       "object": self.object}
        self.base: tuple[float, float, float] = MOBILE_START
        """Where the base is (the arm stands there)."""
        self.believed: tuple[float, float, float] = MOBILE_START
        """Where the robot believes its base is, and reports it: its last goal."""
        self.arm = MobileManipulator(client, self.base)
        self.foam = foam_contact(client, truth.object_id, self.object, [(self.arm.body, f) for f in FINGER_LINKS])
        """The fingers' contact with a soft object (the sponge, the food bag): our foam model, not pybullet's."""
        self.statics = tuple(b for k, b in self.bodies.items() if k != "object" and b is not None)
        for static in self.statics:  # the kinematic base drives past furniture; the map keeps it off the table
            pb.setCollisionFilterPair(self.arm.body, static, -1, -1, 0, physicsClientId=client)
        self.step_ns = round(params.time_step_s * 1e9)
        self.every = max(1, round(1.0 / (params.joint_state_hz * params.time_step_s)))
        self.steps = 0
        self.kinematic = False
        n = len(SPEC.arm_joints)
        self.target, self.rates = np.array(SPEC.home), (np.zeros(n), np.zeros(n))
        self.fingers = [SPEC.finger_travel] * 2
        self.arm.hold(self._actual())
        self.arm.hold_fingers(SPEC.finger_travel, OPEN_FORCE_N)
        self.base_velocity = (0.0, 0.0, 0.0)
        self.grip_width, self.grip_load = 2 * SPEC.finger_travel, 0.0
        self.samples: list[tuple] = []
        self.estop = False
        for _ in range(round(params.settle_s / params.time_step_s)):
            self._step(record=False)
        self.start_z = self._object_top()
        self._free()

    def problem(self, command: BaseGoal | GripperCommand | JointTrajectory) -> str:
        """Why the robot cannot execute ``command`` ('' when it can)."""
        if isinstance(command, BaseGoal):
            p, q = command.pose.position, command.pose.orientation
            if not all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w)) or not any((q.x, q.y, q.z, q.w)):
                return "the base goal is not a finite pose"
            distance = math.hypot(p.x - self.base[0], p.y - self.base[1])
            if distance > self.params.max_goal_m:
                return f"the base goal is {distance:.1f} m away, beyond {self.params.max_goal_m:.0f} m"
            return ""
        if isinstance(command, GripperCommand):
            return gripper_problem(command, SPEC.finger_travel)
        n = len(SPEC.arm_joints)
        return trajectory_problem(command.joint_names, command.points, SPEC.joint_names[:n], self.arm.lower,
                                  self.arm.upper, self._joints(), self.params.max_jump_rad)

    def _joints(self) -> np.ndarray:
        return self.target if self.kinematic else self._reading(self.arm.arm_q())

    def drive(self, goal: BaseGoal, rng: np.random.Generator) -> None:
        """Drive straight to the goal; the base ends off it by the localisation error, believing it is on it."""
        p = self.params
        target = np.array([goal.pose.position.x, goal.pose.position.y, quaternion_yaw(goal.pose.orientation)])
        believed_start = np.array(self.believed)
        error = np.concatenate([rng.normal(0.0, p.localisation_sigma_m, 2),
                                rng.normal(0.0, math.radians(p.localisation_sigma_deg), 1)])
        actual = target + error
        start = np.array(self.base)
        turn = (actual[2] - start[2] + math.pi) % (2 * math.pi) - math.pi
        distance = float(np.linalg.norm(actual[:2] - start[:2]))
        duration = max(distance / p.drive_speed_mps, abs(turn) / p.turn_speed_radps, p.time_step_s)
        steps = max(1, round(duration / p.time_step_s))
        delta = np.array([actual[0] - start[0], actual[1] - start[1], turn])
        vx, vy, vyaw = (float(v) for v in delta / (steps * p.time_step_s))
        self.base_velocity = (vx, vy, vyaw)
        seen = np.array([target[0] - believed_start[0], target[1] - believed_start[1],
                         (target[2] - believed_start[2] + math.pi) % (2 * math.pi) - math.pi])
        for k in range(1, steps + 1):
            x, y, yaw = (float(v) for v in start + delta * (k / steps))
            self.base = (x, y, yaw)
            bx, by, byaw = (float(v) for v in believed_start + seen * (k / steps))
            self.believed = (bx, by, byaw)
            self.arm.drive_to(self.base)
            self._step()
        self.base_velocity = (0.0, 0.0, 0.0)

    def grip(self, command: GripperCommand) -> tuple[bool, TaskStage, str] | None:
        """Open to the commanded width, or close until the load passes the stop load; an outcome only when the
        gripper closed on nothing (or when the command is the task's last)."""
        if not command.close:
            self.arm.hold_fingers(0.5 * command.position, command.max_effort)
            self.fingers = [0.5 * command.position] * 2
            return (True, "done", "") if command.last else None
        p = self.params
        self.kinematic = False
        widths, loads = self.arm.fingers()
        for _ in range(round((SPEC.finger_travel / p.close_speed_mps + 0.5) / p.time_step_s)):
            self.arm.squeeze(p.close_speed_mps, command.max_effort)
            self._step()
            widths, loads = self.arm.fingers()
            if command.stop_load_n > 0.0 and min(loads) >= command.stop_load_n:
                self.grip_width, self.grip_load = sum(widths), min(loads)
                pb.setPhysicsEngineParameter(numSolverIterations=p.lift_solver_iterations, physicsClientId=self.client)
                return (True, "done", "") if command.last else None
            if max(widths) <= CLOSED:
                break
        self.grip_width, self.grip_load = sum(widths), min(loads)
        if command.stop_load_n > 0.0:
            return False, "grasp", "the gripper closed on nothing: no motor load"
        return (True, "done", "") if command.last else None

    def follow(self, command: JointTrajectory) -> tuple[bool, TaskStage, str] | None:
        """Follow the trajectory from the joints' position now; an outcome on an emergency stop or at the task's
        end (after holding still, the object held between both fingers or not)."""
        path = FollowedTrajectory(self._joints(), command.points)
        steps = max(1, -(-path.duration_ns // self.step_ns))
        for k in range(1, steps + 1):
            q, qd, qdd = path.at(k * self.step_ns)
            self.target, self.rates = q, (qd, qdd)
            self._step()
            touched = self._touched_static() if command.guarded else ""
            if touched:
                return False, "approach", f"emergency stop: {touched}"
        if not command.last:
            return None
        for _ in range(round(self.params.hold_s / self.params.time_step_s)):
            self._step()
        held = all(self._touches_object(link) for link in FINGER_LINKS)
        if held:
            return True, "done", ""
        return False, "hold", (f"slipped: the object is not between the fingers after the lift "
                               f"(rose {self.lift() * 100:.1f} cm)")

    def lift(self) -> float:
        """How far the object's highest point rose: a plate held at its rim that swings down in the fingers is
        still lifted with them."""
        return self._object_top() - self.start_z

    def take_samples(self) -> list[tuple]:
        samples, self.samples = self.samples, []
        return samples

    def _touched_static(self) -> str:
        """What of the robot touches which of the table and the object's base ('' when nothing does)."""
        for name in ("table", "support"):
            body = self.bodies[name]
            contacts = [] if body is None else pb.getContactPoints(self.arm.body, body, physicsClientId=self.client)
            if contacts:
                part = "the gripper" if any(c[3] >= SPEC.hand_link for c in contacts) else "the arm"
                return f"{part} touched {'the table' if name == 'table' else 'the object' + chr(39) + 's base'}"
        return ""

    def _free(self) -> None:
        """The arm follows its path exactly from where the dynamics left it, at rest, until it touches the object."""
        position = self.arm.joint_states()[0]
        n = len(SPEC.arm_joints)
        self.target, self.fingers = self._reading(np.array(position[:n])), position[n:]
        self.rates = (np.zeros(n), np.zeros(n))
        self.kinematic = True

    def _actual(self) -> np.ndarray:
        """Where the arm's links really go for the target its encoders are to read: the motors off it by the joint
        zero errors, the links off the motors by their gears' twist under the arm's weight there."""
        motors = self.target + self.zero_error
        return motors - self._twist(motors)

    def _reading(self, links: np.ndarray) -> np.ndarray:
        """What the encoders read with the links at ``links``."""
        return links + self._twist(links) - self.zero_error

    def _twist(self, q: np.ndarray) -> np.ndarray:
        """The gears' torsion with the arm standing still at ``q``, in the direction its weight turns each joint
        (the holding torque's sign: a link lags its motor)."""
        sizes = self.params.gear_sizes
        if sizes is None:
            return np.zeros(len(q))
        n = len(q)
        holding = self.arm.inverse_dynamics([*q, *self.fingers], [0.0] * (n + 2), [0.0] * (n + 2))[:n]
        return twist(holding, sizes)

    def _step(self, record: bool = True) -> None:
        """One time step towards the arm's target: the dynamics, or (kinematic) the arm set on its path and the
        world's contacts found; a kinematic arm that touches the object hands over to the dynamics."""
        if self.kinematic:
            velocity, acceleration = self.rates
            self.arm.set_state([*self._actual(), *self.fingers], [*velocity, 0.0, 0.0])
            pb.performCollisionDetection(physicsClientId=self.client)
            self.kinematic = not (pb.getContactPoints(self.arm.body, self.object, physicsClientId=self.client)
                                  or (self.foam is not None and self.foam.overlaps(self.arm.body)))
        if not self.kinematic:
            self.arm.hold(self._actual())
            if self.foam is not None:
                self.foam.apply()
            pb.stepSimulation(physicsClientId=self.client)
        self.steps += 1
        if record and self.steps % self.every == 0:
            if self.kinematic:
                position = [*self.target.tolist(), *self.fingers]
                speeds = [*self.rates[0].tolist(), 0.0, 0.0]
                effort = self.arm.inverse_dynamics([*self._actual(), *self.fingers], speeds,
                                                   [*self.rates[1].tolist(), 0.0, 0.0])
            else:
                actual, speeds, effort = self.arm.joint_states()
                n = len(SPEC.arm_joints)
                position = [*self._reading(np.array(actual[:n])).tolist(), *actual[n:]]
            self.samples.append((self.steps, [*self.believed, *position], [*self.base_velocity, *speeds],
                                 [0.0, 0.0, 0.0, *effort], self._gripper(position)))

    def _gripper(self, position: list[float]) -> tuple[float, float, list[str]]:
        """Total opening, smaller finger load and the bodies the fingers touch."""
        loads = [abs(s[3]) for s in pb.getJointStates(self.arm.body, SPEC.finger_joints, physicsClientId=self.client)]
        touched = sorted(name for name, body in self.bodies.items() if body is not None and any(
            pb.getContactPoints(self.arm.body, body, link, -1, physicsClientId=self.client)
            or (body == self.object and self._touches_object(link)) for link in FINGER_LINKS))
        n = len(SPEC.arm_joints)
        return float(sum(position[n:])), float(min(loads)), touched

    def _touches_object(self, link: int) -> bool:
        """Whether a finger link touches the object: pybullet's contact, or the foam's for a soft object."""
        return bool(pb.getContactPoints(self.object, self.arm.body, -1, link, physicsClientId=self.client)) or (
            self.foam is not None and self.foam.touching(self.arm.body, link))

    def _object_top(self) -> float:
        return pb.getAABB(self.object, physicsClientId=self.client)[1][2]
