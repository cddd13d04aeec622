"""The mobile manipulator, planner and simulated driver: verified IK, Eq. 3 reach, bad instructions and commands,
and an ideal drag grasping a box through the closed loop."""

from __future__ import annotations

import dataclasses
import math

import msgspec
import numpy as np
import pytest

from consumers import ConsumerGraph
from consumers.laser import LaserDrag, LaserEvaluationConsumer, LaserGraspPose
from consumers.laser.evaluation import failure_kind
from consumers.robots import MobilePlanner
from consumers.robots.manipulator import SPEC, MobileManipulator, max_reach, robot_frame
from consumers.robots.mobile import ROBOT
from consumers.robots.planning import MobileParams, plan_grasp
from consumers.robots.sim import connect, disconnect
from eventlog.runtime.robots import ClosedLoop
from producers.laser_session import laser_session
from producers.robots import MobileDriver
from producers.robots.gears import CSF_RATIO_50, smallest_size, twist
from producers.robots.mobile import CSF_SIZES, NAMES, MobileRobotParams
from producers.scenes.objects import OBJECTS
from schemas import (
    BaseGoal,
    FrameTransform,
    GripperCommand,
    Header,
    JointState,
    JointTrajectory,
    JointTrajectoryPoint,
    ObjectTruth,
    Pose,
    Quaternion,
    TrialStart,
    Vector3,
    topics,
)
from schemas.conventions.transforms import homogeneous, matrix_pose
from schemas.laser import LaserGrasp, LaserGraspResult
from schemas.layout import MOBILE_START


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
LEVEL = FrameTransform(header=Header(0, 0, "world"), parent_frame_id="world", child_frame_id="laser",
                       translation=Vector3(0.0, 0.0, 0.0), rotation=Quaternion(0.0, 0.0, 0.0, 1.0))
"""A pan-tilt frame that coincides with the world."""
AT_START = JointState(header=Header(0, 0, "world"), robot=ROBOT, names=list(NAMES),
                      position=[*MOBILE_START, *SPEC.home, SPEC.finger_travel, SPEC.finger_travel],
                      velocity=[0.0] * len(NAMES), effort=[0.0] * len(NAMES))


@pytest.mark.parametrize(("position", "stage", "reason"), [
    ((0.5, 0.0, 3.0), "reach", "out of reach"),
    ((0.5, 0.0, 1.15), "ik", "IK failed"),
])
def test_unreachable_grasps_give_a_reason(position: tuple[float, float, float], stage: str, reason: str) -> None:
    client = connect(1.0 / 240.0)
    try:
        plan = plan_grasp(MobileManipulator(client), homogeneous(DOWN, np.array(position)), np.eye(4), MobileParams(),
                          MOBILE_START)
    finally:
        disconnect(client)
    assert not plan.found and plan.stage == stage and plan.reason.startswith(reason), plan.reason


def _results(outputs: list[tuple[str, object]]) -> list[LaserGraspResult]:
    return [e for t, e in outputs if t == topics.LASER_RESULT]


def test_a_lost_instruction_no_robot_state_and_no_robot_result_are_reported() -> None:
    planner = MobilePlanner()
    lost = LaserGrasp(header=Header(0, 5, "laser"), trial=2, object_id="K", mode="right", found=False,
                      reason="points are collinear: no plane")
    out = list(planner.on_event(topics.LASER_GRASP, lost)) + list(planner.on_event(topics.LASER_POSE, LEVEL))
    out += planner.on_event(topics.LASER_GRASP, _grasp((0.5, 0.0, 0.3), DOWN, trial=3))
    out += planner.on_event(topics.MOBILE_JOINTS, AT_START)
    out += planner.on_event(topics.LASER_GRASP, _grasp((0.5, 0.0, 0.3), DOWN, trial=4))
    assert {t for t, _ in out} >= {topics.MOBILE_BASE_GOAL, topics.MOBILE_TRAJECTORY, topics.MOBILE_GRIPPER_COMMAND}
    out += planner.finish()
    results = _results(out)
    assert [(r.trial, r.success, r.stage) for r in results] == [(2, False, "instruction"), (3, False, "instruction"),
                                                                 (4, False, "robot")]
    assert results[0].reason == "points are collinear: no plane"
    assert results[1].reason.startswith("no robot state")
    assert results[2].reason.startswith("no robot result")


def test_a_broken_pan_tilt_pose_leaves_the_grasp_without_a_world_pose() -> None:
    planner = MobilePlanner()
    broken = FrameTransform(header=Header(0, 0, "world"), parent_frame_id="world", child_frame_id="laser",
                            translation=Vector3(0.0, 0.0, 1.0), rotation=Quaternion(0.0, 0.0, 0.0, 0.0))
    out = list(planner.on_event(topics.LASER_POSE, broken)) + list(planner.on_event(topics.MOBILE_JOINTS, AT_START))
    out += planner.on_event(topics.LASER_GRASP, _grasp((0.5, 0.0, 0.3), DOWN))
    (result,) = _results(out + list(planner.finish()))
    assert not result.success and "pan-tilt pose is unknown" in result.reason


def _loop() -> ClosedLoop:
    return ClosedLoop(ConsumerGraph([LaserDrag(), LaserGraspPose(), MobilePlanner()]), [MobileDriver()])


def _trial_start(trial: int, object_id: str, stamp_ns: int = 0) -> TrialStart:
    return TrialStart(header=Header(trial, stamp_ns), trial=trial, scenario="laser", object_id=object_id)


def test_a_far_grasp_drives_the_base_first() -> None:
    loop = _loop()
    truth = ObjectTruth(header=Header(0, 0, "world"), trial=0, object_id="I", name="measuring tape",
                        pose=Pose(Vector3(0.9, 0.3, 0.22)), size=Vector3(0.044, 0.068, 0.068))
    out = loop.feed(topics.TRIAL, _trial_start(0, "I")) + loop.feed(topics.TRUTH_OBJECT, truth)
    out += loop.feed(topics.LASER_POSE, LEVEL) + loop.feed(topics.LASER_GRASP, _grasp((0.9, 0.3, 0.3), DOWN))
    (result,) = _results(out)
    assert result.base_travel_m > 0.2 and result.stage != "reach", result.reason
    xs = [e.position[0] for t, e in out if t == topics.MOBILE_JOINTS]
    assert xs[0] < xs[-1] and len(set(xs)) > 5
    for _, event in out:
        msgspec.json.encode(event)


def _run_session(object_id: str, seed: int, loop: ClosedLoop | None = None) -> list[tuple[str, object]]:
    loop = loop or _loop()
    out = [o for topic, event in laser_session(seed, object_id, 0) for o in loop.feed(topic, event)]
    return out + loop.finish()


@pytest.fixture(scope="module")
def box_run() -> list[tuple[str, object]]:
    return _run_session("J", 3)


def test_an_ideal_drag_on_a_box_grasps_it_and_replays_identically(box_run) -> None:
    results = _results(box_run)
    assert len(results) == 1 and results[0].success, results[0].reason
    assert results[0].stage == "done" and results[0].object_lift_m > 0.3
    commands = [(type(e).__name__, getattr(e, "purpose", "")) for t, e in box_run if t in
                (topics.MOBILE_BASE_GOAL, topics.MOBILE_GRIPPER_COMMAND, topics.MOBILE_TRAJECTORY)]
    assert commands == [("BaseGoal", ""), ("GripperCommand", ""), ("JointTrajectory", "pregrasp"),
                        ("JointTrajectory", "approach"), ("GripperCommand", ""), ("JointTrajectory", "lift")]
    joints = [e for t, e in box_run if t == topics.MOBILE_JOINTS]
    stamps = np.diff([j.header.stamp_ns for j in joints[1:]])  # after the state at the trial's start
    assert len(joints) > 100 and np.all(stamps == 20_000_000)  # 50 Hz on the simulated clock
    (done,) = [e for t, e in box_run if t == topics.MOBILE_RESULT]
    assert done.success and results[0].header.stamp_ns == done.header.stamp_ns >= joints[-1].header.stamp_ns
    second = _run_session("J", 3)
    assert [msgspec.json.encode(e) for _, e in box_run] == [msgspec.json.encode(e) for _, e in second]


def test_in_free_space_the_arm_reports_the_motion_of_its_path(box_run) -> None:
    """Before it touches anything the arm follows its trajectory without stepping the dynamics: its velocities
    are the rate of change of its positions and its torques carry it against gravity."""
    trajectories = {e.purpose: e for t, e in box_run if t == topics.MOBILE_TRAJECTORY}
    joints = [e for t, e in box_run if t == topics.MOBILE_JOINTS]
    first = next(i for i, e in enumerate(joints) if e.velocity[3:9] != [0.0] * 6 and e.velocity[:3] == [0.0] * 3)
    steps = len(trajectories["pregrasp"].points)
    moving = joints[first + 1:first + steps - 2]
    arm = slice(3, 9)  # after the base's x, y, yaw
    position = np.array([e.position[arm] for e in moving])
    velocity = np.array([e.velocity[arm] for e in moving])
    assert len(moving) > 10 and np.abs(velocity).max() > 0.1
    differences = (position[2:] - position[:-2]) / 0.04
    hover = len(moving) // 2  # the path turns at the point above the pre-grasp, half way (min-jerk is symmetric)
    legs = np.r_[0:hover - 2, hover + 1:len(differences)]
    np.testing.assert_allclose(velocity[1:-1][legs], differences[legs], atol=0.01)
    assert min(abs(e.effort[4]) for e in moving) > 1.0  # the shoulder pitch holds the arm up


def _driver_with_world() -> tuple[MobileDriver, list[tuple[str, object]]]:
    driver = MobileDriver()
    truth = ObjectTruth(header=Header(0, 0, "world"), trial=0, object_id="J", name="wrapping container",
                        pose=Pose(Vector3(0.55, 0.0, 0.22)), size=Vector3(0.3, 0.05, 0.05))
    out = list(driver.on_event(topics.TRIAL, _trial_start(0, "J"))) + list(driver.on_event(topics.TRUTH_OBJECT, truth))
    return driver, out


NAN = float("nan")
ARM = list(SPEC.joint_names[:6])


@pytest.mark.parametrize(("topic", "command", "fault"), [
    (topics.MOBILE_TRAJECTORY, JointTrajectory(header=Header(0, 10**9), robot=ROBOT, trial=0, joint_names=ARM,
                                               points=[JointTrajectoryPoint([NAN] * 6, [0.0] * 6, [0.0] * 6, 10**9)]),
     "not finite"),
    (topics.MOBILE_TRAJECTORY, JointTrajectory(header=Header(0, 10**9), robot=ROBOT, trial=0, joint_names=ARM,
                                               points=[JointTrajectoryPoint([0.0, 3.0, 0.0, 0.0, 0.0, 0.0], [0.0] * 6,
                                                                            [0.0] * 6, 10**9)]),
     "beyond its limits"),
    (topics.MOBILE_TRAJECTORY, JointTrajectory(header=Header(0, 10**9), robot=ROBOT, trial=0, joint_names=ARM[:5],
                                               points=[]), "are not the arm's"),
    (topics.MOBILE_BASE_GOAL, BaseGoal(header=Header(0, 10**9), robot=ROBOT, trial=0,
                                       pose=Pose(Vector3(40.0, 0.0, 0.2))), "beyond 10 m"),
    (topics.MOBILE_GRIPPER_COMMAND, GripperCommand(header=Header(0, 10**9), robot=ROBOT, trial=0, position=0.5,
                                                   max_effort=20.0), "outside"),
])
def test_a_command_the_robot_cannot_execute_is_refused_and_the_next_trial_goes_on(topic, command, fault) -> None:
    driver, _ = _driver_with_world()
    out = list(driver.on_event(topic, command))
    (refused,) = [e for t, e in out if t == topics.MOBILE_FAULT]
    (result,) = [e for t, e in out if t == topics.MOBILE_RESULT]
    assert fault in refused.reason and result.stage == "fault" and not result.success
    assert not list(driver.on_event(topic, command))  # the trial's task is over: later commands are dropped
    nxt = list(driver.on_event(topics.TRIAL, _trial_start(1, "J", 5 * 10**9)))
    assert [e.header.stamp_ns for t, e in nxt if t == topics.MOBILE_JOINTS] == [5 * 10**9]


def test_the_gripper_touching_the_controllers_base_stops_the_robot_with_a_fault() -> None:
    """L, the game controller, lies flat and low on its wooden base: the developer's left drag brings the finger
    on the base's side down to the base's height, and where it touches it the robot stops as the paper's did
    (Shintani et al. 2021, Sec. 4.2); where it passes over, it runs into the controller's grip (docs/fidelity.md,
    "Why L fails"). Over seeds 1-5 the stop fires at two, nothing but the base is ever touched."""
    stops = []
    for seed in range(1, 6):
        out = _run_session("L", seed, ClosedLoop(ConsumerGraph([LaserDrag(), LaserGraspPose(), MobilePlanner()]),
                                                 [MobileDriver(seed)]))
        (result,) = _results(out)
        faults = [e for t, e in out if t == topics.MOBILE_FAULT]
        if faults:
            (fault,) = faults
            assert fault.reason == result.reason == "emergency stop: the gripper touched the object's base"
            assert fault.command == "eventlog.JointTrajectory" and result.stage == "approach"
            stops.append(seed)
        else:
            assert result.success or failure_kind(result.reason) == "the gripper closed on nothing", result.reason
    assert stops == [2, 3]


def test_the_base_ends_off_its_goal_by_the_localisation_error_and_reports_the_goal() -> None:
    """The base believes it reached its goal and reports it; where it really stands is off by the seeded error
    (σ 5 mm per axis, 0.5 degree), which only the simulator knows."""
    driver = MobileDriver(seed=3)
    errors = []
    for trial in range(16):
        truth = ObjectTruth(header=Header(0, 0, "world"), trial=trial, object_id="J", name="wrapping container",
                            pose=Pose(Vector3(0.55, 0.0, 0.22)), size=Vector3(0.3, 0.05, 0.05))
        driver.on_event(topics.TRIAL, _trial_start(trial, "J", trial * 10**9))
        driver.on_event(topics.TRUTH_OBJECT, truth)
        goal = BaseGoal(header=Header(0, trial * 10**9), robot=ROBOT, trial=trial,
                        pose=Pose(Vector3(-0.1, 0.05, 0.2)))
        reported = [e.position[:3] for t, e in driver.on_event(topics.MOBILE_BASE_GOAL, goal)
                    if t == topics.MOBILE_JOINTS]
        along = np.subtract(reported, MOBILE_START)[:, :2] / np.subtract((-0.1, 0.05), MOBILE_START[:2])
        np.testing.assert_allclose(along[:, 0], along[:, 1], atol=1e-12)  # on the straight line to the goal
        assert driver.world is not None and driver.world.believed == pytest.approx((-0.1, 0.05, 0.0), abs=1e-12)
        errors.append(np.subtract(driver.world.base, (-0.1, 0.05, 0.0)))
    spread = np.std(errors, axis=0)
    assert 0.0025 < spread[0] < 0.01 and 0.0025 < spread[1] < 0.01
    assert math.radians(0.25) < spread[2] < math.radians(1.0)
    driver.finish()


def test_the_arm_stands_off_its_readings_by_the_sessions_joint_zero_errors() -> None:
    """Each joint's true zero lies off its encoder's by an error drawn once a session (seeded): the arm goes to
    the command plus the error, its JointState reads the command, so the planner never learns it."""
    params = MobileRobotParams(joint_zero_sigma_deg=1.0)
    driver = MobileDriver(seed=5, params=params)
    assert np.allclose(driver.zero_error, MobileDriver(seed=5, params=params).zero_error)
    assert not np.allclose(driver.zero_error, MobileDriver(seed=6, params=params).zero_error)
    assert 1.0 < math.degrees(np.abs(driver.zero_error).max()) < 4.0
    goal = list(np.add(SPEC.home, (0.2, -0.2, -0.2, 0.1, 0.2, -0.1)))
    for trial in range(2):  # the same error every trial of the session
        truth = ObjectTruth(header=Header(0, 0, "world"), trial=trial, object_id="J", name="wrapping container",
                            pose=Pose(Vector3(0.55, 0.0, 0.22)), size=Vector3(0.3, 0.05, 0.05))
        driver.on_event(topics.TRIAL, _trial_start(trial, "J", trial * 10**10))
        driver.on_event(topics.TRUTH_OBJECT, truth)
        move = JointTrajectory(header=Header(0, trial * 10**10), robot=ROBOT, trial=trial, joint_names=ARM,
                               points=[JointTrajectoryPoint(goal, [0.0] * 6, [0.0] * 6, 10**9)])
        states = [e for t, e in driver.on_event(topics.MOBILE_TRAJECTORY, move) if t == topics.MOBILE_JOINTS]
        assert driver.world is not None
        np.testing.assert_allclose(driver.world.target, goal, atol=1e-9)  # where its encoders read it stands
        np.testing.assert_allclose(driver.world.arm.arm_q(), np.add(goal, driver.zero_error), atol=1e-9)
        np.testing.assert_allclose(states[-1].position[3:9], goal, atol=0.003)  # the last 50 Hz sample, 20 ms early
    driver.finish()


def test_the_default_joint_zero_error_is_the_calibrated_arms_fraction_of_a_millimetre(arm: MobileManipulator) -> None:
    """MobileRobotParams.joint_zero_sigma_deg: over grasp poses in front of the robot at the table's height the
    tool moves 13.5 mm per degree of σ on every joint, so the default 0.015 degree is a mean tool error of about
    0.2 mm (a calibrated arm, Franzese et al. 2025) and 0.74 degree the uncalibrated one's 10 mm."""
    rng = np.random.default_rng(11)
    errors = []
    for x, y, z in rng.uniform((0.35, -0.2, 0.04), (0.6, 0.2, 0.12), (8, 3)):  # 4-12 cm over Sigma_R: the table
        target = robot_frame((0.3, -0.2, 0.4)) @ homogeneous(DOWN, np.array([x, y, z]))
        q = arm.ik(target, SPEC.home).q
        p0 = arm.fk(q)[:3, 3]
        for offset in rng.normal(0.0, math.radians(1.0), (40, 6)):
            errors.append(np.linalg.norm(arm.fk(q + offset)[:3, 3] - p0))
    per_degree = 1000.0 * float(np.mean(errors))
    assert 10.0 < per_degree < 17.0, per_degree
    assert 0.1 < per_degree * MobileRobotParams().joint_zero_sigma_deg < 0.4


def test_a_gears_twist_follows_the_catalogs_two_lines_and_the_arms_sizes_carry_its_weight(
        arm: MobileManipulator) -> None:
    """gears: the twist at T1 is the catalog's phi1 (T1/K1, printed beside it: 5.5e-4 rad for size 25, 4.9e-4 for
    17), grows at K2 past it, keeps the torque's sign; CSF_SIZES are the smallest sizes whose T2 covers each joint's
    largest gravity torque over its range."""
    assert twist([14.0, 3.9], (25, 17)) == pytest.approx([5.6e-4, 4.8e-4], abs=1e-5)
    t1, k1, t2, k2 = CSF_RATIO_50[25]
    assert twist([-t2], (25,))[0] == pytest.approx(-(t1 / k1 + (t2 - t1) / k2))
    lower, upper = np.array([lo for lo, _ in SPEC.limits]), np.array([hi for _, hi in SPEC.limits])
    poses = np.random.default_rng(2).uniform(lower, upper, (3000, len(lower)))
    n = len(SPEC.arm_joints)
    gravity = np.abs([arm.inverse_dynamics([*q, 0.03, 0.03], [0.0] * (n + 2), [0.0] * (n + 2))[:n] for q in poses])
    assert tuple(smallest_size(t) for t in gravity.max(axis=0)) == CSF_SIZES
    with pytest.raises(ValueError, match="no CSF gear"):
        smallest_size(200.0)


def test_with_its_gears_the_arm_sags_below_its_readings_which_still_read_the_command() -> None:
    """MobileRobotParams.gear_sizes: the links lag their motors under the arm's weight, the tool 0.3-1 mm lower at
    a pose over the table, and the JointState (encoders on the motors) reads the commanded angles."""
    params = MobileRobotParams(joint_zero_sigma_deg=0.0, gear_sizes=CSF_SIZES)
    driver = MobileDriver(seed=5, params=params)
    goal = list(np.add(SPEC.home, (0.2, -0.2, -0.2, 0.1, 0.2, -0.1)))
    truth = ObjectTruth(header=Header(0, 0, "world"), trial=0, object_id="J", name="wrapping container",
                        pose=Pose(Vector3(0.55, 0.0, 0.22)), size=Vector3(0.3, 0.05, 0.05))
    driver.on_event(topics.TRIAL, _trial_start(0, "J"))
    driver.on_event(topics.TRUTH_OBJECT, truth)
    move = JointTrajectory(header=Header(0, 0), robot=ROBOT, trial=0, joint_names=ARM,
                           points=[JointTrajectoryPoint(goal, [0.0] * 6, [0.0] * 6, 10**9)])
    states = [e for t, e in driver.on_event(topics.MOBILE_TRAJECTORY, move) if t == topics.MOBILE_JOINTS]
    world = driver.world
    assert world is not None
    sag = world.arm.fk(world.arm.arm_q())[:3, 3] - world.arm.fk(np.array(goal))[:3, 3]
    assert -1e-3 < sag[2] < -3e-4 and np.linalg.norm(sag) < 1.5e-3, sag
    np.testing.assert_allclose(states[-1].position[3:9], goal, atol=0.003)
    driver.finish()


def test_the_food_bag_is_grasped_from_above_because_it_gives_under_the_fingers(monkeypatch) -> None:
    """K tapers to its top seal: rigid, the closing fingers squeeze the wedge out of their grip; as the compliant
    pouch (a foam-like modulus, objects.FILLED_BAG) it flattens between them and rises with them."""
    def grasped() -> int:
        return sum(r.success for seed in range(1, 7) for r in _results(_run_session("K", seed)))

    compliant = grasped()
    monkeypatch.setitem(OBJECTS, "K", dataclasses.replace(OBJECTS["K"], softness=None))
    rigid = grasped()
    assert compliant >= 3 and rigid < compliant, (compliant, rigid)


def test_the_developer_tries_each_strategy_on_the_robot_and_grasps_when_one_lifts_the_object() -> None:
    """Trial and error (Sec. 4.2.2): on I and G the developer left-drags, then right-drags along the same path; each
    attempt is run by the robot and reported; over five seeds I is grasped at every seed though its right-drag
    attempt slips at some, and the evaluation counts one trial of two attempts per seed."""
    grasped, failed = 0, []
    for object_id in "IG":
        for seed in range(1, 6):
            graph = ConsumerGraph([LaserDrag(), LaserGraspPose(), MobilePlanner(), LaserEvaluationConsumer()])
            out = _run_session(object_id, seed, ClosedLoop(graph, [MobileDriver()]))
            results = _results(out)
            assert [r.mode for r in results] == ["left", "right"] and [r.trial for r in results] == [0, 1]
            (evaluation,) = [e for t, e in out if t == topics.LASER_EVALUATION]
            (success,) = evaluation.objects
            assert (success.trials, success.attempts) == (1, 2)
            assert success.successes == any(r.success for r in results)
            if object_id == "I":
                grasped += success.successes
                failed += [(r.mode, failure_kind(r.reason)) for r in results if not r.success]
    assert grasped == 5 and failed and set(failed) == {("right", "slipped")}
