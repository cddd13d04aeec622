"""The teach arm: to the baseline grasp, along the teleoperation targets, closing at the tap."""

from __future__ import annotations

import math

import msgspec
import numpy as np
import pybullet as pb
import pytest

from consumers.robots import TeachArm
from consumers.robots.panda import SPEC, Panda
from consumers.robots.sim import connect, disconnect
from consumers.robots.teach_arm import ROBOT, TeachArmParams, down_pose
from schemas import GraspPoint, Header, Pose, Quaternion, RobotCommand, TrialStart, Vector3, topics
from schemas.teach import BASELINE_GRASP, TEACH_COMMAND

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
    arm = TeachArm()
    out = [o for topic, event in events for o in arm.on_event(topic, event)]
    return out + list(arm.finish())


@pytest.fixture(scope="module")
def outputs() -> list[tuple[str, object]]:
    return _run(_events())


def _tool_at(q: list[float]) -> np.ndarray:
    client = connect(0.004)
    try:
        return Panda(client, TeachArmParams().base).fk(q[:7])
    finally:
        disconnect(client)


def _state_at(outputs: list[tuple[str, object]], stamp_ns: int):
    return max((e for t, e in outputs if t == topics.TEACH_ARM_JOINTS and e.header.stamp_ns <= stamp_ns),
               key=lambda e: e.header.stamp_ns)


def test_joint_states_are_50_hz_and_never_ahead_of_the_input(outputs) -> None:
    stamps = [e.header.stamp_ns for t, e in outputs if t == topics.TEACH_ARM_JOINTS]
    assert len(stamps) > 200 and set(np.diff(stamps)) == {20_000_000}
    assert stamps[-1] == 6 * S  # the gripper settles for a second after the tap


def test_the_arm_reaches_the_baseline_grasp_then_follows_the_hand(outputs) -> None:
    commands = [e for t, e in outputs if t == topics.TEACH_ARM_EXECUTED]
    assert [c.kind for c in commands] == ["move_to", "close_gripper"]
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


def test_an_unreachable_target_stops_the_arm_with_its_error() -> None:
    events = _events()[:2]
    events[1] = (BASELINE_GRASP, GraspPoint(header=Header(0, S, "world"), trial=0, source="baseline", u=0, v=0, z=0.8,
                                            theta=0.0, position=Vector3(2.5, 0.0, 0.3)))
    commands = [e for t, e in _run(events) if t == topics.TEACH_ARM_EXECUTED]
    assert [c.kind for c in commands] == ["move_to", "stop"] and commands[1].value > 0.5


def test_replaying_the_teach_arm_gives_identical_events(outputs) -> None:
    again = _run(_events())
    assert [msgspec.json.encode(e) for _, e in again] == [msgspec.json.encode(e) for _, e in outputs]


def test_a_broken_teleoperation_target_stops_the_arm_without_a_target() -> None:
    events = _events()[:3]
    broken = events[2][1]
    events[2] = (TEACH_COMMAND, msgspec.structs.replace(broken, target=Pose(Vector3(0.1, 0.0, 0.3),
                                                                             Quaternion(0.0, 0.0, 0.0, 0.0))))
    commands = [e for t, e in _run(events) if t == topics.TEACH_ARM_EXECUTED]
    assert [(c.kind, c.target) for c in commands][1] == ("stop", None)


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
        arm = Panda(client, TeachArmParams().base)
        arm.hold(SPEC.home)
        arm.hold_fingers(SPEC.finger_travel, TeachArmParams().grip_force_n)
        for _ in range(250):
            pb.stepSimulation(physicsClientId=client)
        _, _, held = arm.joint_states()
    finally:
        disconnect(client)
    np.testing.assert_allclose(standing.effort[:7], held[:7], atol=0.05)
    assert np.abs(standing.effort[1]) > 5.0  # the shoulder carries the arm
