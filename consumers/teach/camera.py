"""Pinhole camera and rigid-transform helpers for the teach consumers (numpy, no state)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from schemas import CameraCalibration, FrameTransform, RawImage
from schemas.conventions.rotations import rotation
from schemas.conventions.transforms import array


class InputError(ValueError):
    """An input event that cannot be used; the message says why."""


@dataclass(frozen=True, slots=True)
class Intrinsics:
    """Pinhole intrinsics in pixels."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @classmethod
    def from_calibration(cls, calib: CameraCalibration) -> Intrinsics:
        k = calib.K
        if len(k) != 9 or not np.all(np.isfinite(k)) or k[0] <= 0 or k[4] <= 0:
            raise InputError(f"camera calibration K={k} is not a pinhole matrix")
        return cls(fx=k[0], fy=k[4], cx=k[2], cy=k[5], width=calib.width, height=calib.height)

    def shifted(self, du: int, dv: int) -> Intrinsics:
        """The intrinsics of a crop whose top-left pixel is (du, dv) of this image."""
        return Intrinsics(self.fx, self.fy, self.cx - du, self.cy - dv, self.width, self.height)

    def back_project(self, u: float, v: float, z: float) -> np.ndarray:
        """The camera-frame point (m) seen at pixel (u, v) at depth z."""
        return np.array([(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z])

    def project(self, p: np.ndarray) -> tuple[float, float, float]:
        """Pixel (u, v) and depth z of a camera-frame point; an error when it is not in front."""
        z = float(p[2])
        if not z > 0:
            raise InputError(f"point {np.round(p, 4).tolist()} is not in front of the camera")
        return float(self.fx * p[0] / z + self.cx), float(self.fy * p[1] / z + self.cy), z


@dataclass(frozen=True, slots=True)
class Rigid:
    """A rigid transform child -> parent: p_parent = R p_child + t."""

    R: np.ndarray
    t: np.ndarray

    @classmethod
    def from_transform(cls, tf: FrameTransform) -> Rigid:
        t = array(tf.translation)
        if not np.all(np.isfinite(t)):
            raise InputError(f"transform {tf.parent_frame_id} -> {tf.child_frame_id} has a non-finite translation")
        try:
            return cls(rotation(tf.rotation), t)
        except ValueError as e:
            raise InputError(f"transform {tf.parent_frame_id} -> {tf.child_frame_id}: {e}") from None

    def apply(self, p: np.ndarray) -> np.ndarray:
        return self.R @ p + self.t

    def inverse_apply(self, p: np.ndarray) -> np.ndarray:
        return self.R.T @ (p - self.t)


def depth_metres(image: RawImage) -> np.ndarray:
    """A 16UC1 millimetre depth image as float32 metres (0 where depth is missing)."""
    if image.encoding != "16UC1":
        raise InputError(f"depth image encoding is {image.encoding!r}, expected '16UC1'")
    if image.width <= 0 or image.height <= 0:
        raise InputError(f"depth image size {image.width}x{image.height} is empty")
    if image.step % 2 or image.step < 2 * image.width:
        raise InputError(f"depth image step {image.step} is invalid: a 16UC1 row of {image.width} pixels needs an "
                         f"even step of at least {2 * image.width} bytes")
    if len(image.data) < image.step * image.height:
        raise InputError(f"depth image has {len(image.data)} bytes, expected {image.step * image.height}")
    rows = np.frombuffer(image.data, dtype="<u2", count=image.step * image.height // 2)
    mm = rows.reshape(image.height, image.step // 2)[:, : image.width]
    return mm.astype(np.float32) * np.float32(1e-3)


