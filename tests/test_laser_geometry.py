"""Plane fit, outlier removal, grasp-part region and grasp frame of the laser one-drag chain."""

from __future__ import annotations

import numpy as np
import pytest

from consumers.laser.frame import grasp_rotation
from consumers.laser.instruction import InstructionParams, instruct
from consumers.laser.outliers import hampel_keep, longest_run
from consumers.laser.plane import fit_plane, robust_plane
from consumers.laser.region import polygon_area_centroid, region_centroid


def _noisy_ranges(points: np.ndarray, sigma: float, outlier_share: float, rng: np.random.Generator) -> np.ndarray:
    """Points re-measured along their beams from the origin: range noise plus range outliers."""
    ranges = np.linalg.norm(points, axis=1)
    noisy = ranges + rng.normal(0.0, sigma, len(ranges))
    outliers = rng.random(len(ranges)) < outlier_share
    noisy[outliers] += rng.choice([-1.0, 1.0], outliers.sum()) * rng.uniform(0.05, 0.5, outliers.sum())
    return points / ranges[:, None] * noisy[:, None]


def test_plane_fit_recovers_a_known_plane_under_range_noise_and_outliers() -> None:
    rng = np.random.default_rng(7)
    normal = np.array([-0.8, 0.3, 0.5]) / np.linalg.norm([-0.8, 0.3, 0.5])
    centre = np.array([1.5, -0.4, -0.6])  # the face turned towards the pan-tilt origin
    u = np.cross(normal, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    uv = rng.uniform(-0.05, 0.05, (300, 2))
    truth = centre + uv[:, :1] * u + uv[:, 1:] * v
    measured = _noisy_ranges(truth, 0.002, 0.15, rng)

    plane, inliers = robust_plane(measured, 0.008, 200, np.random.default_rng(1))
    angle = np.degrees(np.arccos(min(1.0, abs(plane.normal @ normal))))
    assert angle < 1.5
    assert abs((plane.centroid - centre) @ normal) < 0.002
    assert inliers.sum() >= 0.8 * len(measured)

    naive = fit_plane(measured)
    assert np.degrees(np.arccos(min(1.0, abs(naive.normal @ normal)))) > 3 * angle


def test_ransac_is_deterministic_for_a_seed() -> None:
    rng = np.random.default_rng(3)
    pts = _noisy_ranges(np.column_stack([np.full(80, 1.0), rng.uniform(-0.1, 0.1, (80, 2))]), 0.003, 0.2, rng)
    a = robust_plane(pts, 0.01, 50, np.random.default_rng(5))
    b = robust_plane(pts, 0.01, 50, np.random.default_rng(5))
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[0].normal, b[0].normal)


def test_hampel_filter_removes_isolated_range_spikes_only() -> None:
    ranges = np.linspace(1.0, 1.1, 60)
    ranges[[10, 31, 45]] += [0.2, -0.3, 0.05]
    keep = hampel_keep(ranges, 3, 3.0, 0.015)
    assert list(np.flatnonzero(~keep)) == [10, 31, 45]


def test_longest_run_drops_the_part_of_a_drag_beyond_a_jump() -> None:
    track = np.column_stack([np.linspace(0.0, 0.1, 40), np.zeros(40), np.zeros(40)])
    track[30:] += [0.0, 0.0, 0.4]
    keep = longest_run(track, 0.03)
    assert keep[:30].all() and not keep[30:].any()


def test_polygon_centroid_matches_the_analytic_one() -> None:
    area, centre = polygon_area_centroid(np.array([[0.0, 0.0], [0.06, 0.0], [0.0, 0.03]]))
    assert area == pytest.approx(0.5 * 0.06 * 0.03)
    np.testing.assert_allclose(centre, [0.02, 0.01], atol=1e-12)
    # a half disc of radius r: the centroid is 4 r / (3 pi) from the diameter
    r = 0.04
    a = np.linspace(0.0, np.pi, 2001)
    area, centre = polygon_area_centroid(np.column_stack([r * np.cos(a), r * np.sin(a)]))
    assert area == pytest.approx(0.5 * np.pi * r * r, rel=1e-5)
    np.testing.assert_allclose(centre, [0.0, 4 * r / (3 * np.pi)], atol=1e-7)


def test_region_centroid_in_3d_is_the_closed_contour_centroid() -> None:
    # an L-shaped contour S -> corner -> E in a tilted plane; the region is the triangle S, corner, E
    rot = np.array([[0.0, -0.6, 0.8], [1.0, 0.0, 0.0], [0.0, 0.8, 0.6]]).T
    legs = [np.array([0.05 * t, 0.0, 0.0]) for t in np.linspace(0, 1, 20)]
    legs += [np.array([0.05, 0.04 * t, 0.0]) for t in np.linspace(0, 1, 20)[1:]]
    contour = np.array(legs) @ rot.T + [1.0, 0.5, 0.2]
    area, gp = region_centroid(contour, rot[:, 2])
    assert area == pytest.approx(0.5 * 0.05 * 0.04)
    np.testing.assert_allclose(gp, rot @ [0.1 / 3, 0.04 / 3, 0.0] + [1.0, 0.5, 0.2], atol=1e-12)


def test_right_drag_frame_matches_the_hand_worked_case() -> None:
    # z along O_PT -> Gp = +x, x along S -> E = +y, y = z x x = +z
    rot = grasp_rotation("right", np.array([2.0, 0.0, 0.0]), np.array([2.0, -0.05, 0.1]), np.array([2.0, 0.05, 0.1]))
    np.testing.assert_allclose(rot, [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], atol=1e-12)


def test_left_drag_frame_matches_the_hand_worked_case() -> None:
    # z along S -> E = -z; S -> Gp = (0.3, 0.2, -0.5): y = z x SGp = (0.2, -0.3, 0) / |.|,
    # x = y x z = (0.3, 0.2, 0) / |.|
    rot = grasp_rotation("left", np.array([0.3, 0.2, -0.5]), np.zeros(3), np.array([0.0, 0.0, -1.0]))
    s = np.sqrt(0.13)
    np.testing.assert_allclose(rot[:, 0], [0.3 / s, 0.2 / s, 0.0], atol=1e-12)
    np.testing.assert_allclose(rot[:, 1], [0.2 / s, -0.3 / s, 0.0], atol=1e-12)
    np.testing.assert_allclose(rot[:, 2], [0.0, 0.0, -1.0], atol=1e-12)


@pytest.mark.parametrize("mode", ["right", "left"])
def test_grasp_frames_are_right_handed_and_orthonormal(mode: str) -> None:
    rng = np.random.default_rng(11)
    for _ in range(50):
        gp, s, e = rng.normal(size=(3, 3)) + [1.5, 0.0, 0.0]
        rot = grasp_rotation(mode, gp, s, e)
        np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
        assert np.linalg.det(rot) == pytest.approx(1.0)
        assert np.cross(rot[:, 0], rot[:, 1]) @ rot[:, 2] == pytest.approx(1.0)


def test_parallel_directions_fix_no_frame() -> None:
    assert grasp_rotation("left", np.array([0.5, 0.0, 0.0]), np.zeros(3), np.array([1.0, 0.0, 0.0])) is None


def _corner_drag(n: int = 80) -> np.ndarray:
    """A horizontal L over the front face (x = 1.5) and round the corner of a box, seen from the origin."""
    front = np.column_stack([np.full(n // 2, 1.5), np.linspace(-0.04, 0.03, n // 2), np.full(n // 2, -0.4)])
    side = np.column_stack([np.linspace(1.5, 1.56, n // 2), np.full(n // 2, 0.03), np.full(n // 2, -0.4)])
    return np.vstack([front, side])


def test_instruction_of_a_corner_drag_puts_gp_inside_the_box() -> None:
    rng = np.random.default_rng(2)
    points = _noisy_ranges(_corner_drag(), 0.0015, 0.05, rng)
    result = instruct(points, "right", InstructionParams(), np.random.default_rng(0))
    assert result.found, result.reason
    np.testing.assert_allclose(result.grasp_point, [1.5 + 0.02, 0.03 - 0.07 / 3, -0.4], atol=0.004)
    assert result.area == pytest.approx(0.5 * 0.07 * 0.06, rel=0.15)


@pytest.mark.parametrize(("points", "reason"), [
    (np.array([[1.0, 0.0, 0.0]] * 5), "too few points"),
    (np.column_stack([np.full(40, 1.2), np.linspace(-0.05, 0.05, 40), np.full(40, 0.1)]), "collinear"),
    (np.column_stack([np.full(60, 1.2), 0.03 * np.cos(np.linspace(0, 2 * np.pi, 60)),
                      0.03 * np.sin(np.linspace(0, 2 * np.pi, 60))]), "start and end coincide"),
    (np.column_stack([np.full(60, 1.2), np.linspace(-0.05, 0.05, 60),
                      0.1 + 0.002 * np.sin(np.linspace(0, 12 * np.pi, 60))]), "region too small"),
])
def test_bad_drags_give_a_reason(points: np.ndarray, reason: str) -> None:
    result = instruct(points, "left", InstructionParams(), np.random.default_rng(0))
    assert not result.found
    assert reason in result.reason

