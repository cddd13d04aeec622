"""The robots: bodies rebuilt from joint states (link shapes and frames), joint series, gripper state, commands."""

from __future__ import annotations

import rerun as rr

from eventlog.files.reader import LogMessage
from eventlog.view.frames import AXIS_LENGTH, Frames
from eventlog.view.registry import shows
from eventlog.view.robot_model import BUILDERS, RobotBody
from eventlog.view.scene import LOG, PLOTS, WORLD, Scene, entity_path
from eventlog.view.trajectory import Trajectory
from schemas import JointState, RobotCommand

ROBOTS = f"{WORLD}/robots"
TARGET_COLOR = (60, 160, 255)
GRIPPER_KINDS = {"close_gripper": 1.0, "open_gripper": 0.0}
"""Gripper state after a command: 1 closed, 0 open."""


LINK_AXIS = 0.05


class RobotState:
    """Per robot: its rebuilt body, the joint series already named, the trajectory of its commanded targets."""

    def __init__(self) -> None:
        self.named: set[str] = set()
        self.targets: dict[str, Trajectory] = {}
        self.bodies: dict[str, RobotBody] = {}

    def body(self, scene: Scene, robot: str) -> RobotBody | None:
        """The robot's body, built (and its link shapes logged) on first use; None for a robot we cannot build."""
        if robot not in BUILDERS:
            return None
        body = self.bodies.get(robot)
        if body is None:
            body = self.bodies[robot] = RobotBody(robot)
            for link, shapes in body.shapes().items():
                scene.log(link_entity(robot, body.link_name(link)), *shapes, rr.TransformAxes3D(LINK_AXIS), static=True)
            frame = scene.state(Frames).entities[body.frame_name] = entity_path(ROBOTS, robot, body.frame_name)
            scene.log(frame, rr.TransformAxes3D(AXIS_LENGTH), static=True)
        return body

    def flush(self, scene: Scene) -> None:
        for trajectory in self.targets.values():
            trajectory.flush(scene)

    def finish(self, scene: Scene) -> None:
        for trajectory in self.targets.values():
            trajectory.draw(scene)
        for body in self.bodies.values():
            body.close()
        self.bodies.clear()


def link_entity(robot: str, link: str) -> str:
    return entity_path(ROBOTS, robot, "links", link)


def joint_series(robot: str, joint: str) -> str:
    return entity_path(PLOTS, f"{robot}_joints", joint)


@shows(JointState.__schema__)
def joint_state(scene: Scene, message: LogMessage, event: JointState) -> None:
    """Joint positions, one series per joint; for a robot we can rebuild, the world frame of every link."""
    if len(event.position) != len(event.names):
        raise ValueError(f"{len(event.names)} joint names but {len(event.position)} positions")
    state = scene.state(RobotState)
    body = state.body(scene, event.robot)
    if body is not None:
        for pose in body.pose(event.names, event.position):
            scene.transform(link_entity(event.robot, body.link_name(pose.link)), list(pose.translation),
                            list(pose.quaternion))
        frame = body.frame_pose()
        scene.transform(entity_path(ROBOTS, event.robot, body.frame_name), list(frame.translation),
                        list(frame.quaternion))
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
    state.body(scene, event.robot)  # places the robot's own frame, in which its targets may be given
    if event.kind != "move_to":
        detail = f" value {event.value:g}" if event.value else ""
        if event.target is not None:
            p = event.target.position
            detail += f" target ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}) in {event.header.frame_id or 'world'}"
        scene.log(entity_path(LOG, "robots", event.robot), rr.TextLog(f"trial {event.trial}: {event.kind}{detail}"))
    if event.kind in GRIPPER_KINDS:
        scene.scalars(entity_path(PLOTS, f"{event.robot}_gripper_0-1", "closed"), [GRIPPER_KINDS[event.kind]])
    if event.target is None:
        return
    parent = scene.state(Frames).entity(event.header.frame_id)
    target = entity_path(ROBOTS, event.robot, "target") if parent == WORLD else f"{parent}/target_{event.robot}"
    trajectory = state.targets.get(target)
    if trajectory is None:
        trajectory = state.targets[target] = Trajectory(f"{target}_path", TARGET_COLOR)
        scene.log(target, rr.TransformAxes3D(AXIS_LENGTH / 2), static=True)
    p, q = event.target.position, event.target.orientation
    scene.transform(target, [p.x, p.y, p.z], [q.x, q.y, q.z, q.w])
    trajectory.add(scene, (p.x, p.y, p.z))
