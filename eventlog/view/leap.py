"""The Leap Motion hand: the palm, its raw and filtered trajectories per trial, palm position series, taps.

The filtered trajectory runs the teleoperation consumer's own Butterworth low-pass (its default order and
cut-off, paper Sec. 2.1) over the raw palm positions, restarting at each trial as the consumer does.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from consumers.teach.teleop import TeleopParams
from eventlog.files.reader import LogMessage
from eventlog.view.frames import LEAP
from eventlog.view.registry import shows
from eventlog.view.scene import PLOTS, Scene
from eventlog.view.trajectory import Trajectory
from schemas import LeapFrame, LeapGesture

PALM = f"{LEAP}/palm"
RAW_TRAJECTORY = f"{LEAP}/trajectory/raw"
FILTERED_TRAJECTORY = f"{LEAP}/trajectory/filtered"
TAPS = f"{LEAP}/taps"
PALM_SERIES = f"{PLOTS}/leap_palm_mm/raw"
FILTERED_SERIES = f"{PLOTS}/leap_palm_mm/filtered"
GRAB_SERIES = f"{PLOTS}/leap_grab_0-1/grab_strength"
TAP_SERIES = f"{PLOTS}/leap_grab_0-1/taps"
"""Positions in one plot (mm); grab strength and taps (0-1) in another."""
M_PER_MM = 1e-3
"""The Leap reports millimetres; the scene is in metres."""
RAW_COLOR = (230, 120, 60)
FILTERED_COLOR = (60, 200, 230)
TAP_COLOR = (255, 60, 200)


class LeapState:
    """The raw and filtered palm trajectories and the filter's state; the series' names are logged once."""

    def __init__(self) -> None:
        self.raw = Trajectory(RAW_TRAJECTORY, RAW_COLOR)
        self.filtered = Trajectory(FILTERED_TRAJECTORY, FILTERED_COLOR)
        self.lowpass = TeleopParams().lowpass()
        self.lowpass_trial: int | None = None
        self.named = False

    def filter(self, trial: int | None, palm_mm: np.ndarray) -> np.ndarray:
        """The filtered palm position, the filter restarting with each trial."""
        if trial != self.lowpass_trial:
            self.lowpass.reset()
            self.lowpass_trial = trial
        return self.lowpass.step(palm_mm)

    def flush(self, scene: Scene) -> None:
        self.raw.flush(scene)
        self.filtered.flush(scene)

    def finish(self, scene: Scene) -> None:
        self.raw.draw(scene)
        self.filtered.draw(scene)


@shows(LeapFrame.__schema__)
def leap_frame(scene: Scene, message: LogMessage, event: LeapFrame) -> None:
    """One hand frame: the palm point, the trajectory, the palm position and grab strength series."""
    state = scene.state(LeapState)
    if not state.named:
        scene.log(PALM_SERIES, rr.SeriesLines(names=["x mm", "y mm", "z mm"]), static=True)
        scene.log(FILTERED_SERIES, rr.SeriesLines(names=["x filtered mm", "y filtered mm", "z filtered mm"]),
                  static=True)
        scene.log(GRAB_SERIES, rr.SeriesLines(names=["grab strength (0-1)"]), static=True)
        scene.log(TAP_SERIES, rr.SeriesPoints(names=["tap"], colors=[TAP_COLOR], marker_sizes=[6.0]), static=True)
        state.named = True
    p = event.palm_position
    metres = (p.x * M_PER_MM, p.y * M_PER_MM, p.z * M_PER_MM)
    scene.points(PALM, np.array([metres]))
    state.raw.add(scene, metres)
    scene.scalars(PALM_SERIES, [p.x, p.y, p.z])
    smooth = state.filter(scene.trial, np.array([p.x, p.y, p.z]))
    x, y, z = (float(c) * M_PER_MM for c in smooth)
    state.filtered.add(scene, (x, y, z))
    scene.scalars(FILTERED_SERIES, list(smooth))
    scene.scalars(GRAB_SERIES, [event.grab_strength])


@shows(LeapGesture.__schema__)
def leap_gesture(scene: Scene, message: LogMessage, event: LeapGesture) -> None:
    """A tap: a marker where the finger tapped, and a point on the grab strength plot."""
    scene.scalars(TAP_SERIES, [1.0])
    p = event.position
    scene.log(TAPS, rr.Points3D([[p.x * M_PER_MM, p.y * M_PER_MM, p.z * M_PER_MM]], colors=TAP_COLOR, radii=0.008,
                                labels=[f"{event.kind.replace('_', ' ')} (finger {event.finger})"], show_labels=False))
