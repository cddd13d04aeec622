"""The grasping object frame R_Obj from a drag (paper Sec. 3.4.2).

Right drag: z_Obj along the laser from the pan-tilt origin O_PT to Gp, x_Obj along S -> E.
Left drag: z_Obj along S -> E, x_Obj along S -> Gp.
Then y = z x x normalised, z normalised, x = y x z: the columns (x, y, z) are a right-handed
orthonormal frame. x_Obj is the gripper's closing axis, z_Obj its approach direction.
"""

from __future__ import annotations

import numpy as np

DEGENERATE = 1e-9
"""Below this |z x x| / (|z| |x|) the two defining directions are parallel and fix no frame."""


def grasp_rotation(
    mode: str, grasp_point: np.ndarray, start: np.ndarray, end: np.ndarray, origin: np.ndarray | None = None,
) -> np.ndarray | None:
    """R_Obj = (x y z) as a 3x3 matrix with the axes as columns, or None when the directions are parallel."""
    origin = np.zeros(3) if origin is None else origin
    if mode == "right":
        z, x = grasp_point - origin, end - start
    else:
        z, x = end - start, grasp_point - start
    y = np.cross(z, x)
    scale = np.linalg.norm(z) * np.linalg.norm(x)
    if scale == 0.0 or np.linalg.norm(y) <= DEGENERATE * scale:
        return None
    y = y / np.linalg.norm(y)
    z = z / np.linalg.norm(z)
    return np.column_stack([np.cross(y, z), y, z])
