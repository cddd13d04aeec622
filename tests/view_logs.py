"""Small synthetic logs of every schema ``eventlog view`` draws, written with LogWriter, for the view tests."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from eventlog.files.writer import LogWriter, session_metadata
from schemas import (
    CameraCalibration,
    CollarBox,
    DragPoints,
    FrameTransform,
    GraspPoint,
    Header,
    InvalidMessage,
    JointState,
    LaserButton,
    LaserGrasp,
    LaserSample,
    LeapFrame,
    LeapGesture,
    ObjectTruth,
    Pose,
    PoseInFrame,
    Quaternion,
    RawImage,
    RobotCommand,
    ShirtTruth,
    TrialStart,
    Vector3,
    topics,
)
from schemas.teach import GRASP_FEATURES, LAPEL_SCORES, USER_GRASP, GraspFeatures, LapelScores, ScoreMaximum

WIDTH, HEIGHT = 64, 48
FX = FY = 60.0
TRIALS = 2
DEPTH_FRAMES = 3
"""Depth frames per trial."""
LEAP_FRAMES = 20
"""Leap frames per trial."""
SAMPLES = 30
"""Laser samples per trial (every 10th is a lost return)."""
DOWN = Quaternion(1.0, 0.0, 0.0, 0.0)
"""The camera looking straight down (optical z along world -z)."""
SECOND = 1_000_000_000
MS = 1_000_000
UNKNOWN_TOPIC = "other/status"
POSE_TOPIC = "other/pose"
FOREIGN_TOPIC = "other/protobuf"


def header(seq: int, stamp_ns: int, frame_id: str = "") -> Header:
    return Header(seq=seq, stamp_ns=stamp_ns, frame_id=frame_id)


def depth_image(seq: int, stamp_ns: int) -> RawImage:
    """A 16UC1 ramp, 0 (missing) in the first column."""
    mm = np.tile(np.arange(1000, 1000 + WIDTH, dtype="<u2"), (HEIGHT, 1))
    mm[:, 0] = 0
    return RawImage(header=header(seq, stamp_ns, "kinect"), width=WIDTH, height=HEIGHT, encoding="16UC1",
                    step=2 * WIDTH, data=mm.tobytes())


def drag(trial: int, stamp_ns: int) -> tuple[DragPoints, LaserGrasp]:
    """Twelve spots on the plane x = 1 plus two off it; the grasp's region is the twelve, projected."""
    on = [Vector3(1.0, 0.1 * math.cos(a), 0.1 * math.sin(a)) for a in np.linspace(0, 5, 12)]
    off = [Vector3(1.2, 0.0, 0.0), Vector3(0.8, 0.05, 0.0)]
    points = on[:5] + off[:1] + on[5:] + off[1:]
    group = DragPoints(header=header(trial, stamp_ns, "laser"), trial=trial, object_id="A", mode="right",
                       points=points, samples=len(points) + 1, dropouts=1, start_ns=stamp_ns - SECOND, end_ns=stamp_ns)
    grasp = LaserGrasp(header=header(trial, stamp_ns, "laser"), trial=trial, object_id="A", mode="right", found=True,
                       pose=Pose(Vector3(1.0, 0.0, 0.0)), rotation=[0, 0, 1, 0, 1, 0, -1, 0, 0], start=on[0],
                       end=on[-1], plane_normal=Vector3(1.0, 0.0, 0.0), region=on, region_area_m2=0.02,
                       points=len(points), outliers=2)
    return group, grasp


def write_session(path: Path, *, cut: bool = False, first_trial_ns: int = SECOND) -> Path:
    """A two-trial log with every drawn schema, an unknown JSON channel and a protobuf channel."""
    w = LogWriter(path)
    w.metadata("session", session_metadata("teach", 7))
    w.write(topics.KINECT_POSE, FrameTransform(header=header(0, 0), parent_frame_id="world", child_frame_id="kinect",
                                               translation=Vector3(0.0, 0.0, 1.5), rotation=DOWN))
    w.write(topics.KINECT_CALIBRATION, CameraCalibration(
        header=header(0, 0, "kinect"), width=WIDTH, height=HEIGHT, K=[FX, 0, WIDTH / 2, 0, FY, HEIGHT / 2, 0, 0, 1],
        P=[FX, 0, WIDTH / 2, 0, 0, FY, HEIGHT / 2, 0, 0, 0, 1, 0]))
    w.write(topics.LEAP_POSE, FrameTransform(header=header(0, 0), parent_frame_id="world", child_frame_id="leap",
                                             translation=Vector3(0.5, 0.0, 0.8), rotation=Quaternion(0, 0, 0, 1)))
    w.write(topics.LASER_POSE, FrameTransform(header=header(0, 0), parent_frame_id="world", child_frame_id="laser",
                                              translation=Vector3(-1.0, 0.0, 1.0), rotation=Quaternion(0, 0, 0, 1)))
    w.write(POSE_TOPIC, PoseInFrame(header=header(0, 0, "kinect"), pose=Pose(Vector3(0.0, 0.0, 1.0))))
    unknown = w.channel(UNKNOWN_TOPIC, "acme.Status")
    foreign = w.channel(FOREIGN_TOPIC, "acme.Blob", schema_encoding="protobuf", schema_data=b"\x0a\x00",
                        message_encoding="protobuf")
    for trial in range(TRIALS):
        t0 = first_trial_ns + 10 * trial * SECOND
        w.write(topics.TRIAL, TrialStart(header=header(trial, t0), trial=trial, scenario="teach", buttons=2))
        w.write(topics.TRUTH_SHIRT, ShirtTruth(
            header=header(trial, t0), trial=trial, pose=Pose(Vector3(0.0, 0.0, 0.0)), scale=1.0, buttons=2,
            collar_u0=10, collar_v0=10, collar_u1=40, collar_v1=30, grasp_u=20.0, grasp_v=15.0, grasp_z=1.45,
            grasp_theta=0.3, grasp_position=Vector3(0.1, 0.05, 0.05)))
        w.write(topics.TRUTH_OBJECT, ObjectTruth(header=header(trial, t0), trial=trial, object_id="A", name="box",
                                                 pose=Pose(Vector3(0.0, 0.0, 0.22)), size=Vector3(0.1, 0.1, 0.2)))
        for i in range(DEPTH_FRAMES):
            stamp = t0 + i * 33 * MS
            w.write(topics.KINECT_DEPTH, depth_image(trial * DEPTH_FRAMES + i, stamp))
        w.write(topics.COLLAR_BOX, CollarBox(header=header(trial, t0 + 100 * MS, "kinect"), u0=12, v0=11, u1=42, v1=31,
                                             confidence=0.8))
        scores = np.linspace(0, 1, 30 * 20, dtype="<f4").reshape(20, 30)
        w.write(LAPEL_SCORES, LapelScores(header=header(trial, t0 + 200 * MS, "kinect"), trial=trial, u0=12, v0=11,
                                          width=30, height=20, step=120, data=scores.tobytes(),
                                          depth=np.ones((20, 30), "<f4").tobytes(), frames=3, model_sha256="0" * 64))
        maxima = [ScoreMaximum(u=20.0 + k, v=15.0, z=1.45, score=0.9 - 0.1 * k) for k in range(4)]
        w.write(GRASP_FEATURES, GraspFeatures(header=header(trial, t0 + 200 * MS), trial=trial, maxima=maxima,
                                              row=[0.0] * 16, found=4))
        for i in range(LEAP_FRAMES):
            stamp = t0 + 300 * MS + i * 10 * MS
            w.write(topics.LEAP_HAND, LeapFrame(
                header=header(trial * LEAP_FRAMES + i, stamp, "leap"), palm_position=Vector3(10.0 * i, 200.0, 5.0),
                palm_normal=Vector3(0, -1, 0), palm_direction=Vector3(0, 0, -1), fingertips=[Vector3(0, 0, 0)] * 5,
                grab_strength=0.1, pinch_strength=0.0))
            target = Pose(Vector3(0.01 * i, 0.0, 0.3))
            w.write("eventlog/robot/teach_arm/command", RobotCommand(
                header=header(trial * LEAP_FRAMES + i, stamp, "world"), robot="teach_arm", kind="move_to", trial=trial,
                target=target))
        tap = t0 + 600 * MS
        w.write(topics.LEAP_GESTURE, LeapGesture(header=header(trial, tap, "leap"), kind="key_tap", finger=1,
                                                 position=Vector3(190.0, 190.0, 5.0)))
        w.write(USER_GRASP, GraspPoint(header=header(trial, tap), trial=trial, source="user", u=21.0, v=16.0, z=1.45,
                                       theta=0.2, position=Vector3(0.1, 0.05, 0.05)))
        w.write("eventlog/teach/grasp/var", GraspPoint(header=header(trial, tap), trial=trial, source="var", u=0, v=0,
                                                       z=0, theta=0, position=Vector3(0, 0, 0), found=False,
                                                       reason="outside the collar box"))
        w.write(topics.MOBILE_JOINTS, JointState(header=header(trial, tap), robot="mobile", names=["j1", "j2"],
                                                 position=[0.1 * trial, -0.2], velocity=[0, 0], effort=[0, 0]))
        w.write(topics.LASER_BUTTON, LaserButton(header=header(2 * trial, t0 + 700 * MS), pressed=True, mode="right"))
        for i in range(SAMPLES):
            w.write(topics.LASER_SAMPLE, LaserSample(header=header(trial * SAMPLES + i, t0 + 700 * MS + i * MS),
                                                     pan_rad=0.01 * i, tilt_rad=0.0,
                                                     range_m=0.0 if i % 10 == 0 else 1.0))
        w.write(topics.LASER_BUTTON, LaserButton(header=header(2 * trial + 1, t0 + 800 * MS), pressed=False,
                                                 mode="right"))
        group, grasp = drag(trial, t0 + 800 * MS)
        w.write(topics.LASER_DRAG, group)
        w.write(topics.LASER_GRASP, grasp)
        w.write(topics.INVALID, InvalidMessage(header=header(trial, t0 + 900 * MS), topic="eventlog/leap/hand",
                                               schema="eventlog.LeapFrame", error="bad json", payload=b"{"))
        w.write_bytes(unknown, b'{"ok": true, "trial": %d}' % trial, t0 + 900 * MS, t0 + 900 * MS, trial)
        w.write_bytes(foreign, b"\x08\x01\x10\x02", t0 + 900 * MS, t0 + 900 * MS, trial)
        if cut and trial == 0:
            w.flush()
            size = path.stat().st_size
    w.close()
    if cut:
        with open(path, "r+b") as f:
            f.truncate(size + 100)
    return path
