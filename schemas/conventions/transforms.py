"""Rigid transforms: 4x4 matrices to and from the schemas' Vector3, Pose and FrameTransform.

A transform maps child-frame points into the parent frame: p_parent = R @ p_child + t.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from schemas import FrameTransform, Header, Pose, Vector3
from schemas.conventions.rotations import quaternion, rotation


def array(v: Vector3) -> np.ndarray:
    """A Vector3 as a numpy 3-vector."""
    return np.array([v.x, v.y, v.z], dtype=float)


def vector3(p: Sequence[float] | np.ndarray) -> Vector3:
    """Three numbers as a Vector3 of plain floats."""
    return Vector3(float(p[0]), float(p[1]), float(p[2]))


def homogeneous(rot: np.ndarray, translation: Sequence[float] | np.ndarray) -> np.ndarray:
    """The 4x4 transform of a rotation and a translation."""
    t = np.eye(4)
    t[:3, :3] = rot
    t[:3, 3] = translation
    return t


def inverse(t: np.ndarray) -> np.ndarray:
    """The inverse of a rigid 4x4 transform."""
    return homogeneous(t[:3, :3].T, -t[:3, :3].T @ t[:3, 3])


def pose(position: Sequence[float] | np.ndarray, rot: np.ndarray) -> Pose:
    """A Pose from a position and a rotation matrix."""
    return Pose(position=vector3(position), orientation=quaternion(rot))


def matrix_pose(t: np.ndarray) -> Pose:
    """A 4x4 transform as a Pose."""
    return pose(t[:3, 3], t[:3, :3])


def pose_matrix(p: Pose) -> np.ndarray:
    """The 4x4 transform of a Pose (child in parent)."""
    return homogeneous(rotation(p.orientation), array(p.position))


def frame_transform(
    header: Header, parent: str, child: str, translation: Sequence[float] | np.ndarray, rot: np.ndarray,
) -> FrameTransform:
    """The pose of ``child`` in ``parent`` as a FrameTransform."""
    return FrameTransform(header=header, parent_frame_id=parent, child_frame_id=child,
                          translation=vector3(translation), rotation=quaternion(rot))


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
