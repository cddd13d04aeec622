"""The teach session: per trial a new shirt, Kinect depth, collar box, truth, then the user's Leap correction.

Per trial, in stamp order: ``TrialStart``; Kinect calibration and pose and the Leap pose (repeated
every trial so each trial stands alone); ``frames_per_trial`` depth frames at 30 Hz (one render,
fresh noise each); the collar box; ``ShirtTruth``. Then ``propose`` gets the trial's events so far
(without ground truth, which no predicting consumer may read) and returns the robot's proposed
grasp; the robot moves there; the user's hand frames follow at ~110 Hz until the key tap that
closes the gripper. With ``full_rate`` the Kinect keeps publishing at 30 Hz for the whole trial, as a
real session records it: through the collar detection (those frames come before the box), the arm's
move and the user's correction, up to the trial's last hand frame.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Iterator, Sequence

import numpy as np
import pybullet as pb

from schemas import Event, GraspPoint, ShirtTruth, TrialStart, topics
from schemas.conventions.clock import Stamper, ns
from schemas.conventions.rng import seeded_rng
from schemas.conventions.rotations import yaw_matrix
from schemas.conventions.transforms import pose, vector3
from schemas.layout import TEACH_TABLE_SIZE as TABLE_SIZE

from . import kinect, leap
from .collar_detector import collar_box, detect_collar, true_collar_box
from .scenes.objects import TABLE_HEIGHT, build_table
from .scenes.shirt import ShirtParams, ShirtSurface, build_shirt, good_grasp, sample_shirt, shirt_surface
from .sync import RobotSync
from .teach_user import Correction, UserTraits, plan_correction, sample_user

Output = tuple[str, Event]
Proposer = Callable[[Sequence[Output]], GraspPoint]

DEPTH_START = 0.1
"""First depth frame after the trial start, s."""
DETECTOR_LATENCY = 0.2
"""Collar detection after the last depth frame, s."""
ROBOT_MOVE = 2.0
"""Time for the arm to reach the proposed grasp before the user takes over, s."""
TRIAL_GAP = 1.5
"""Between the end of a trial (its last hand frame, or the arm's report when later) and the next TrialStart (the
shirt is laid out again), s."""

_SCENE, _NOISE, _DETECTOR, _USER = range(4)
_USER_KEY = 1_000_000


def teach_session(
    seed: int, trials: int, buttons: int, propose: Proposer, frames_per_trial: int = 3,
    robot: RobotSync | None = None, full_rate: bool = False,
) -> Iterator[Output]:
    """The events of a teach session with ``trials`` trials of a shirt with ``buttons`` (1 or 2) closed. With a
    ``robot`` each trial waits for the arm's state after its start, and the next starts only after the arm
    reports the trial done."""
    if trials < 1 or buttons not in (1, 2) or frames_per_trial < 1:
        raise ValueError(f"a teach session needs trials >= 1, buttons 1 or 2 and frames_per_trial >= 1, "
                         f"not {trials}, {buttons}, {frames_per_trial}")
    client = pb.connect(pb.DIRECT)
    try:
        stamper = Stamper()
        user = sample_user(seeded_rng(seed, _USER_KEY))
        start = 0.0
        for trial in range(trials):
            start = yield from _trial(client, stamper, seed, trial, buttons, frames_per_trial, user, propose, start,
                                      robot, full_rate)
            if robot is not None:
                start = max(start, robot.done(trial) / 1e9)
            start += TRIAL_GAP
    finally:
        pb.disconnect(client)


def _trial(
    client: int, stamper: Stamper, seed: int, trial: int, buttons: int, frames: int, user: UserTraits,
    propose: Proposer, start: float, robot: RobotSync | None, full_rate: bool,
) -> Generator[Output, None, float]:
    """One trial's events; returns the time its last event was stamped."""
    params = sample_shirt(seeded_rng(seed, trial, _SCENE), buttons)
    surface = shirt_surface(params)
    pb.resetSimulation(physicsClientId=client)
    build_table(client, (0.0, 0.0), TABLE_SIZE)
    build_shirt(client, params, surface)
    scene = kinect.analyse(kinect.render_depth(client))

    depth = _Depth(stamper, scene, seeded_rng(seed, trial, _NOISE, 0), start)
    sensing = list(_sensing(stamper, trial, buttons, frames, params, surface, depth, seed, start, full_rate))
    yield sensing[0]
    if robot is not None:
        robot.ready(sensing[0][1].header.stamp_ns)
    yield from sensing[1:]
    proposal = propose([(t, e) for t, e in sensing if not topics.is_truth(t)])
    if not isinstance(proposal, GraspPoint):
        raise ValueError(f"propose returned {type(proposal).__name__} for trial {trial}, not a GraspPoint")
    p = proposal.position
    if not np.all(np.isfinite([p.x, p.y, p.z, proposal.theta])):
        raise ValueError(f"the proposal for trial {trial} is not a finite grasp: position {p}, theta {proposal.theta}")
    take_over = sensing[-1][1].header.stamp_ns / 1e9 + ROBOT_MOVE
    correction = plan_correction(seeded_rng(seed, trial, _USER), user, take_over, np.array([p.x, p.y, p.z]),
                                 proposal.theta, params, surface)
    hand = _hand(stamper, correction, seeded_rng(seed, trial, _NOISE, 1))
    return (yield from (_with_depth(hand, depth) if full_rate else hand))


class _Depth:
    """A trial's Kinect depth frames at 30 Hz from ``DEPTH_START`` on (one render, fresh noise each), made in
    order on demand so the frames a session publishes draw the same noise and seqs whatever follows them."""

    def __init__(self, stamper: Stamper, scene: kinect.DepthScene, noise: np.random.Generator, start: float):
        self._stamper, self._scene, self._noise, self._start = stamper, scene, noise, start
        self.made = 0

    def next_stamp(self) -> int:
        return ns(self._start + DEPTH_START + self.made / kinect.RATE_HZ)

    def frame(self) -> Output:
        """The next frame."""
        header = self._stamper.header(topics.KINECT_DEPTH, self.next_stamp(), kinect.FRAME_ID)
        self.made += 1
        return topics.KINECT_DEPTH, kinect.depth_image(header, kinect.noisy_depth_mm(self._scene, self._noise))

    def until(self, stamp_ns: int) -> Iterator[Output]:
        """Every further frame stamped at or before ``stamp_ns``."""
        while self.next_stamp() <= stamp_ns:
            yield self.frame()


def _with_depth(hand: Generator[Output, None, float], depth: _Depth) -> Generator[Output, None, float]:
    """The hand's events with the Kinect's frames in stamp order between them (a frame first on a tie)."""
    while True:
        try:
            topic, event = next(hand)
        except StopIteration as end:
            return end.value
        yield from depth.until(event.header.stamp_ns)
        yield topic, event


def _sensing(
    stamper: Stamper, trial: int, buttons: int, frames: int, params: ShirtParams, surface: ShirtSurface,
    depth: _Depth, seed: int, start: float, full_rate: bool,
) -> Iterator[Output]:
    """TrialStart, calibration and poses, depth frames (with ``full_rate`` on through the detection), collar box and
    the shirt's truth."""
    t0 = ns(start)
    yield topics.TRIAL, TrialStart(header=stamper.header(topics.TRIAL, t0), trial=trial, scenario="teach",
                                   buttons=buttons)
    yield topics.KINECT_CALIBRATION, kinect.calibration(stamper.header(topics.KINECT_CALIBRATION, t0, kinect.FRAME_ID))
    yield topics.KINECT_POSE, kinect.camera_pose(stamper.header(topics.KINECT_POSE, t0, "world"))
    yield topics.LEAP_POSE, leap.leap_pose(stamper.header(topics.LEAP_POSE, t0, "world"))
    stamp = t0
    for _ in range(frames):
        stamp = depth.next_stamp()
        yield depth.frame()
    box_truth = true_collar_box(params, surface)
    box, confidence, _ = detect_collar(seeded_rng(seed, trial, _DETECTOR), box_truth)
    stamp += ns(DETECTOR_LATENCY)
    if full_rate:
        yield from depth.until(stamp)  # the frames up to the box's stamp come before it
    yield topics.COLLAR_BOX, collar_box(stamper.header(topics.COLLAR_BOX, stamp, kinect.FRAME_ID), box, confidence)
    yield topics.TRUTH_SHIRT, _truth(stamper, stamp, trial, params, surface, box_truth)


def _truth(stamper: Stamper, stamp: int, trial: int, params: ShirtParams, surface: ShirtSurface,
           box: tuple[int, int, int, int]) -> ShirtTruth:
    position, theta = good_grasp(params, surface)
    u, v, z = kinect.project(position)
    return ShirtTruth(
        header=stamper.header(topics.TRUTH_SHIRT, stamp, "world"), trial=trial,
        pose=pose((params.x, params.y, TABLE_HEIGHT), yaw_matrix(params.yaw)), scale=params.scale,
        buttons=params.buttons, collar_u0=box[0], collar_v0=box[1], collar_u1=box[2], collar_v1=box[3],
        grasp_u=float(u), grasp_v=float(v), grasp_z=float(z), grasp_theta=theta,
        grasp_position=vector3(position),
    )


def _hand(stamper: Stamper, correction: Correction,
          rng: np.random.Generator) -> Generator[Output, None, float]:
    """The Leap frames of the user's correction and the key tap; returns the last stamp, s."""
    motion = correction.motion
    palm, direction, normal, tips = leap.measure(motion, rng)
    grab = np.clip(rng.normal(0.05, 0.02, len(motion.times)), 0.0, 1.0)
    pinch = np.clip(rng.normal(0.1, 0.03, len(motion.times)), 0.0, 1.0)
    tapped = False
    for i, t in enumerate(motion.times):
        stamp = ns(float(t))
        if not tapped and t >= correction.tap_time:  # before the frame of its stamp, as a log is read
            tapped = True
            yield topics.LEAP_GESTURE, leap.key_tap(stamper.header(topics.LEAP_GESTURE, stamp, leap.FRAME_ID),
                                                    tips[i, leap.INDEX])
        frame = leap.leap_frame(stamper.header(topics.LEAP_HAND, stamp, leap.FRAME_ID), palm[i], direction[i],
                                normal[i], tips[i], float(grab[i]), float(pinch[i]))
        yield topics.LEAP_HAND, frame
    return float(motion.times[-1])
