"""Homogeneous transforms to and from the schemas' Vector3, Quaternion, Pose and FrameTransform."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from schemas import FrameTransform, Pose, Quaternion, Vector3


def array(v: Vector3) -> np.ndarray:
    """A Vector3 as a numpy 3-vector."""
    return np.array([v.x, v.y, v.z], dtype=float)


def vector3(p: np.ndarray) -> Vector3:
    """A numpy 3-vector as a Vector3 of plain floats."""
    return Vector3(float(p[0]), float(p[1]), float(p[2]))


def quaternion(rotation: np.ndarray) -> Quaternion:
    """A rotation matrix as an (x, y, z, w) Quaternion."""
    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return Quaternion(float(x), float(y), float(z), float(w))


def rotation(q: Quaternion) -> np.ndarray:
    """The rotation matrix of a Quaternion (normalised first; the zero quaternion is a ValueError)."""
    return Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()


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
