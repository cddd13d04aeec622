"""Robot commands and robot state, shared by both experiments' robots (ROS-like layouts).

Commands (planners -> robots): ``JointTrajectory`` (trajectory_msgs/JointTrajectory), ``GripperCommand``
(control_msgs/GripperCommand), ``BaseGoal`` (a geometry_msgs/PoseStamped goal for the base). State (robots ->
everyone): ``JointState`` (sensor_msgs/JointState), ``GripperState``, ``RobotFault``, ``TaskResult``.
Every command names the trial it belongs to; ``last`` marks the last command of a trial's task, after which the
robot reports a ``TaskResult``. ``RobotCommand`` is a Cartesian set-point (teleoperation, before IK).
"""

from __future__ import annotations

from typing import Literal

import msgspec

from ._base import Event
from .geometry import Pose

TaskStage = Literal["idle", "reach", "approach", "grasp", "lift", "hold", "done", "fault"]
"""The step a robot's task ended in."""


class JointState(Event, kw_only=True):
    """Joint positions (rad or m), velocities and efforts, in ``names`` order."""

    robot: str
    names: list[str]
    position: list[float]
    velocity: list[float]
    effort: list[float]


class RobotCommand(Event, kw_only=True):
    """One Cartesian command to a robot. ``target`` is in ``header.frame_id`` where the kind needs one."""

    robot: str
    kind: Literal["move_base", "move_to", "approach", "close_gripper", "open_gripper", "lift", "stop"]
    trial: int
    target: Pose | None = None
    value: float = 0.0
    """Kind-specific scalar: lift height (m), gripper force threshold (N), base distance (m)."""


class JointTrajectoryPoint(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """One point of a joint trajectory: where the joints are ``time_from_start_ns`` after its start."""

    positions: list[float]
    velocities: list[float]
    accelerations: list[float]
    time_from_start_ns: int


class JointTrajectory(Event, kw_only=True):
    """A timed joint motion, starting at ``header.stamp_ns`` (or when the robot is done with the commands before).

    ``purpose`` names the motion ("pregrasp", "approach", "lift", "move", "follow"); a ``guarded`` motion stops
    the robot when it touches anything but the target (an emergency stop).
    """

    robot: str
    trial: int
    joint_names: list[str]
    points: list[JointTrajectoryPoint]
    purpose: str = "move"
    guarded: bool = False
    last: bool = False


class GripperCommand(Event, kw_only=True):
    """Open the fingers to ``position`` (their total opening, m) with at most ``max_effort`` (N), or close them
    (``close``) until each finger's motor load reaches ``stop_load_n`` (0: keep squeezing)."""

    robot: str
    trial: int
    position: float = 0.0
    max_effort: float = 0.0
    close: bool = False
    stop_load_n: float = 0.0
    settle_s: float = 0.0
    """Time the robot keeps the fingers' dynamics running after the command (a gripper closing on cloth)."""
    last: bool = False


class BaseGoal(Event, kw_only=True):
    """Drive the mobile base to ``pose`` (in ``header.frame_id``, the world); the base stays on the floor."""

    robot: str
    trial: int
    pose: Pose
    last: bool = False


class GripperState(Event, kw_only=True):
    """The fingers' total opening (m), the smaller finger motor load (N) and what the fingers touch."""

    robot: str
    width_m: float
    load_n: float
    contacts: list[str] = msgspec.field(default_factory=list)


class RobotFault(Event, kw_only=True):
    """A command the robot refused (unreachable, beyond its joint limits, not finite) or stopped on."""

    robot: str
    trial: int
    command: str
    """The refused command's schema name."""
    reason: str


class TaskResult(Event, kw_only=True):
    """What the robot reports once a trial's task is done: its outcome and the last measurements."""

    robot: str
    trial: int
    success: bool
    stage: TaskStage
    """The step the task ended in."""
    reason: str = ""
    grip_width_m: float = 0.0
    grip_load_n: float = 0.0
    object_lift_m: float = 0.0
    """How far the held object rose (the lift's measurement); 0 for a robot that lifts nothing."""
    duration_s: float = 0.0
    """From the task's first command to its end."""
