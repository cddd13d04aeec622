"""``eventlog view`` robots: the mobile manipulator rebuilt in pybullet from its joint states."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import ChunkStore, RrdReader

from consumers.robots.manipulator import ARM_FORWARD, PLATFORM_HALF, SPEC
from consumers.robots.mobile import ROBOT_FRAME
from eventlog.files.writer import LogWriter
from eventlog.view import convert
from producers.robots.mobile import NAMES
from schemas import (
    BaseGoal,
    GripperCommand,
    GripperState,
    JointState,
    JointTrajectory,
    Pose,
    RobotCommand,
    RobotFault,
    TaskResult,
    Vector3,
    topics,
)
from schemas.robot import JointTrajectoryPoint
from tests.view_logs import header

ROBOT = "mobile_manipulator"
BASES = [(0.0, 0.0, 0.0), (0.5, -0.2, math.pi / 2), (1.0, 0.3, -0.4)]
ROOT = f"/world/robots/{ROBOT}"
COMMAND = "eventlog/robot/mobile/command"
"""Cartesian set-points (RobotCommand), which the view draws as targets."""


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> ChunkStore:
    folder = tmp_path_factory.mktemp("robot")
    with LogWriter(folder / "robot.mcap") as w:
        for i, base in enumerate(BASES):
            stamp = (i + 1) * 10**8
            q = [*base, *SPEC.home, 0.02, 0.02]
            w.write(topics.MOBILE_JOINTS, JointState(header=header(i, stamp, "world"), robot=ROBOT, names=list(NAMES),
                                                     position=q, velocity=[0.0] * len(q), effort=[0.0] * len(q)))
            w.write(COMMAND, RobotCommand(header=header(i, stamp, ROBOT_FRAME), robot=ROBOT,
                                                        kind="move_to", trial=0, target=Pose(Vector3(0.4, 0.0, 0.1))))
        w.write(COMMAND, RobotCommand(header=header(9, 4 * 10**8), robot=ROBOT, kind="close_gripper",
                                                    trial=0, value=5.0))
    convert([folder / "robot.mcap"], folder / "robot.rrd")
    return RrdReader(folder / "robot.rrd").stream().collect()


def translations(store: ChunkStore, entity: str) -> np.ndarray:
    table = store.reader(index="sim_time", contents=entity).to_arrow_table()
    column = table.column(f"{entity}:Transform3D:translation")
    return np.array([row[0] for row in column.to_pylist()])


def test_every_link_has_a_shape_and_a_frame_per_joint_state(store: ChunkStore) -> None:
    for link in ("base", *SPEC.joint_names):
        assert len(translations(store, f"{ROOT}/links/{link}")) == len(BASES)
    shapes = store.reader(index=None, contents=f"{ROOT}/links/**").to_arrow_table()
    assert sum(1 for c in shapes.column_names if c.endswith(("Boxes3D:half_sizes", "Cylinders3D:lengths"))) == \
        1 + len(SPEC.joint_names)


def test_the_platform_follows_the_base_joints(store: ChunkStore) -> None:
    centres = translations(store, f"{ROOT}/links/base")
    expected = [[x - ARM_FORWARD * math.cos(yaw), y - ARM_FORWARD * math.sin(yaw), PLATFORM_HALF[2]]
                for x, y, yaw in BASES]
    assert centres == pytest.approx(np.array(expected), abs=1e-6)


def test_targets_in_the_robot_frame_hang_under_it(store: ChunkStore) -> None:
    frame = translations(store, f"{ROOT}/{ROBOT_FRAME}")
    assert frame[:, :2] == pytest.approx(np.array([b[:2] for b in BASES]), abs=1e-6)
    target = translations(store, f"{ROOT}/{ROBOT_FRAME}/target_{ROBOT}")
    assert target == pytest.approx(np.array([[0.4, 0.0, 0.1]] * len(BASES)))
    gripper = store.reader(index="sim_time", contents=f"/plots/{ROBOT}_gripper_0-1/closed").to_arrow_table()
    assert gripper.column(f"/plots/{ROBOT}_gripper_0-1/closed:Scalars:scalars").to_pylist() == [[1.0]]


def test_the_teach_arm_is_drawn_link_by_link_from_its_joint_states(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parent.parent / "recordings"
    # the recording holds what the arm reported (its driver runs beside the producers)
    stats = convert([root / "teach-1b.mcap"], tmp_path / "arm.rrd", topics=["eventlog/robot/teach_arm/*"])
    links = {k for k in stats.rows if k.startswith("world/robots/teach_arm/links/")}
    assert {f"world/robots/teach_arm/links/panda_joint{i}" for i in range(1, 8)} <= links
    joints = stats.rows["plots/teach_arm_joints/panda_joint1"]
    assert joints == stats.rows["world/robots/teach_arm/links/panda_joint1"] > 0


def test_the_robots_bus_events_are_drawn(tmp_path: Path) -> None:
    """A planned trajectory becomes the hand's path (each point a different place), a base goal a frame, the
    gripper's command, opening and load series, and faults and results lines in the robot's log."""
    arm = list(NAMES[3:3 + len(SPEC.home)])
    reach = [[*SPEC.home[:-1], SPEC.home[-1] + 0.3 * k] for k in range(3)]
    reach = [[q[0] + 0.4 * k, *q[1:]] for k, q in enumerate(reach)]
    points = [JointTrajectoryPoint(positions=q, velocities=[0.0] * len(q), accelerations=[0.0] * len(q),
                                   time_from_start_ns=k * 10**8) for k, q in enumerate(reach)]
    with LogWriter(tmp_path / "bus.mcap") as w:
        w.write(topics.MOBILE_BASE_GOAL, BaseGoal(header=header(0, 10**8, "world"), robot=ROBOT, trial=0,
                                                  pose=Pose(Vector3(0.5, 0.1, 0.0))))
        w.write(topics.MOBILE_TRAJECTORY, JointTrajectory(header=header(0, 2 * 10**8), robot=ROBOT, trial=0,
                                                          joint_names=arm, points=points, purpose="approach"))
        w.write(topics.MOBILE_GRIPPER_COMMAND, GripperCommand(header=header(0, 3 * 10**8), robot=ROBOT, trial=0,
                                                              close=True, stop_load_n=5.0))
        w.write(topics.MOBILE_GRIPPER, GripperState(header=header(0, 4 * 10**8), robot=ROBOT, width_m=0.03,
                                                    load_n=4.5, contacts=["A"]))
        w.write(topics.MOBILE_FAULT, RobotFault(header=header(0, 5 * 10**8), robot=ROBOT, trial=0,
                                                command="eventlog.JointTrajectory", reason="beyond the joint limits"))
        w.write(topics.MOBILE_RESULT, TaskResult(header=header(0, 6 * 10**8), robot=ROBOT, trial=0, success=True,
                                                 stage="done", duration_s=2.0))
    stats = convert([tmp_path / "bus.mcap"], tmp_path / "bus.rrd")
    assert sum(stats.as_text.values()) == 0, stats.as_text
    store = RrdReader(tmp_path / "bus.rrd").stream().collect()
    plan = store.reader(index="sim_time", contents=f"{ROOT}/plan").to_arrow_table()
    (path,) = plan.column(f"{ROOT}/plan:LineStrips3D:strips").to_pylist()[0]
    assert len(path) == 3 and len({tuple(np.round(p, 4)) for p in path}) == 3
    assert f"{ROOT}/base_goal" in set(store.schema().entity_paths())
    for series in ("m/commanded", "m/width", "N/load"):
        unit, name = series.split("/")
        assert stats.rows[f"plots/{ROBOT}_gripper_{unit}/{name}"] == 1
    log = store.reader(index="sim_time", contents=f"/log/robots/{ROBOT}").to_arrow_table()
    lines = log.column(f"/log/robots/{ROBOT}:TextLog:text").to_pylist()
    assert [line[0].split(":")[1].split()[0] for line in lines] == ["base", "approach", "gripper",
                                                                    "eventlog.JointTrajectory", "task"]
