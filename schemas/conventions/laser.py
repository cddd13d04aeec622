"""Pan/tilt/range of the pan-tilt laser range finder <-> rays and points in the pan-tilt frame.

The one definition of the convention, imported by the laser producer and its consumers.

Pan-tilt frame ("laser", published as world -> laser on ``topics.LASER_POSE``): origin at the
beam origin (where the pan and tilt axes cross), z up (the pan axis), x the beam at pan = tilt = 0.
Pan turns the beam about +z (positive towards +y), tilt lifts it out of the xy plane (positive
up). A reading (pan, tilt, range) is the point ``range * ray_direction(pan, tilt)``, as in
Shintani et al. 2021, Sec. 2.2: "3D positions ... from the pan angles, tilt angles, and laser
beam lengths".
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def ray_direction(pan: ArrayLike, tilt: ArrayLike) -> np.ndarray:
    """Unit beam direction(s) in the pan-tilt frame, shape (..., 3), for angles in radians."""
    pan, tilt = np.asarray(pan, dtype=float), np.asarray(tilt, dtype=float)
    ct = np.cos(tilt)
    return np.stack([ct * np.cos(pan), ct * np.sin(pan), np.sin(tilt)], axis=-1)


def point_from_sample(pan: ArrayLike, tilt: ArrayLike, range_m: ArrayLike) -> np.ndarray:
    """The measured point(s) in the pan-tilt frame, metres, shape (..., 3)."""
    return np.asarray(range_m, dtype=float)[..., None] * ray_direction(pan, tilt)


def pan_tilt_towards(points: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """The (pan, tilt) that aim the beam at point(s) given in the pan-tilt frame, shape (..., 3)."""
    p = np.asarray(points, dtype=float)
    pan = np.arctan2(p[..., 1], p[..., 0])
    tilt = np.arctan2(p[..., 2], np.hypot(p[..., 0], p[..., 1]))
    return pan, tilt
