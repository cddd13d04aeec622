"""Teach consumers never raise on malformed events, and the same input gives the same bytes."""

from __future__ import annotations

import msgspec
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from consumers.teach import BaselineGrasp, LapelScorer, Teleoperation
from schemas import (
    CameraCalibration,
    CollarBox,
    FrameTransform,
    GraspPoint,
    Header,
    LeapFrame,
    LeapGesture,
    Quaternion,
    RawImage,
    TrialStart,
    Vector3,
    topics,
)
from schemas.teach import BASELINE_GRASP
from tests.test_teach_chain import chain, run, session

H = Header(seq=0, stamp_ns=1, frame_id="kinect")
floats = st.floats(allow_nan=True, allow_infinity=True, width=32)


def test_the_same_session_gives_the_same_result_bytes(model: bytes) -> None:
    events = session(2, seed=31)
    first, second = run(chain(model), events), run(chain(model), events)
    assert [(t, msgspec.json.encode(e)) for t, e in first] == [(t, msgspec.json.encode(e)) for t, e in second]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(width=st.integers(-2, 70), height=st.integers(-2, 50), step=st.integers(-4, 160),
       encoding=st.sampled_from(["16UC1", "32FC1", "mono8", ""]), data=st.binary(max_size=4000),
       box=st.tuples(st.integers(-100, 100), st.integers(-100, 100), st.integers(-100, 100), st.integers(-100, 100)),
       k=st.lists(floats, min_size=0, max_size=10))
def test_malformed_depth_boxes_and_calibrations_never_raise(model: bytes, width: int, height: int, step: int,
                                                            encoding: str, data: bytes,
                                                            box: tuple[int, int, int, int], k: list[float]) -> None:
    scorer = LapelScorer(files={"model": model})
    events = [
        (topics.TRIAL, TrialStart(header=H, trial=0, scenario="teach")),
        (topics.KINECT_CALIBRATION, CameraCalibration(header=H, width=width, height=height, K=k, P=[])),
        (topics.KINECT_DEPTH, RawImage(header=H, width=width, height=height, encoding=encoding, step=step, data=data)),
        (topics.COLLAR_BOX, CollarBox(header=H, u0=box[0], v0=box[1], u1=box[2], v1=box[3], confidence=0.5)),
        (topics.TRIAL, TrialStart(header=H, trial=1, scenario="teach")),
    ]
    for topic, event in events:
        list(scorer.on_event(topic, event))
    list(scorer.finish())


@settings(max_examples=60, deadline=None)
@given(q=st.tuples(floats, floats, floats, floats), palm=st.tuples(floats, floats, floats),
       direction=st.tuples(floats, floats, floats))
def test_malformed_poses_and_hand_frames_never_raise(q: tuple[float, float, float, float],
                                                     palm: tuple[float, float, float],
                                                     direction: tuple[float, float, float]) -> None:
    teleop, baseline = Teleoperation(), BaselineGrasp()
    pose = FrameTransform(header=H, parent_frame_id="world", child_frame_id="leap", translation=Vector3(0, 0, 0),
                          rotation=Quaternion(*q))
    frame = LeapFrame(header=H, palm_position=Vector3(*palm), palm_normal=Vector3(0, -1, 0),
                      palm_direction=Vector3(*direction), fingertips=[], grab_strength=0.0, pinch_strength=0.0)
    tap = LeapGesture(header=H, kind="key_tap", finger=1, position=Vector3(0, 0, 0))
    proposal = GraspPoint(header=H, trial=0, source="baseline", u=320.0, v=240.0, z=1.0, theta=0.0,
                          position=Vector3(0.0, 0.0, 0.0))
    for consumer in (teleop, baseline):
        outputs = []
        for topic, event in [(topics.TRIAL, TrialStart(header=H, trial=0, scenario="teach")),
                             (topics.KINECT_CALIBRATION,
                              CameraCalibration(header=H, width=640, height=480,
                                                K=[525, 0, 320, 0, 525, 240, 0, 0, 1], P=[])),
                             (topics.KINECT_POSE, msgspec.structs.replace(pose, child_frame_id="kinect")),
                             (BASELINE_GRASP, proposal), (topics.LEAP_POSE, pose), (topics.LEAP_HAND, frame),
                             (topics.LEAP_HAND, frame), (topics.LEAP_GESTURE, tap)]:
            if topic in consumer.inputs:
                outputs += list(consumer.on_event(topic, event))
        outputs += list(consumer.finish())
        for _, event in outputs:
            # every output survives the log's JSON encoding (no NaN or infinity in a float field)
            assert msgspec.json.decode(msgspec.json.encode(event), type=type(event)) == event
