"""From a drag's spots to a grasp instruction: clean, fit the plane, project, region, Gp, R_Obj.

Paper Sec. 3.3: noise and outliers are removed, the rest is plane-approximated by least squares and
projected onto the plane; the grasp part's plane region is closed by the start-end vector, and its
centroid is the grasping point Gp. Every failure is a result with a reason, never an exception.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Annotated

import msgspec
import numpy as np

from schemas.conventions.rng import seeded_rng

from .frame import grasp_rotation
from .outliers import hampel_keep, longest_run
from .plane import robust_plane
from .region import region_centroid


class InstructionParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Thresholds of the instruction chain (lengths in metres).

    The laser resolves about 5 mm at 5 m (paper Sec. 2.2, shared/sensor-facts.md), so the spike floor
    and plane band sit a few resolutions wide; the other values are our modelling choices.
    """

    seed: Annotated[int, msgspec.Meta(ge=0)] = 0
    """Seeds RANSAC; each drag draws from ``seeded_rng(seed, trial, drag sequence number)``."""
    min_points: Annotated[int, msgspec.Meta(ge=3, le=1_000_000)] = 10
    spike_half_window: Annotated[int, msgspec.Meta(ge=1, le=1000)] = 3
    spike_sigmas: Annotated[float, msgspec.Meta(gt=0.0, le=100.0)] = 3.0
    spike_floor_m: Annotated[float, msgspec.Meta(ge=0.0, le=10.0)] = 0.015
    max_gap_m: Annotated[float, msgspec.Meta(gt=0.0, le=10.0)] = 0.03
    plane_threshold_m: Annotated[float, msgspec.Meta(gt=0.0, le=1.0)] = 0.015
    ransac_iterations: Annotated[int, msgspec.Meta(ge=1, le=10_000)] = 200
    """Hypotheses scored at once (a points x iterations matrix: the bound keeps it to tens of MB)."""
    min_planarity: Annotated[float, msgspec.Meta(ge=0.0, le=1.0)] = 0.02
    """Second over first singular value of the kept spots below which they are collinear."""
    min_start_end_m: Annotated[float, msgspec.Meta(ge=0.0, le=10.0)] = 0.01
    min_region_area_m2: Annotated[float, msgspec.Meta(ge=0.0, le=10.0)] = 0.15e-4


@dataclass(frozen=True)
class Instruction:
    """The outcome of one drag; on failure ``reason`` says why and later fields stay empty."""

    found: bool
    reason: str = ""
    points: int = 0
    outliers: int = 0
    grasp_point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray | None = None
    start: np.ndarray = field(default_factory=lambda: np.zeros(3))
    end: np.ndarray = field(default_factory=lambda: np.zeros(3))
    normal: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rms: float = 0.0
    contour: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    area: float = 0.0


def instruct(points: np.ndarray, mode: str, params: InstructionParams, rng: np.random.Generator) -> Instruction:
    """The grasp instruction of one drag: ``points`` (N, 3) in the pan-tilt frame, in drag order."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    n = len(points)
    if n < params.min_points:
        return Instruction(False, f"too few points: {n} < {params.min_points}", points=n)
    keep = hampel_keep(np.linalg.norm(points, axis=1), params.spike_half_window, params.spike_sigmas,
                       params.spike_floor_m)
    kept = points[keep]
    kept = kept[longest_run(kept, params.max_gap_m)]
    if len(kept) < params.min_points:
        return Instruction(False, f"too few points after outlier removal: {len(kept)} < {params.min_points}",
                           points=n, outliers=n - len(kept))
    plane, inliers = robust_plane(kept, params.plane_threshold_m, params.ransac_iterations, rng)
    contour_raw = kept[inliers]
    base = Instruction(False, points=n, outliers=n - len(contour_raw))
    if len(contour_raw) < params.min_points:
        return _failed(base, f"too few points on the plane: {len(contour_raw)} < {params.min_points}")
    singular = plane.singular
    if singular[0] <= 0.0 or singular[1] < params.min_planarity * singular[0]:
        return _failed(base, "points are collinear: no plane")
    contour = plane.project(contour_raw)
    start, end = contour[0], contour[-1]
    rms = float(np.sqrt(np.mean(plane.distances(contour_raw) ** 2)))
    fitted = replace(base, start=start, end=end, normal=plane.normal, rms=rms, contour=contour)
    se = float(np.linalg.norm(end - start))
    if se < params.min_start_end_m:
        return _failed(fitted, f"start and end coincide: |SE| = {se * 100:.1f} cm")
    area, gp = region_centroid(contour, plane.normal)
    fitted = replace(fitted, area=area, grasp_point=gp if area > 0.0 else np.zeros(3))
    if area < params.min_region_area_m2:
        return _failed(fitted, f"region too small: {area * 1e4:.2f} cm^2 < {params.min_region_area_m2 * 1e4:.2f} cm^2")
    rotation = grasp_rotation(mode, gp, start, end)
    if rotation is None:
        return _failed(fitted, "grasp axes are parallel: no grasp frame")
    return replace(fitted, found=True, rotation=rotation)


def drag_rng(seed: int, trial: int, drag: int) -> np.random.Generator:
    """The RANSAC generator of one drag, independent of the drags before it."""
    return seeded_rng(seed, trial, drag)


def _failed(instruction: Instruction, reason: str) -> Instruction:
    return replace(instruction, found=False, reason=reason)
