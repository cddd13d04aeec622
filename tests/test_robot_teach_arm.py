"""The teach arm, planner and simulated driver: to the baseline grasp, along the teleoperation targets, closing at
the tap; commands it cannot take are reported, never raised."""

from __future__ import annotations

import math

import msgspec
import numpy as np
import pybullet as pb
import pytest

from consumers import ConsumerGraph
from consumers.robots import TeachArmPlanner
from consumers.robots.panda import SPEC, Panda
from consumers.robots.sim import connect, disconnect
from consumers.robots.teach_arm import ROBOT, TeachArmParams, down_pose
from eventlog.runtime.robots import ClosedLoop
from producers.robots import TeachArmDriver
from schemas import (
    GraspPoint,
    Header,
    JointTrajectory,
    JointTrajectoryPoint,
    Pose,
    Quaternion,
    RobotCommand,
    TrialStart,
    Vector3,
    topics,
)
from schemas.layout import TEACH_ARM_BASE
from schemas.teach import BASELINE_GRASP, TEACH_COMMAND, skipped_topic

S = 1_000_000_000


def _events(theta: float = 0.4) -> list[tuple[str, object]]:
    events: list[tuple[str, object]] = [(topics.TRIAL, TrialStart(header=Header(0, 0), trial=0, scenario="teach"))]
    events.append((BASELINE_GRASP, GraspPoint(header=Header(0, S, "world"), trial=0, source="baseline", u=320, v=240,
                                              z=0.8, theta=theta, position=Vector3(0.05, 0.02, 0.235))))
    for k in range(110):  # ~110 Hz teleoperation targets: 6 cm along y and a 0.3 rad turn over one second
        t = 3 * S + k * S // 110
        s = k / 109
        yaw = theta + 0.3 * s
        target = Pose(Vector3(0.05, 0.02 + 0.06 * s, 0.235), Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))
        events.append((TEACH_COMMAND, RobotCommand(header=Header(k, t, "world"), robot=ROBOT, kind="move_to", trial=0,
                                                   target=target)))
    events.append((TEACH_COMMAND, RobotCommand(header=Header(110, 5 * S, "world"), robot=ROBOT, kind="close_gripper",
                                               trial=0)))
    return events


def _run(events: list[tuple[str, object]]) -> list[tuple[str, object]]:
    loop = ClosedLoop(ConsumerGraph([TeachArmPlanner()]), [TeachArmDriver()])
    out = [o for topic, event in events for o in loop.feed(topic, event)]
    return out + loop.finish()


@pytest.fixture(scope="module")
def outputs() -> list[tuple[str, object]]:
    return _run(_events())


def _tool_at(q: list[float]) -> np.ndarray:
    client = connect(0.004)
    try:
        return Panda(client, TEACH_ARM_BASE).fk(q[:7])
    finally:
        disconnect(client)


def _state_at(outputs: list[tuple[str, object]], stamp_ns: int):
    return max((e for t, e in outputs if t == topics.TEACH_ARM_JOINTS and e.header.stamp_ns <= stamp_ns),
               key=lambda e: e.header.stamp_ns)


def test_joint_states_are_50_hz_and_never_ahead_of_the_input(outputs) -> None:
    stamps = [e.header.stamp_ns for t, e in outputs if t == topics.TEACH_ARM_JOINTS]
    assert len(stamps) > 200 and set(np.diff(stamps)) == {20_000_000}
    assert stamps[-1] == 6 * S  # the gripper settles for a second after the tap


def test_the_arm_reports_the_task_done_once_the_gripper_has_settled(outputs) -> None:
    (result,) = [e for t, e in outputs if t == topics.TEACH_ARM_RESULT]
    assert result.header.stamp_ns == 6 * S and result.trial == 0 and result.duration_s == pytest.approx(5.0)
    assert not result.success and result.reason == "the gripper closed on nothing"  # no cloth in the arm's world
    grippers = [e for t, e in outputs if t == topics.TEACH_ARM_GRIPPER]
    assert len(grippers) == len([1 for t, _ in outputs if t == topics.TEACH_ARM_JOINTS])


def test_the_arm_reaches_the_baseline_grasp_then_follows_the_hand(outputs) -> None:
    trajectories = [e for t, e in outputs if t == topics.TEACH_ARM_TRAJECTORY]
    assert trajectories[0].purpose == "move" and {t.purpose for t in trajectories[1:]} == {"follow"}
    assert 30 <= len(trajectories) - 1 <= 55  # 110 targets in a second, each at least 20 ms after the last solved
    assert [e.close for t, e in outputs if t == topics.TEACH_ARM_GRIPPER_COMMAND] == [True]
    at_baseline = _tool_at(_state_at(outputs, 3 * S).position)
    target = down_pose(np.array([0.05, 0.02, 0.255]), 0.4)
    assert np.linalg.norm(at_baseline[:3, 3] - target[:3, 3]) < 0.01
    assert math.degrees(math.acos(np.clip((np.trace(at_baseline[:3, :3].T @ target[:3, :3]) - 1) / 2, -1, 1))) < 5
    followed = _tool_at(_state_at(outputs, 5 * S).position)
    np.testing.assert_allclose(followed[:3, 3], [0.05, 0.08, 0.255], atol=0.01)
    closing = np.degrees(math.atan2(followed[1, 0], followed[0, 0]))
    assert abs(((closing - math.degrees(0.7)) + 90) % 180 - 90) < 5
    final = _state_at(outputs, 6 * S)
    assert max(final.position[7:]) < 0.005  # closed on nothing: no cloth in this world


def _skips(outputs: list[tuple[str, object]]) -> list[str]:
    return [e.reason for t, e in outputs if t == skipped_topic("teach.arm")]


def test_an_unreachable_target_is_reported_and_the_arm_stays() -> None:
    events = _events()[:2]
    events[1] = (BASELINE_GRASP, GraspPoint(header=Header(0, S, "world"), trial=0, source="baseline", u=0, v=0, z=0.8,
                                            theta=0.0, position=Vector3(2.5, 0.0, 0.3)))
    out = _run(events)
    assert not [e for t, e in out if t == topics.TEACH_ARM_TRAJECTORY]
    (reason,) = _skips(out)
    assert "IK found no joints" in reason and "the arm keeps its last target" in reason


def test_replaying_the_teach_arm_gives_identical_events(outputs) -> None:
    again = _run(_events())
    assert [msgspec.json.encode(e) for _, e in again] == [msgspec.json.encode(e) for _, e in outputs]


def test_a_broken_teleoperation_target_stops_the_arm_without_a_target() -> None:
    events = _events()[:3]
    broken = events[2][1]
    events[2] = (TEACH_COMMAND, msgspec.structs.replace(broken, target=Pose(Vector3(0.1, 0.0, 0.3),
                                                                             Quaternion(0.0, 0.0, 0.0, 0.0))))
    out = _run(events)
    assert len([e for t, e in out if t == topics.TEACH_ARM_TRAJECTORY]) == 1  # the baseline move only
    assert "a target that is not finite is ignored" in _skips(out)[0]


def test_without_robot_state_the_planner_says_so() -> None:
    planner = TeachArmPlanner()
    out = [o for topic, event in _events()[:2] for o in planner.on_event(topic, event)]
    (reason,) = _skips(out)
    assert f"no robot state on {topics.TEACH_ARM_JOINTS}" in reason


@pytest.mark.parametrize(("points", "fault"), [
    ([JointTrajectoryPoint([float("nan")] * 7, [0.0] * 7, [0.0] * 7, S)], "not finite"),
    ([JointTrajectoryPoint([*SPEC.home[:6], 4.0], [0.0] * 7, [0.0] * 7, S)], "beyond its limits"),
    ([], "no points"),
])
def test_a_trajectory_the_arm_cannot_follow_is_refused_and_the_next_trial_goes_on(points, fault) -> None:
    names = list(SPEC.joint_names[:7])
    bad = JointTrajectory(header=Header(0, S, "world"), robot=ROBOT, trial=0, joint_names=names, points=points)
    driver = TeachArmDriver()
    out = list(driver.on_event(topics.TRIAL, TrialStart(header=Header(0, 0), trial=0, scenario="teach")))
    out += driver.on_event(topics.TEACH_ARM_TRAJECTORY, bad)
    (refused,) = [e for t, e in out if t == topics.TEACH_ARM_FAULT]
    (result,) = [e for t, e in out if t == topics.TEACH_ARM_RESULT]
    assert fault in refused.reason and refused.command == "eventlog.JointTrajectory"
    assert result.stage == "fault" and not result.success
    nxt = list(driver.on_event(topics.TRIAL, TrialStart(header=Header(1, 2 * S), trial=1, scenario="teach")))
    assert [e.header.stamp_ns for t, e in nxt if t == topics.TEACH_ARM_JOINTS][-1] == 2 * S


def test_the_arm_following_its_path_reports_what_its_dynamics_would(outputs) -> None:
    """In free space the arm follows its joint path without stepping the dynamics: its velocities are the rate
    of change of its positions, and standing still its torques are those its motors hold it up with."""
    states = [e for t, e in outputs if t == topics.TEACH_ARM_JOINTS]
    moving = [e for e in states if 1.1 * S < e.header.stamp_ns < 2.9 * S]  # the move to the baseline grasp
    position, velocity = np.array([e.position for e in moving]), np.array([e.velocity for e in moving])
    assert np.abs(velocity).max() > 0.1
    np.testing.assert_allclose(velocity[1:-1], (position[2:] - position[:-2]) / 0.04, atol=0.01)
    standing = next(e for e in states if e.header.stamp_ns == S // 2)
    client = connect(0.004)
    try:
        arm = Panda(client, TEACH_ARM_BASE)
        arm.hold(SPEC.home)
        arm.hold_fingers(SPEC.finger_travel, TeachArmParams().grip_force_n)  # the driver's open force too
        for _ in range(250):
            pb.stepSimulation(physicsClientId=client)
        _, _, held = arm.joint_states()
    finally:
        disconnect(client)
    np.testing.assert_allclose(standing.effort[:7], held[:7], atol=0.05)
    assert np.abs(standing.effort[1]) > 5.0  # the shoulder carries the arm
