"""Rigid frames as the producers publish them: rotation matrices, quaternions, FrameTransform."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from schemas import FrameTransform, Header, Pose, Quaternion, Vector3


def quaternion_from_matrix(rot: np.ndarray) -> Quaternion:
    """The unit quaternion (w >= 0) of a 3x3 rotation matrix."""
    m = np.asarray(rot, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = np.array([(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s])
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = np.empty(4)
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
        q[3] = (m[k, j] - m[j, k]) / s
    q /= np.linalg.norm(q)
    if q[3] < 0.0:
        q = -q
    return Quaternion(float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def yaw_matrix(yaw: float) -> np.ndarray:
    """The rotation by ``yaw`` about +z."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def vector3(v: Sequence[float] | np.ndarray) -> Vector3:
    """A Vector3 of three floats."""
    return Vector3(float(v[0]), float(v[1]), float(v[2]))


def pose(position: Sequence[float] | np.ndarray, rot: np.ndarray) -> Pose:
    """A Pose from a position and a rotation matrix."""
    return Pose(position=vector3(position), orientation=quaternion_from_matrix(rot))


def frame_transform(
    header: Header, parent: str, child: str, translation: Sequence[float] | np.ndarray, rot: np.ndarray,
) -> FrameTransform:
    """The pose of ``child`` in ``parent``: p_parent = rot @ p_child + translation."""
    return FrameTransform(header=header, parent_frame_id=parent, child_frame_id=child,
                          translation=vector3(translation), rotation=quaternion_from_matrix(rot))
