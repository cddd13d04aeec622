"""The robots: joint angles as time series, gripper state, commands and their targets."""

from __future__ import annotations

import rerun as rr

from schemas import JointState, RobotCommand

from ..log_reader import LogMessage
from .frames import AXIS_LENGTH, Frames
from .registry import shows
from .scene import LOG, PLOTS, WORLD, Scene, entity_path
from .trajectory import Trajectory

ROBOTS = f"{WORLD}/robots"
TARGET_COLOR = (60, 160, 255)
GRIPPER_KINDS = {"close_gripper": 1.0, "open_gripper": 0.0}
"""Gripper state after a command: 1 closed, 0 open."""


class RobotState:
    """Per robot: the joint series already named, and the trajectory of its commanded targets."""

    def __init__(self) -> None:
        self.named: set[str] = set()
        self.targets: dict[str, Trajectory] = {}

    def finish(self, scene: Scene) -> None:
        for trajectory in self.targets.values():
            trajectory.draw(scene)


def joint_series(robot: str, joint: str) -> str:
    return entity_path(PLOTS, "robots", robot, "joints", joint)


@shows(JointState.__schema__)
def joint_state(scene: Scene, message: LogMessage, event: JointState) -> None:
    """Joint positions, one series per joint."""
    if len(event.position) != len(event.names):
        raise ValueError(f"{len(event.names)} joint names but {len(event.position)} positions")
    state = scene.state(RobotState)
    for name, position in zip(event.names, event.position):
        entity = joint_series(event.robot, name)
        if entity not in state.named:
            scene.log(entity, rr.SeriesLines(names=[name]), static=True)
            state.named.add(entity)
        scene.scalars(entity, [position])


@shows(RobotCommand.__schema__)
def robot_command(scene: Scene, message: LogMessage, event: RobotCommand) -> None:
    """A command: its target as a frame and on the trial's path of targets, the gripper state, and (except for
    the stream of ``move_to`` set-points) a text log."""
    state = scene.state(RobotState)
    if event.kind != "move_to":
        detail = f" value {event.value:g}" if event.value else ""
        if event.target is not None:
            p = event.target.position
            detail += f" target ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}) in {event.header.frame_id or 'world'}"
        scene.log(entity_path(LOG, "robots", event.robot), rr.TextLog(f"trial {event.trial}: {event.kind}{detail}"))
    if event.kind in GRIPPER_KINDS:
        scene.scalars(entity_path(PLOTS, "robots", event.robot, "gripper_closed"), [GRIPPER_KINDS[event.kind]])
    if event.target is None:
        return
    parent = scene.state(Frames).entity(event.header.frame_id)
    base = entity_path(ROBOTS, event.robot) if parent == WORLD else entity_path(parent, "robots", event.robot)
    trajectory = state.targets.get(base)
    if trajectory is None:
        trajectory = state.targets[base] = Trajectory(f"{base}/target_path", TARGET_COLOR)
        scene.log(f"{base}/target", rr.TransformAxes3D(AXIS_LENGTH / 2), static=True)
    p, q = event.target.position, event.target.orientation
    scene.transform(f"{base}/target", [p.x, p.y, p.z], [q.x, q.y, q.z, q.w])
    trajectory.add(scene, (p.x, p.y, p.z))
