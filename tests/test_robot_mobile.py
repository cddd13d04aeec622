"""The mobile manipulator: verified IK, Eq. 3 reach, bad instructions, and an ideal drag grasping a box."""

from __future__ import annotations

import math

import msgspec
import numpy as np
import pytest

from consumers import ConsumerGraph
from consumers.laser import LaserDrag, LaserGraspPose
from consumers.robots import MobileGrasp
from consumers.robots.manipulator import MobileManipulator, max_reach
from consumers.robots.planning import MobileParams, plan_grasp
from consumers.robots.sim import connect, disconnect
from producers.laser_session import laser_session
from schemas import FrameTransform, Header, ObjectTruth, Pose, Quaternion, Vector3, topics
from schemas.conventions.transforms import homogeneous, matrix_pose
from schemas.laser import LaserGrasp, LaserGraspResult


@pytest.fixture(scope="module")
def arm() -> MobileManipulator:
    client = connect(1.0 / 240.0)
    yield MobileManipulator(client, (0.3, -0.2, 0.4))
    disconnect(client)


def test_ik_reaches_reachable_poses_within_1_cm_and_5_degrees(arm: MobileManipulator) -> None:
    rng = np.random.default_rng(4)
    for q in rng.uniform(0.5 * arm.lower, 0.5 * arm.upper, (12, len(arm.lower))):
        target = arm.fk(q)
        solution = arm.ik(target, arm.spec.home)
        reached = arm.fk(solution.q)
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 0.01
        assert math.degrees(solution.orientation_error) < 5.0
        assert solution.position_error == pytest.approx(np.linalg.norm(reached[:3, 3] - target[:3, 3]), abs=1e-9)


def test_the_reach_of_eq_3_bounds_every_tool_position(arm: MobileManipulator) -> None:
    rng = np.random.default_rng(9)
    origin = arm.base_origin()
    far = max(np.linalg.norm(arm.fk(q)[:3, 3] - origin) for q in rng.uniform(arm.lower, arm.upper, (200, 6)))
    assert 0.9 < far <= max_reach() + 1e-9 < 1.2


def _grasp(position: tuple[float, float, float], rotation: np.ndarray, trial: int = 0) -> LaserGrasp:
    """A found grasp given in a laser frame that coincides with the world."""
    pose = matrix_pose(homogeneous(rotation, np.array(position)))
    return LaserGrasp(header=Header(0, 1_000_000_000, "laser"), trial=trial, object_id="J", mode="left", found=True,
                      pose=pose, world_pose=pose, rotation=[float(v) for v in rotation.ravel()])


DOWN = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""Approach straight down, closing along world y."""


@pytest.mark.parametrize(("position", "stage", "reason"), [
    ((0.5, 0.0, 3.0), "reach", "out of reach"),
    ((0.5, 0.0, 1.15), "ik", "IK failed"),
])
def test_unreachable_grasps_give_a_reason(position: tuple[float, float, float], stage: str, reason: str) -> None:
    client = connect(1.0 / 240.0)
    try:
        plan = plan_grasp(MobileManipulator(client), homogeneous(DOWN, np.array(position)), np.eye(4), MobileParams())
    finally:
        disconnect(client)
    assert not plan.found and plan.stage == stage and plan.reason.startswith(reason), plan.reason


def _results(outputs: list[tuple[str, object]]) -> list[LaserGraspResult]:
    return [e for t, e in outputs if t == topics.LASER_RESULT]


def test_a_grasp_without_object_truth_or_instruction_is_reported() -> None:
    robot = MobileGrasp()
    lost = LaserGrasp(header=Header(0, 5, "laser"), trial=2, object_id="K", mode="right", found=False,
                      reason="points are collinear: no plane")
    out = list(robot.on_event(topics.LASER_GRASP, lost))
    out += robot.on_event(topics.LASER_GRASP, _grasp((0.5, 0.0, 0.3), DOWN, trial=3))
    out += robot.finish()
    results = _results(out)
    assert [(r.trial, r.success, r.stage) for r in results] == [(2, False, "instruction"), (3, False, "instruction")]
    assert results[0].reason == "points are collinear: no plane"
    assert results[1].reason.startswith("no object truth")


def test_a_broken_pan_tilt_pose_leaves_the_grasp_without_a_world_pose() -> None:
    robot = MobileGrasp()
    truth = ObjectTruth(header=Header(0, 0, "world"), trial=0, object_id="J", name="wrapping container",
                        pose=Pose(Vector3(0.5, 0.0, 0.28)), size=Vector3(0.3, 0.05, 0.05))
    broken = FrameTransform(header=Header(0, 0, "world"), parent_frame_id="world", child_frame_id="laser",
                            translation=Vector3(0.0, 0.0, 1.0), rotation=Quaternion(0.0, 0.0, 0.0, 0.0))
    out = list(robot.on_event(topics.LASER_POSE, broken)) + list(robot.on_event(topics.TRUTH_OBJECT, truth))
    out += robot.on_event(topics.LASER_GRASP, _grasp((0.5, 0.0, 0.3), DOWN))
    (result,) = _results(out + list(robot.finish()))
    assert not result.success and "pan-tilt pose is unknown" in result.reason


def test_a_far_grasp_drives_the_base_first() -> None:
    robot = MobileGrasp()
    truth = ObjectTruth(header=Header(0, 0, "world"), trial=0, object_id="I", name="measuring tape",
                        pose=Pose(Vector3(0.9, 0.3, 0.22)), size=Vector3(0.044, 0.068, 0.068))
    out = list(robot.on_event(topics.TRUTH_OBJECT, truth))
    out += robot.on_event(topics.LASER_POSE, FrameTransform(header=Header(0, 0, "world"), parent_frame_id="world",
                                                            child_frame_id="laser", translation=Vector3(0.0, 0.0, 0.0),
                                                            rotation=Quaternion(0.0, 0.0, 0.0, 1.0)))
    out += robot.on_event(topics.LASER_GRASP, _grasp((0.9, 0.3, 0.3), DOWN))
    (result,) = _results(out)
    assert result.base_travel_m > 0.2 and result.stage != "reach", result.reason
    xs = [e.position[0] for t, e in out if t == topics.MOBILE_JOINTS]
    assert xs[0] < xs[-1] and len(set(xs)) > 5
    for _, event in out:
        msgspec.json.encode(event)


def _run_session(object_id: str, seed: int) -> list[tuple[str, object]]:
    graph = ConsumerGraph([LaserDrag(), LaserGraspPose(), MobileGrasp()])
    out = [o for topic, event in laser_session(seed, object_id, 0) for o in graph.feed(topic, event)]
    return out + graph.finish()


def test_an_ideal_drag_on_a_box_grasps_it_and_replays_identically() -> None:
    first = _run_session("J", 3)
    results = _results(first)
    assert len(results) == 1 and results[0].success, results[0].reason
    assert results[0].stage == "done" and results[0].object_lift_m > 0.3
    commands = [e.kind for t, e in first if t == topics.MOBILE_COMMAND]
    assert commands == ["move_base", "open_gripper", "move_to", "approach", "close_gripper", "lift"]
    joints = [e for t, e in first if t == topics.MOBILE_JOINTS]
    stamps = np.diff([j.header.stamp_ns for j in joints])
    assert len(joints) > 100 and np.all(stamps == 20_000_000)  # 50 Hz on the simulated clock
    second = _run_session("J", 3)
    assert [msgspec.json.encode(e) for _, e in first] == [msgspec.json.encode(e) for _, e in second]


def test_in_free_space_the_arm_reports_the_motion_of_its_path() -> None:
    """Before it touches anything the arm follows its joint path without stepping the dynamics: its velocities
    are the rate of change of its positions and its torques carry it against gravity."""
    out = _run_session("J", 3)
    commands = {e.kind: e.header.stamp_ns for t, e in out if t == topics.MOBILE_COMMAND}
    moving = [e for t, e in out if t == topics.MOBILE_JOINTS and commands["move_to"] < e.header.stamp_ns
              < commands["approach"]]
    arm = slice(3, 9)  # after the base's x, y, yaw
    position = np.array([e.position[arm] for e in moving])
    velocity = np.array([e.velocity[arm] for e in moving])
    assert len(moving) > 10 and np.abs(velocity).max() > 0.1
    np.testing.assert_allclose(velocity[1:-1], (position[2:] - position[:-2]) / 0.04, atol=0.01)
    assert min(abs(e.effort[4]) for e in moving) > 1.0  # the shoulder pitch holds the arm up
