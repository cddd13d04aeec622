"""Raw sensor events: Kinect collar detection, Leap Motion hand, pan-tilt laser range finder.

Kinect depth and calibration use the Foxglove layouts in ``schemas.foxglove``.
"""

from __future__ import annotations

from typing import Literal

from ._base import Event
from .geometry import Vector3


class CollarBox(Event, kw_only=True):
    """The collar bounding box as the bag-of-features detector reports it.

    Pixels ``u0 <= u < u1``, ``v0 <= v < v1`` of the depth image.
    """

    u0: int
    v0: int
    u1: int
    v1: int
    confidence: float


class LeapFrame(Event, kw_only=True):
    """One Leap Motion hand frame, in the Leap frame: millimetres, y up, z towards the user."""

    palm_position: Vector3
    palm_normal: Vector3
    """Unit vector out of the palm."""
    palm_direction: Vector3
    """Unit vector from the palm towards the fingers."""
    fingertips: list[Vector3]
    """Thumb, index, middle, ring, pinky tip positions."""
    grab_strength: float
    pinch_strength: float


class LeapGesture(Event, kw_only=True):
    """A gesture the Leap recognised; a ``key_tap`` confirms the grasp."""

    kind: Literal["key_tap", "screen_tap"]
    finger: int
    """0 thumb ... 4 pinky."""
    position: Vector3


class LaserSample(Event, kw_only=True):
    """One pan-tilt laser range reading; ``range_m`` is 0 when the return was lost."""

    pan_rad: float
    tilt_rad: float
    range_m: float


class LaserButton(Event, kw_only=True):
    """The user's button on the laser pointer: pressed starts a drag, released ends it."""

    pressed: bool
    mode: Literal["right", "left"]
