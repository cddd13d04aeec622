"""The laser drag grouping and grasp pose consumers, fed events by hand."""

from __future__ import annotations

import numpy as np
import pytest

from consumers import ConsumerGraph
from consumers.laser import LaserDrag, LaserGraspPose
from schemas import FrameTransform, Header, LaserButton, LaserSample, Quaternion, TrialStart, Vector3, topics
from schemas.conventions.laser import pan_tilt_towards
from schemas.conventions.transforms import pose_matrix, transform_matrix
from schemas.laser import DragPoints, LaserGrasp


def _h(stamp: int, frame: str = "laser") -> Header:
    return Header(seq=0, stamp_ns=stamp, frame_id=frame)


def _drag_events(points: np.ndarray, mode: str, t0: int, dropouts: tuple[int, ...] = ()) -> list[tuple[str, object]]:
    pan, tilt = pan_tilt_towards(points)
    ranges = np.linalg.norm(points, axis=1)
    events = [(topics.LASER_BUTTON, LaserButton(header=_h(t0), pressed=True, mode=mode))]
    for i in range(len(points)):
        r = 0.0 if i in dropouts else float(ranges[i])
        events.append((topics.LASER_SAMPLE, LaserSample(header=_h(t0 + (i + 1) * 10_000_000), pan_rad=float(pan[i]),
                                                        tilt_rad=float(tilt[i]), range_m=r)))
    events.append((topics.LASER_BUTTON, LaserButton(header=_h(t0 + (len(points) + 1) * 10_000_000), pressed=False,
                                                    mode=mode)))
    return events


def _corner(n: int = 60) -> np.ndarray:
    """A horizontal L round the front corner of a box 1.5 m ahead of the laser, 0.4 m below it."""
    front = np.column_stack([np.full(n // 2, 1.5), np.linspace(-0.04, 0.03, n // 2), np.full(n // 2, -0.4)])
    side = np.column_stack([np.linspace(1.5, 1.56, n // 2), np.full(n // 2, 0.03), np.full(n // 2, -0.4)])
    return np.vstack([front, side])


def test_a_drag_becomes_one_point_group_without_its_dropouts() -> None:
    consumer = LaserDrag()
    out = list(consumer.on_event(topics.TRIAL, TrialStart(header=_h(0, ""), trial=3, scenario="laser",
                                                          object_id="G", drag_mode="left")))
    outside = LaserSample(header=_h(1), pan_rad=0.0, tilt_rad=0.0, range_m=1.0)
    out += consumer.on_event(topics.LASER_SAMPLE, outside)
    for topic, event in _drag_events(_corner(), "left", 100, dropouts=(5, 6, 40)):
        out += consumer.on_event(topic, event)
    assert len(out) == 1
    drag = out[0][1]
    assert isinstance(drag, DragPoints)
    assert (drag.trial, drag.object_id, drag.mode, drag.samples, drag.dropouts) == (3, "G", "left", 60, 3)
    assert len(drag.points) == 57 and drag.released
    kept = np.delete(_corner(), [5, 6, 40], axis=0)
    np.testing.assert_allclose([[p.x, p.y, p.z] for p in drag.points], kept, atol=1e-9)


def test_an_open_drag_is_closed_by_the_next_trial_and_by_the_end() -> None:
    consumer = LaserDrag()
    events = _drag_events(_corner(20), "right", 0)[:-1]
    out = [o for topic, event in events for o in consumer.on_event(topic, event)]
    out += consumer.on_event(topics.TRIAL, TrialStart(header=_h(10**9, ""), trial=1, scenario="laser"))
    assert len(out) == 1 and out[0][1].released is False
    for topic, event in events:
        consumer.on_event(topic, event)
    closed = list(consumer.finish())
    assert len(closed) == 1 and closed[0][1].trial == 1 and not closed[0][1].released


@pytest.mark.parametrize("mode", ["right", "left"])
def test_grasp_pose_in_the_laser_and_the_world_frames(mode: str) -> None:
    world_from_laser = FrameTransform(header=_h(0, "world"), parent_frame_id="world", child_frame_id="laser",
                                      translation=Vector3(-0.35, -0.45, 1.05),
                                      rotation=Quaternion(0.0, 0.0, 0.2588, 0.9659))
    graph = ConsumerGraph([LaserDrag(), LaserGraspPose()])
    out = graph.feed(topics.LASER_POSE, world_from_laser)
    for topic, event in _drag_events(_corner(), mode, 0):
        out += graph.feed(topic, event)
    grasps = [e for t, e in out if t == topics.LASER_GRASP]
    assert len(grasps) == 1
    grasp = grasps[0]
    assert isinstance(grasp, LaserGrasp) and grasp.found, grasp.reason
    laser_pose = pose_matrix(grasp.pose)
    np.testing.assert_allclose(laser_pose[:3, 3], [1.5 + 0.02, 0.03 - 0.07 / 3, -0.4], atol=2e-3)
    np.testing.assert_allclose(np.reshape(grasp.rotation, (3, 3)), laser_pose[:3, :3], atol=1e-9)
    expected_z = (laser_pose[:3, 3] / np.linalg.norm(laser_pose[:3, 3]) if mode == "right"
                  else np.array([0.06, 0.07, 0.0]) / np.hypot(0.06, 0.07))
    np.testing.assert_allclose(laser_pose[:3, 2], expected_z, atol=1e-6)
    np.testing.assert_allclose(pose_matrix(grasp.world_pose), transform_matrix(world_from_laser) @ laser_pose,
                               atol=1e-9)


def test_a_straight_drag_gives_a_reason_not_a_grasp() -> None:
    line = np.column_stack([np.full(40, 1.2), np.linspace(-0.05, 0.05, 40), np.full(40, -0.3)])
    graph = ConsumerGraph([LaserDrag(), LaserGraspPose()])
    out = [o for topic, event in _drag_events(line, "left", 0) for o in graph.feed(topic, event)]
    grasp = [e for t, e in out if t == topics.LASER_GRASP][0]
    assert not grasp.found and "collinear" in grasp.reason and grasp.world_pose is None
