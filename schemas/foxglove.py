"""Events laid out like Foxglove's message types, so a log opens in Foxglove as it is.

Each keeps our ``header`` and mirrors its stamp and frame into Foxglove's ``timestamp`` and
``frame_id`` fields, filled in on construction and on decoding. Like Foxglove's own messages they
write every field, defaults included.
"""

from __future__ import annotations

import msgspec

from ._base import Event, Header
from .geometry import Pose, Quaternion, Time, Vector3


class _Stamped(Event, kw_only=True, omit_defaults=False):
    timestamp: Time = Time(0, 0)
    frame_id: str = ""

    def __post_init__(self) -> None:
        self.timestamp = Time.from_ns(self.header.stamp_ns)
        self.frame_id = self.header.frame_id


class RawImage(_Stamped, kw_only=True):
    """An uncompressed image (foxglove.RawImage); Kinect depth is ``16UC1`` in millimetres."""

    __schema__ = "foxglove.RawImage"
    width: int
    height: int
    encoding: str
    step: int
    data: bytes


class CameraCalibration(_Stamped, kw_only=True):
    """Pinhole intrinsics (foxglove.CameraCalibration); K, R and P are row-major."""

    __schema__ = "foxglove.CameraCalibration"
    width: int
    height: int
    distortion_model: str = "plumb_bob"
    D: list[float] = msgspec.field(default_factory=list)
    K: list[float]
    R: list[float] = msgspec.field(default_factory=lambda: [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0])
    P: list[float]


class PoseInFrame(_Stamped, kw_only=True):
    """A pose in a named frame (foxglove.PoseInFrame)."""

    __schema__ = "foxglove.PoseInFrame"
    pose: Pose


class FrameTransform(Event, kw_only=True, omit_defaults=False):
    """The pose of ``child_frame_id`` in ``parent_frame_id`` (foxglove.FrameTransform).

    Its header's frame is its parent frame (Foxglove's message has no other frame field).
    """

    __schema__ = "foxglove.FrameTransform"
    timestamp: Time = Time(0, 0)
    parent_frame_id: str
    child_frame_id: str
    translation: Vector3
    rotation: Quaternion

    def __post_init__(self) -> None:
        self.timestamp = Time.from_ns(self.header.stamp_ns)
        if self.header.frame_id != self.parent_frame_id:
            self.header = Header(seq=self.header.seq, stamp_ns=self.header.stamp_ns, frame_id=self.parent_frame_id)
