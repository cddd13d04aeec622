"""Robust plane of a point group: seeded RANSAC, then a least-squares (SVD) refit on the inliers.

RANSAC is our own vectorised numpy version rather than scikit-learn's ``RANSACRegressor``: that one
regresses one coordinate on the others (z = f(x, y)), which breaks down for the vertical and oblique
planes a drag produces, while here every hypothesis is scored by its orthogonal distance to all points
at once; and it keeps the project free of a large dependency for thirty lines of numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Plane:
    """The plane through ``centroid`` with unit ``normal``; ``singular`` are the SVD singular values."""

    centroid: np.ndarray
    normal: np.ndarray
    singular: np.ndarray

    def distances(self, points: np.ndarray) -> np.ndarray:
        """Signed distances of points to the plane."""
        return (points - self.centroid) @ self.normal

    def project(self, points: np.ndarray) -> np.ndarray:
        """The orthogonal projections of points onto the plane."""
        return points - np.outer(self.distances(points), self.normal)


def fit_plane(points: np.ndarray) -> Plane:
    """The least-squares plane of at least three points: the normal is the last right singular vector."""
    centroid = points.mean(axis=0)
    _, singular, vt = np.linalg.svd(points - centroid, full_matrices=False)
    return Plane(centroid=centroid, normal=vt[2], singular=singular)


def ransac_inliers(points: np.ndarray, threshold: float, iterations: int, rng: np.random.Generator) -> np.ndarray:
    """Mask of the points within ``threshold`` of the plane through three random points that most have.

    All ``iterations`` hypotheses are drawn and scored at once; degenerate (collinear) triples are
    dropped. When every triple is degenerate, every point is returned as an inlier.
    """
    n = len(points)
    triples = points[rng.integers(0, n, size=(iterations, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    scale = max(float(np.ptp(points, axis=0).max()), np.finfo(float).tiny)
    valid = lengths > 1e-9 * scale * scale
    if not valid.any():
        return np.ones(n, dtype=bool)
    normals = normals[valid] / lengths[valid, None]
    offsets = np.einsum("ij,ij->i", normals, triples[valid, 0])
    within = np.abs(points @ normals.T - offsets) <= threshold
    return within[:, int(np.argmax(within.sum(axis=0)))]


def robust_plane(
    points: np.ndarray, threshold: float, iterations: int, rng: np.random.Generator,
) -> tuple[Plane, np.ndarray]:
    """The SVD plane of the RANSAC inliers, refined once: inliers of the refit plane, refit again.

    Returns the plane and the inlier mask. Needs at least three points.
    """
    inliers = ransac_inliers(points, threshold, iterations, rng)
    plane = fit_plane(points[inliers])
    refined = np.abs(plane.distances(points)) <= threshold
    if refined.sum() >= 3:
        inliers = refined
        plane = fit_plane(points[inliers])
    return plane, inliers
