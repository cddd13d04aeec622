"""Pinhole camera and rigid-transform helpers for the teach consumers (numpy, no state)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from schemas import CameraCalibration, FrameTransform, Quaternion, RawImage, Vector3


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


def rotation_matrix(q: Quaternion) -> np.ndarray:
    """The 3x3 rotation of a (not necessarily unit) quaternion."""
    x, y, z, w = q.x, q.y, q.z, q.w
    n = x * x + y * y + z * z + w * w
    if not (np.isfinite(n) and n > 1e-12):
        raise InputError(f"rotation quaternion ({x}, {y}, {z}, {w}) is zero or not finite")
    s = 2.0 / n
    return np.array([
        [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
        [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
        [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
    ])


@dataclass(frozen=True, slots=True)
class Rigid:
    """A rigid transform child -> parent: p_parent = R p_child + t."""

    R: np.ndarray
    t: np.ndarray

    @classmethod
    def from_transform(cls, tf: FrameTransform) -> Rigid:
        t = vector(tf.translation)
        if not np.all(np.isfinite(t)):
            raise InputError(f"transform {tf.parent_frame_id} -> {tf.child_frame_id} has a non-finite translation")
        return cls(rotation_matrix(tf.rotation), t)

    def apply(self, p: np.ndarray) -> np.ndarray:
        return self.R @ p + self.t

    def inverse_apply(self, p: np.ndarray) -> np.ndarray:
        return self.R.T @ (p - self.t)


def vector(v: Vector3) -> np.ndarray:
    """A schemas Vector3 as a numpy array."""
    return np.array([v.x, v.y, v.z])


def as_vector3(p: np.ndarray) -> Vector3:
    """A numpy 3-vector as a schemas Vector3 (plain floats)."""
    return Vector3(float(p[0]), float(p[1]), float(p[2]))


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


def wrap_half_turn(theta: float) -> float:
    """An axis direction angle wrapped to [-pi/2, pi/2) (a gripper yaw is symmetric by pi)."""
    return float((theta + np.pi / 2) % np.pi - np.pi / 2)
