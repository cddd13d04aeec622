"""Homogeneous transforms to and from the schemas' Vector3, Quaternion, Pose and FrameTransform."""

from __future__ import annotations

import math

import numpy as np

from schemas import FrameTransform, Pose, Quaternion, Vector3


def array(v: Vector3) -> np.ndarray:
    """A Vector3 as a numpy 3-vector."""
    return np.array([v.x, v.y, v.z], dtype=float)


def vector3(p: np.ndarray) -> Vector3:
    """A numpy 3-vector as a Vector3 of plain floats."""
    return Vector3(float(p[0]), float(p[1]), float(p[2]))


def quaternion(rotation: np.ndarray) -> Quaternion:
    """A rotation matrix as an (x, y, z, w) Quaternion."""
    return Quaternion(*matrix_quaternion(rotation))


def matrix_quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w) of a 3x3 rotation matrix. The largest of the trace and the diagonal
    picks the formula (as scipy's ``Rotation.from_matrix`` does), so it is accurate at every angle; plain
    floats, fast for one matrix at a time."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = rotation[:3, :3].tolist()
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


def rotation_vector(rotation: np.ndarray) -> np.ndarray:
    """The rotation vector (unit axis times the angle in [0, pi]) of a 3x3 rotation matrix."""
    x, y, z, w = matrix_quaternion(rotation)
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    sine = math.sqrt(x * x + y * y + z * z)
    angle = 2.0 * math.atan2(sine, w)
    scale = 2.0 + angle * angle / 12.0 + 7.0 * angle**4 / 2880.0 if angle <= 1e-3 else angle / sine
    return np.array([scale * x, scale * y, scale * z])


def rotation(q: Quaternion) -> np.ndarray:
    """The rotation matrix of a Quaternion (normalised first; a zero or non-finite one is a ValueError)."""
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if not 0.0 < norm < math.inf:
        raise ValueError(f"quaternion ({q.x}, {q.y}, {q.z}, {q.w}) of norm {norm} is no rotation")
    x, y, z, w = q.x / norm, q.y / norm, q.z / norm, q.w / norm
    return np.array([[1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
                     [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
                     [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)]])


def homogeneous(rot: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """The 4x4 transform of a rotation and a translation."""
    t = np.eye(4)
    t[:3, :3] = rot
    t[:3, 3] = translation
    return t


def pose_matrix(pose: Pose) -> np.ndarray:
    """The 4x4 transform of a Pose (child in parent)."""
    return homogeneous(rotation(pose.orientation), array(pose.position))


def transform_matrix(tf: FrameTransform) -> np.ndarray:
    """The 4x4 transform of a FrameTransform: child frame -> parent frame."""
    return homogeneous(rotation(tf.rotation), array(tf.translation))


def checked_transform(tf: FrameTransform) -> np.ndarray | None:
    """The 4x4 transform of a FrameTransform, or None when it is not finite or its quaternion is zero."""
    q, t = tf.rotation, tf.translation
    values = np.array([q.x, q.y, q.z, q.w, t.x, t.y, t.z], dtype=float)
    if not np.all(np.isfinite(values)) or not np.any(values[:4]):
        return None
    return transform_matrix(tf)


def matrix_pose(t: np.ndarray) -> Pose:
    """A 4x4 transform as a Pose."""
    return Pose(vector3(t[:3, 3]), quaternion(t[:3, :3]))


def inverse(t: np.ndarray) -> np.ndarray:
    """The inverse of a rigid 4x4 transform."""
    return homogeneous(t[:3, :3].T, -t[:3, :3].T @ t[:3, 3])
