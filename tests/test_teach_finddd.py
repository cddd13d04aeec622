"""FINDDD: normals of synthetic surfaces vote in the right bins; integral sums equal brute force."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from consumers.teach import finddd as finddd_module
from consumers.teach.camera import Intrinsics
from consumers.teach.collar import collar_descriptors, fuse_depth
from consumers.teach.finddd import (
    FindddParams,
    descriptors_from_votes,
    finddd,
    hemisphere_bins,
    soft_votes,
    surface_normals,
)

INTR = Intrinsics(fx=525.0, fy=525.0, cx=79.5, cy=59.5, width=160, height=120)


def rays(intr: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    return (u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy


def plane_depth(normal: np.ndarray, distance: float) -> np.ndarray:
    """Depth of the plane n . p = -distance (n facing the camera) along every pixel ray."""
    x, y = rays(INTR)
    return (-distance / (normal[0] * x + normal[1] * y + normal[2])).astype(np.float32)


def cylinder_depth(radius: float, axis_z: float) -> tuple[np.ndarray, np.ndarray]:
    """Depth of a cylinder whose axis runs along camera y at depth axis_z, and its true normals."""
    x, _ = rays(INTR)
    # ray (x, 1) * t hits (t x)^2 + (t - axis_z)^2 = r^2 on the near side
    a, b, c = x * x + 1.0, -2.0 * axis_z, axis_z ** 2 - radius ** 2
    t = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    n = np.stack([t * x, np.zeros_like(t), t - axis_z], axis=-1) / radius
    return t.astype(np.float32), n


def nearest_bin(normals: np.ndarray, centres: np.ndarray) -> np.ndarray:
    return np.argmax(normals @ centres.T, axis=-1)


@pytest.mark.parametrize("params", [FindddParams(), FindddParams(rings=(1, 4, 8), smooth=1, step=1)])
def test_plane_facing_the_camera_votes_in_the_pole_bin(params: FindddParams) -> None:
    depth = plane_depth(np.array([0.0, 0.0, -1.0]), 0.8)
    normals, valid = surface_normals(depth, INTR, params.smooth, params.step)
    centres, spacing = hemisphere_bins(params.rings)
    votes = soft_votes(normals, valid, centres, spacing)
    inner = votes[:, 8:-8, 8:-8]
    assert np.allclose(inner[0], 1.0, atol=1e-4)
    assert np.allclose(inner[1:], 0.0, atol=1e-4)


def test_tilted_plane_votes_in_the_bin_of_its_normal() -> None:
    centres, spacing = hemisphere_bins((1, 6, 10))
    for target in (1, 4, 7, 12):
        depth = plane_depth(centres[target].astype(float), 0.8)
        normals, valid = surface_normals(depth, INTR)
        votes = soft_votes(normals, valid, centres, spacing)[:, 8:-8, 8:-8]
        assert np.all(np.argmax(votes, axis=0) == target)
        assert votes[target].min() > 0.8
        far = np.degrees(np.arccos(np.clip(centres @ centres[target], -1, 1))) > np.degrees(spacing)
        assert np.all(votes[far] == 0.0)


def test_cylinder_votes_follow_its_normals() -> None:
    depth, true_normals = cylinder_depth(radius=0.3, axis_z=1.2)
    centres, spacing = hemisphere_bins((1, 6, 10))
    normals, valid = surface_normals(depth, INTR)
    votes = soft_votes(normals, valid, centres, spacing)
    inner = np.s_[8:-8, 8:-8]
    assert np.degrees(np.arccos(np.clip(np.sum(normals * true_normals, -1)[inner], -1, 1))).max() < 1.0
    assert np.array_equal(np.argmax(votes, axis=0)[inner], nearest_bin(true_normals, centres)[inner])
    # the normals lie in the x-z plane: bins more than 90 degrees of azimuth away from them get nothing
    az = np.arctan2(centres[:, 1], centres[:, 0])
    side = np.sign(true_normals[..., 0])[inner]
    off_right = (np.cos(az) < -1e-6) & (np.arange(len(centres)) > 0)
    off_left = (np.cos(az) > 1e-6) & (np.arange(len(centres)) > 0)
    assert np.all(votes[off_right][:, 8:-8, 8:-8][:, side > 0.5] == 0.0)
    assert np.all(votes[off_left][:, 8:-8, 8:-8][:, side < -0.5] == 0.0)
    assert np.allclose(votes.sum(axis=0)[inner], 1.0, atol=1e-5)


def brute_force_descriptor(votes: np.ndarray, cell: int, grid: int, row: int, col: int) -> np.ndarray:
    b, h, w = votes.shape
    half = (grid * cell) // 2
    parts = []
    for i in range(grid):
        for j in range(grid):
            top, left = row - half + i * cell, col - half + j * cell
            sums = np.zeros(b)
            for y in range(top, top + cell):
                for x in range(left, left + cell):
                    if 0 <= y < h and 0 <= x < w:
                        sums += votes[:, y, x]
            parts.append(sums)
    d = np.concatenate(parts)
    n = np.linalg.norm(d)
    return d / n if n > 0 else d


def test_integral_descriptors_equal_brute_force_on_a_small_patch() -> None:
    rng = np.random.default_rng(7)
    votes = rng.random((5, 13, 17)).astype(np.float32)
    votes[:, 4:6, 3:9] = 0.0
    dense = descriptors_from_votes(votes, cell=2, grid=3)
    region = descriptors_from_votes(votes, cell=2, grid=3, region=(3, 2, 11, 9))
    for row in range(13):
        for col in range(17):
            expected = brute_force_descriptor(votes.astype(np.float64), 2, 3, row, col)
            assert np.allclose(dense[:, row, col], expected, atol=1e-5)
    assert np.allclose(region, dense[:, 2:9, 3:11], atol=1e-6)


def test_descriptors_of_a_crop_equal_those_of_the_whole_frame() -> None:
    depth, _ = cylinder_depth(radius=0.3, axis_z=1.2)
    rng = np.random.default_rng(3)
    depth = depth + rng.normal(0, 0.002, depth.shape).astype(np.float32)
    depth[50:54, 60:75] = 0.0
    params = FindddParams()
    box = (40, 30, 110, 80)
    whole = finddd(depth, INTR, params)
    crop = collar_descriptors(depth, INTR, box, params)
    assert crop.shape == (params.dims, 50, 70)
    assert np.allclose(crop, whole[:, 30:80, 40:110], atol=1e-5)


def test_holes_vote_nothing_and_an_all_hole_frame_gives_zero_descriptors() -> None:
    depth = plane_depth(np.array([0.0, 0.0, -1.0]), 0.8)
    depth[40:60, 40:60] = 0.0
    normals, valid = surface_normals(depth, INTR)
    assert not valid[40:60, 40:60].any()
    holes = finddd(np.zeros_like(depth), INTR, FindddParams())
    assert not holes.any()


def test_fused_depth_is_the_median_of_valid_readings() -> None:
    a = np.array([[1.0, 0.0, 0.0], [2.0, 5.0, 0.0]], np.float32)
    b = np.array([[3.0, 2.0, 0.0], [4.0, 0.0, 0.0]], np.float32)
    c = np.array([[2.0, 4.0, 0.0], [9.0, 0.0, 0.0]], np.float32)
    fused = fuse_depth([a, b, c])
    assert np.allclose(fused, [[2.0, 3.0, 0.0], [4.0, 5.0, 0.0]])


@pytest.mark.parametrize("count", [1, 2, 3, 4, 5])
def test_fused_depth_of_any_number_of_frames_with_holes(count: int) -> None:
    rng = np.random.default_rng(count)
    frames = [np.where(rng.random((30, 40)) < 0.3, 0.0, rng.uniform(0.5, 2.0, (30, 40))).astype(np.float32)
              for _ in range(count)]
    for f in frames:
        f[0, :3] = 0.0  # no reading in any frame
    fused = fuse_depth(frames)
    assert fused.dtype == np.float32
    for (i, j), value in np.ndenumerate(fused):
        readings = [f[i, j] for f in frames if f[i, j] > 0]
        assert value == pytest.approx(float(np.median(readings)) if readings else 0.0, abs=1e-6)


def test_a_reused_output_buffer_gives_the_same_descriptors() -> None:
    """``finddd(..., out=buffer)`` (what ``eventlog bench finddd`` times frame after frame) equals a fresh result."""
    rng = np.random.default_rng(0)
    v, u = np.mgrid[0:120, 0:160]
    depth = (1.0 - 0.01 * np.exp(-((u - 80) ** 2 + (v - 60) ** 2) / 500.0) + rng.normal(0, 0.0015, u.shape))
    depth[rng.random(depth.shape) < 0.02] = 0.0
    intr = Intrinsics(fx=525.0, fy=525.0, cx=79.5, cy=59.5, width=160, height=120)
    params = FindddParams()
    buffer = np.full((params.dims, 120, 160), np.nan, np.float32)
    assert np.array_equal(finddd(depth.astype(np.float32), intr, params, out=buffer),
                          finddd(depth.astype(np.float32), intr, params))


def kinect_like_frame() -> tuple[np.ndarray, Intrinsics]:
    """A seeded 640x480 depth frame: a bump on a slanted wall, sensor noise, scattered and block holes."""
    rng = np.random.default_rng(18)
    v, u = np.mgrid[0:480, 0:640]
    depth = (1.1 - 0.2 * np.exp(-((u - 300) ** 2 + (v - 260) ** 2) / 9000.0) + 0.0004 * u
             + rng.normal(0, 0.0015, u.shape))
    depth[rng.random(depth.shape) < 0.03] = 0.0
    depth[100:140, 500:560] = 0.0
    return depth.astype(np.float32), Intrinsics(fx=525.0, fy=525.0, cx=319.5, cy=239.5, width=640, height=480)


# SHA-256 of the descriptors the serial implementation (before the work was split over threads) gave
SERIAL_DIGESTS = {
    (FindddParams(), None): "a32fc375f8ef337b80c80d876020f79be805d9a817daffcb898dbac97fd87eac",
    (FindddParams(), (37, 21, 611, 433)): "ece2e2111df2fff09e336d27641cd3d25457065e7aae6148f4cac3a2dbfb9d25",
    (FindddParams(rings=(1, 4, 8), smooth=1, step=1, cell=4, grid=4), None):
        "252c2172720cdff2fb8447f0b92985cbead2c4935a955a1bba63167a73de0062",
    (FindddParams(rings=(1, 4, 8), smooth=1, step=1, cell=4, grid=4), (37, 21, 611, 433)):
        "9e667eca6abc42e54469fa8126ea1b49272c5bd0651bf8ce99da3249178ce701",
}


@pytest.mark.parametrize(("params", "region"), list(SERIAL_DIGESTS))
def test_threaded_descriptors_are_bit_for_bit_those_of_the_serial_implementation(
        params: FindddParams, region: tuple[int, int, int, int] | None) -> None:
    depth, intr = kinect_like_frame()
    digest = hashlib.sha256(finddd(depth, intr, params, region=region).tobytes()).hexdigest()
    assert digest == SERIAL_DIGESTS[params, region]


def test_descriptors_do_not_depend_on_the_thread_count_or_band_height(monkeypatch: pytest.MonkeyPatch) -> None:
    depth, intr = kinect_like_frame()
    depth, intr = depth[:200, :260], Intrinsics(fx=525.0, fy=525.0, cx=129.5, cy=99.5, width=260, height=200)
    params = FindddParams()
    reference = finddd(depth, intr, params)
    for workers, rows in ((1, 200), (3, 7), (2, 1)):
        monkeypatch.setattr(finddd_module, "WORKERS", workers)
        monkeypatch.setattr(finddd_module, "BAND_ROWS", rows)
        assert np.array_equal(finddd(depth, intr, params), reference), (workers, rows)
