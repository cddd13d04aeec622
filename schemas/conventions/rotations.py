"""Rotations: quaternion (x, y, z, w) <-> 3x3 matrix, rotation vectors, rotations about the vertical."""

from __future__ import annotations

import math

import numpy as np

from schemas import Quaternion


def matrix_quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of a 3x3 rotation matrix, as scipy's ``Rotation.from_matrix(m).as_quat()``.

    The largest of the trace and the diagonal picks the formula, so it is accurate at every angle;
    plain floats, fast for one matrix at a time."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.asarray(rotation, dtype=float)[:3, :3].tolist()
    trace = m00 + m11 + m22
    largest = max(m00, m11, m22, trace)
    if largest == m00:
        q = (1.0 - trace + 2.0 * m00, m10 + m01, m20 + m02, m21 - m12)
    elif largest == m11:
        q = (m10 + m01, 1.0 - trace + 2.0 * m11, m21 + m12, m02 - m20)
    elif largest == m22:
        q = (m20 + m02, m21 + m12, 1.0 - trace + 2.0 * m22, m10 - m01)
    else:
        q = (m21 - m12, m02 - m20, m10 - m01, 1.0 + trace)
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm


def quaternion(rotation: np.ndarray) -> Quaternion:
    """A rotation matrix as a Quaternion (``matrix_quaternion``)."""
    return Quaternion(*matrix_quaternion(rotation))


def rotation(q: Quaternion) -> np.ndarray:
    """The rotation matrix of a Quaternion, normalised first; a zero or non-finite one is a ValueError."""
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if not 0.0 < norm < math.inf:
        raise ValueError(f"quaternion ({q.x}, {q.y}, {q.z}, {q.w}) of norm {norm} is no rotation")
    x, y, z, w = q.x / norm, q.y / norm, q.z / norm, q.w / norm
    return np.array([[1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
                     [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
                     [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)]])


def rotation_vector(rotation: np.ndarray) -> np.ndarray:
    """The rotation vector (unit axis times the angle in [0, pi]) of a 3x3 rotation matrix."""
    x, y, z, w = matrix_quaternion(rotation)
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    sine = math.sqrt(x * x + y * y + z * z)
    angle = 2.0 * math.atan2(sine, w)
    scale = 2.0 + angle * angle / 12.0 + 7.0 * angle**4 / 2880.0 if angle <= 1e-3 else angle / sine
    return np.array([scale * x, scale * y, scale * z])


def yaw_matrix(yaw: float) -> np.ndarray:
    """The rotation by ``yaw`` (rad) about +z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_quaternion(yaw: float) -> Quaternion:
    """The rotation by ``yaw`` (rad) about +z as a Quaternion."""
    return Quaternion(0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


def quaternion_yaw(q: Quaternion) -> float:
    """The heading (rad, in [-pi, pi]) of a rotation: the angle of its x axis projected on the xy plane
    (for a rotation about +z, its angle)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def xyzw(q: Quaternion) -> tuple[float, float, float, float]:
    """A Quaternion as the (x, y, z, w) tuple pybullet and rerun take."""
    return (q.x, q.y, q.z, q.w)


def wrap_turn(angle: float) -> float:
    """An angle (rad) wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def wrap_half_turn(angle: float) -> float:
    """An axis direction (rad) wrapped to [-pi/2, pi/2): a gripper yaw is symmetric by pi."""
    return float((angle + 0.5 * math.pi) % math.pi - 0.5 * math.pi)
