"""The old import path of the shared transforms, kept only for ``consumers/robots`` (task D moves those
modules onto ``schemas.conventions`` and deletes this one). New code imports ``schemas.conventions``."""

from schemas.conventions.rotations import matrix_quaternion, rotation, rotation_vector
from schemas.conventions.transforms import array, checked_transform, homogeneous, inverse, matrix_pose, pose_matrix

__all__ = ["array", "checked_transform", "homogeneous", "inverse", "matrix_pose", "matrix_quaternion", "pose_matrix",
           "rotation", "rotation_vector"]
