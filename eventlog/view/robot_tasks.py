"""The robots' commands and reports on the bus: planned joint trajectories, base goals, gripper commands and
state, faults and task results."""

from __future__ import annotations

import numpy as np
import rerun as rr

from eventlog.files.reader import LogMessage
from eventlog.view.frames import AXIS_LENGTH, pose_transform
from eventlog.view.registry import shows
from eventlog.view.robot import ROBOTS, RobotState
from eventlog.view.scene import LOG, PLOTS, Scene, entity_path
from schemas import BaseGoal, GripperCommand, GripperState, JointTrajectory, RobotFault, TaskResult

PLAN_COLOR = (255, 170, 60)
GOAL_COLOR = (60, 160, 255)


def robot_log(robot: str) -> str:
    return entity_path(LOG, "robots", robot)


def gripper_series(robot: str, unit: str, name: str) -> str:
    return entity_path(PLOTS, f"{robot}_gripper_{unit}", name)


@shows(JointTrajectory.__schema__)
def joint_trajectory(scene: Scene, message: LogMessage, event: JointTrajectory) -> None:
    """A planned motion: for a robot we can rebuild, the path its hand will follow, drawn from the motion's start;
    and a line in the robot's log (except for the stream of one-point ``follow`` set-points of teleoperation)."""
    if len(event.points) < 2:
        return
    duration = event.points[-1].time_from_start_ns / 1e9
    scene.log(robot_log(event.robot), rr.TextLog(
        f"trial {event.trial}: {event.purpose} trajectory, {len(event.points)} points over {duration:.2f} s"
        f"{' (guarded)' if event.guarded else ''}"))
    body = scene.state(RobotState).body(scene, event.robot)
    if body is None:
        return
    if any(len(p.positions) != len(event.joint_names) for p in event.points):
        raise ValueError(f"{len(event.joint_names)} joint names but points of other lengths")
    hand = np.array([body.pose(event.joint_names, p.positions)[-1].translation for p in event.points])
    scene.log(entity_path(ROBOTS, event.robot, "plan"), rr.LineStrips3D([hand], colors=PLAN_COLOR, radii=0.003,
                                                                        labels=[event.purpose], show_labels=False))


@shows(BaseGoal.__schema__)
def base_goal(scene: Scene, message: LogMessage, event: BaseGoal) -> None:
    """Where the mobile base is sent: a frame on the floor."""
    scene.log(entity_path(ROBOTS, event.robot, "base_goal"), pose_transform(event.pose),
              rr.TransformAxes3D(AXIS_LENGTH))
    p = event.pose.position
    scene.log(robot_log(event.robot), rr.TextLog(f"trial {event.trial}: base goal ({p.x:.3f}, {p.y:.3f})"))


@shows(GripperCommand.__schema__)
def gripper_command(scene: Scene, message: LogMessage, event: GripperCommand) -> None:
    """The commanded opening (m; 0 when closing) on the gripper plot, and a line in the robot's log."""
    scene.scalars(gripper_series(event.robot, "m", "commanded"), [0.0 if event.close else event.position])
    what = (f"close until {event.stop_load_n:g} N" if event.close else
            f"open to {event.position:.3f} m (at most {event.max_effort:g} N)")
    scene.log(robot_log(event.robot), rr.TextLog(f"trial {event.trial}: gripper {what}"))


@shows(GripperState.__schema__)
def gripper_state(scene: Scene, message: LogMessage, event: GripperState) -> None:
    """The fingers' opening (m) beside the command, and their load (N) in a plot of its own."""
    scene.scalars(gripper_series(event.robot, "m", "width"), [event.width_m])
    scene.scalars(gripper_series(event.robot, "N", "load"), [event.load_n])


@shows(RobotFault.__schema__)
def robot_fault(scene: Scene, message: LogMessage, event: RobotFault) -> None:
    scene.log(robot_log(event.robot), rr.TextLog(f"trial {event.trial}: {event.command} refused: {event.reason}",
                                                 level=rr.TextLogLevel.WARN))


@shows(TaskResult.__schema__)
def task_result(scene: Scene, message: LogMessage, event: TaskResult) -> None:
    outcome = "done" if event.success else f"failed at {event.stage}: {event.reason}"
    scene.log(robot_log(event.robot), rr.TextLog(
        f"trial {event.trial}: task {outcome} in {event.duration_s:.1f} s (grip {event.grip_width_m:.3f} m, "
        f"{event.grip_load_n:.1f} N, lift {event.object_lift_m:.2f} m)",
        level=rr.TextLogLevel.INFO if event.success else rr.TextLogLevel.WARN))
