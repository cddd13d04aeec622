"""The grasp-part plane region: the contour closed by the segment E -> S, its area and centroid."""

from __future__ import annotations

import numpy as np


def polygon_area_centroid(xy: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed area and area centroid of the closed polygon through ``xy`` (shoelace formula).

    The last vertex joins the first. The centroid is NaN when the area is zero.
    """
    x, y = xy[:, 0], xy[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * float(cross.sum())
    if area == 0.0:
        return 0.0, np.full(2, np.nan)
    cx = float(((x + xn) * cross).sum()) / (6.0 * area)
    cy = float(((y + yn) * cross).sum()) / (6.0 * area)
    return area, np.array([cx, cy])


def plane_axes(start: np.ndarray, end: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """In-plane unit axes (u along S -> E, v = normal x u) as the rows of a 2x3 matrix."""
    u = (end - start) / np.linalg.norm(end - start)
    return np.vstack([u, np.cross(normal, u)])


def region_centroid(contour: np.ndarray, normal: np.ndarray) -> tuple[float, np.ndarray]:
    """Area (m^2, unsigned) and 3D area centroid Gp of the region bounded by a planar contour and E -> S.

    ``contour`` holds the projected spots in drag order, from S to E, all in the plane of ``normal``.
    """
    start, end = contour[0], contour[-1]
    axes = plane_axes(start, end, normal)
    area, centre = polygon_area_centroid((contour - start) @ axes.T)
    return abs(area), start + centre @ axes
