"""Leap Motion teleoperation: the filtered, scaled hand moves the gripper from the robot's proposal;
a finger tap closes it, and that gripper pose is the user's grasp label X = (u, v, z, theta).

Per trial, each Leap frame's palm position (mm) and palm direction go through a causal first-order
Butterworth low-pass (paper Sec. 2.1; state carried frame to frame). The paper's "cut-off frequency
omega = 0.5" has no unit; its purpose, removing the hand's 8-12 Hz tremor without a delay the user
notices, fixes the reading used here: ``cutoff_hz`` 4 Hz at the Leap's nominal 110 Hz, above the
0-2 Hz of a deliberate reach and below the tremor band (a 10 Hz tremor keeps about 40% of its
amplitude, the delay is about 40 ms). Read as normalised to Nyquist (``cutoff`` = 0.5, 27.5 Hz at
110 Hz) the filter is nearly a two-sample average and keeps over 90% of the tremor; that reading
stays available as the ``cutoff`` parameter. With R the
Leap -> world rotation of the Leap pose (world displacement m = R l / 1000), the gripper target is
    position = proposal + 0.5 R (palm - palm at the trial's first frame) / 1000
    theta    = proposal theta + (yaw - yaw at the first frame),  yaw = atan2 of R direction in xy.
The key tap sends ``close_gripper`` and projects the gripper pose into the image as the label.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Annotated, Literal

import msgspec
import numpy as np

from schemas import Event, FrameTransform, GraspPoint, LeapFrame, LeapGesture, Pose, RobotCommand, TrialStart, topics
from schemas.conventions.rotations import wrap_turn, yaw_quaternion
from schemas.conventions.transforms import array, vector3
from schemas.teach import BASELINE_GRASP, TEACH_COMMAND, USER_GRASP

from ..base import Output
from .camera import InputError, Rigid
from .camera_state import CAMERA_TOPICS, CameraState
from .lowpass import CausalLowPass
from .skips import TeachConsumer

ROBOT = "teach_arm"


class TeleopParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Parameters of ``teach.teleop``: the Butterworth low-pass on the hand and the hand-to-gripper scale."""

    order: Annotated[int, msgspec.Meta(ge=1, le=8)] = 1
    """Butterworth order, 1 to 8 (paper Sec. 2.1: first order)."""
    cutoff_hz: Annotated[float, msgspec.Meta(gt=0.0, le=1000.0)] = 4.0
    """Butterworth cut-off, Hz, below the Nyquist frequency of ``rate_hz``: 4 Hz passes a reach and
    removes most of the 8-12 Hz tremor (the paper's purpose for its filter, Sec. 2.1)."""
    rate_hz: Annotated[float, msgspec.Meta(gt=0.0, le=10000.0)] = 110.0
    """The hand frames' nominal rate the filter is designed for, Hz (the Leap's ~100-120 Hz)."""
    cutoff: Annotated[float, msgspec.Meta(gt=0.0, lt=1.0)] | None = None
    """The alternative reading: the cut-off normalised to Nyquist, between 0 and 1 (the paper's omega =
    0.5 taken literally); when set it replaces ``cutoff_hz`` and ``rate_hz``."""

    def normalised_cutoff(self) -> float:
        """The cut-off as a share of the Nyquist frequency, as ``scipy.signal.butter`` takes it."""
        if self.cutoff is not None:
            return self.cutoff
        nyquist = 0.5 * self.rate_hz
        if self.cutoff_hz >= nyquist:
            raise ValueError(f"cutoff_hz {self.cutoff_hz:g} must be below the Nyquist frequency {nyquist:g} Hz "
                             f"of rate_hz {self.rate_hz:g}")
        return self.cutoff_hz / nyquist

    def lowpass(self) -> CausalLowPass:
        """A fresh filter of this design."""
        return CausalLowPass(self.order, self.normalised_cutoff())
    scale: Annotated[float, msgspec.Meta(ge=0.0, le=10.0)] = 0.5
    """Hand motion is scaled down by 2 before it reaches the robot (paper Sec. 2.1); 0 to 10."""


class Teleoperation(TeachConsumer):
    """Drives the teach arm from the Leap hand, trial by trial, and records the user's grasp."""

    name = "teach.teleop"
    version = "2"
    Params = TeleopParams
    params: TeleopParams
    inputs = (topics.TRIAL, topics.LEAP_POSE, topics.LEAP_HAND, topics.LEAP_GESTURE, BASELINE_GRASP, *CAMERA_TOPICS)
    outputs = {TEACH_COMMAND: RobotCommand, USER_GRASP: GraspPoint}

    def __init__(self, params: TeleopParams | None = None, files: Mapping[str, bytes] | None = None):
        super().__init__(params, files)
        self.camera = CameraState()
        self.leap: Rigid | None = None
        try:
            self.position_filter = self.params.lowpass()
            self.direction_filter = self.params.lowpass()
        except ValueError as e:
            raise ValueError(f"consumer {self.name}: bad parameter: {e}") from None
        self._reset()

    def _reset(self) -> None:
        self.proposal: GraspPoint | None = None
        self.origin: tuple[np.ndarray, float] | None = None
        self.target: tuple[np.ndarray, float] | None = None
        self.closed = False
        self.reported = False
        self.reported_bad_frame = False
        self.position_filter.reset()
        self.direction_filter.reset()

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        stamp = event.header.stamp_ns
        if isinstance(event, TrialStart):
            self.start_trial(event)
            self._reset()
            return self.trial_left_out(event)
        elif topic in CAMERA_TOPICS:
            error = self.camera.take(event)
            return [self.skip(topic, error, stamp)] if error else ()
        elif isinstance(event, FrameTransform):
            try:
                self.leap = Rigid.from_transform(event)
            except InputError as e:
                return [self.skip(topic, str(e), stamp)]
        elif self.trial < 0:
            return ()
        elif isinstance(event, GraspPoint):
            if event.trial == self.trial and event.found:
                self.proposal = event
        elif isinstance(event, LeapFrame):
            return self._on_hand(topic, event)
        elif isinstance(event, LeapGesture) and event.kind == "key_tap":
            return self._on_tap(topic, event)
        return ()

    def _unready(self, topic: str, stamp: int) -> list[Output]:
        reason = ("no Leap pose on " + topics.LEAP_POSE if self.leap is None
                  else f"no robot proposal on {BASELINE_GRASP} for this trial")
        if self.reported:
            return []
        self.reported = True
        return [self.skip(topic, f"{reason}, the hand cannot drive the arm", stamp)]

    def _on_hand(self, topic: str, frame: LeapFrame) -> list[Output]:
        if self.closed:
            return []
        if self.leap is None or self.proposal is None:
            return self._unready(topic, frame.header.stamp_ns)
        raw_palm, raw_direction = array(frame.palm_position), array(frame.palm_direction)
        if not (np.all(np.isfinite(raw_palm)) and np.all(np.isfinite(raw_direction))):
            if self.reported_bad_frame:
                return []
            self.reported_bad_frame = True
            return [self.skip(topic, "hand frame with a non-finite palm position or direction is ignored "
                                     "(reported once a trial)", frame.header.stamp_ns)]
        palm = self.position_filter.step(raw_palm)
        direction = self.direction_filter.step(raw_direction)
        displacement = self.leap.R @ palm / 1000.0
        pointing = self.leap.R @ direction
        yaw = math.atan2(pointing[1], pointing[0])
        if self.origin is None:
            self.origin = (displacement, yaw)
        start = array(self.proposal.position)
        position = start + self.params.scale * (displacement - self.origin[0])
        theta = self.proposal.theta + wrap_turn(yaw - self.origin[1])
        self.target = (position, theta)
        return [self._command("move_to", frame.header.stamp_ns)]

    def _on_tap(self, topic: str, tap: LeapGesture) -> list[Output]:
        stamp = tap.header.stamp_ns
        if self.closed:
            return [self.skip(topic, "a key tap after the gripper closed is ignored", stamp)]
        if self.leap is None or self.proposal is None:
            return self._unready(topic, stamp)
        missing = self.camera.missing()
        if missing:
            return [self.skip(topic, f"{missing}, cannot project the user's grasp", stamp)]
        if self.target is None:
            self.target = (array(self.proposal.position), self.proposal.theta)
        position, theta = self.target
        try:
            u, v, z = self.camera.image(position)
        except InputError as e:
            return [self.skip(topic, f"the gripper target cannot be labelled: {e}", stamp)]
        self.closed = True
        header = self.header(USER_GRASP, stamp, self.camera.world_frame)
        grasp = self.camera.grasp(header, self.trial, "user", u, v, z, theta)
        return [self._command("close_gripper", stamp), (USER_GRASP, grasp)]

    def _command(self, kind: Literal["move_to", "close_gripper"], stamp: int) -> Output:
        assert self.target is not None
        position, theta = self.target
        command = RobotCommand(header=self.header(TEACH_COMMAND, stamp, self.camera.world_frame), robot=ROBOT,
                               kind=kind, trial=self.trial,
                               target=Pose(vector3(position), yaw_quaternion(theta)))
        return TEACH_COMMAND, command
