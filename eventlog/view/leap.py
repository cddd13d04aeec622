"""The Leap Motion hand: the palm and its trajectory per trial, palm position series, taps."""

from __future__ import annotations

import numpy as np
import rerun as rr

from schemas import LeapFrame, LeapGesture

from ..log_reader import LogMessage
from .frames import LEAP
from .registry import shows
from .scene import PLOTS, Scene
from .trajectory import Trajectory

PALM = f"{LEAP}/palm"
RAW_TRAJECTORY = f"{LEAP}/trajectory/raw"
TAPS = f"{LEAP}/taps"
PALM_SERIES = f"{PLOTS}/leap/palm_mm"
GRAB_SERIES = f"{PLOTS}/leap/grab_strength"
M_PER_MM = 1e-3
"""The Leap reports millimetres; the scene is in metres."""
RAW_COLOR = (230, 120, 60)
TAP_COLOR = (255, 60, 200)


class LeapState:
    """The raw palm trajectory; the series' names are logged once."""

    def __init__(self) -> None:
        self.raw = Trajectory(RAW_TRAJECTORY, RAW_COLOR)
        self.named = False

    def finish(self, scene: Scene) -> None:
        self.raw.draw(scene)


@shows(LeapFrame.__schema__)
def leap_frame(scene: Scene, message: LogMessage, event: LeapFrame) -> None:
    """One hand frame: the palm point, the trajectory, the palm position and grab strength series."""
    state = scene.state(LeapState)
    if not state.named:
        scene.log(PALM_SERIES, rr.SeriesLines(names=["x", "y", "z"]), static=True)
        scene.log(GRAB_SERIES, rr.SeriesLines(names=["grab strength"]), static=True)
        state.named = True
    p = event.palm_position
    metres = (p.x * M_PER_MM, p.y * M_PER_MM, p.z * M_PER_MM)
    scene.points(PALM, np.array([metres]))
    state.raw.add(scene, metres)
    scene.scalars(PALM_SERIES, [p.x, p.y, p.z])
    scene.scalars(GRAB_SERIES, [event.grab_strength])


@shows(LeapGesture.__schema__)
def leap_gesture(scene: Scene, message: LogMessage, event: LeapGesture) -> None:
    """A tap: a marker where the finger tapped."""
    p = event.position
    scene.log(TAPS, rr.Points3D([[p.x * M_PER_MM, p.y * M_PER_MM, p.z * M_PER_MM]], colors=TAP_COLOR, radii=0.008,
                                labels=[f"{event.kind.replace('_', ' ')} (finger {event.finger})"]))
