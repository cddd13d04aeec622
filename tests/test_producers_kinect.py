"""The simulated Kinect: geometry, Nguyen noise, disparity quantisation and holes."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest

from producers import kinect
from producers.scenes.objects import TABLE_HEIGHT, build_table
from producers.scenes.primitives import box, build_compound
from schemas import Header

BOX_HALF = (0.1, 0.08, 0.15)
"""A box standing on the table at the image centre: top 0.7 m from the camera."""


@pytest.fixture(scope="module")
def client() -> Iterator[int]:
    c = pb.connect(pb.DIRECT)
    yield c
    pb.disconnect(c)


@pytest.fixture(scope="module")
def scene(client: int) -> kinect.DepthScene:
    pb.resetSimulation(physicsClientId=client)
    build_table(client, (0.0, 0.0), (1.6, 1.2))
    build_compound(client, [box(BOX_HALF, (0.0, 0.0, 0.0), (1, 1, 1, 1))], 0.0,
                   (0.0, 0.0, TABLE_HEIGHT + BOX_HALF[2]), (0.0, 0.0, 0.0, 1.0))
    return kinect.analyse(kinect.render_depth(client))


def _frames(scene: kinect.DepthScene, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.stack([kinect.noisy_depth_mm(scene, rng) for _ in range(n)]).astype(np.float64) / 1000.0


def _box_columns() -> tuple[int, int]:
    """Image columns of the box top's left and right edges (depth 0.7 m)."""
    z = kinect.CAMERA_HEIGHT - 2 * BOX_HALF[2]
    return (int(round(kinect.CX - kinect.FX * BOX_HALF[0] / z)), int(round(kinect.CX + kinect.FX * BOX_HALF[0] / z)))


def test_render_matches_the_pinhole_geometry(scene: kinect.DepthScene) -> None:
    depth = scene.depth
    assert depth[240, 320] == pytest.approx(kinect.CAMERA_HEIGHT - 2 * BOX_HALF[2], abs=2e-4)
    assert depth[20, 20] == pytest.approx(kinect.CAMERA_HEIGHT, abs=2e-4)
    left, right = _box_columns()
    row = depth[240]
    top = np.nonzero(row < 0.8)[0]
    assert abs(top[0] - left) <= 1 and abs(top[-1] + 1 - right) <= 1
    # A world point projects where the renderer draws it.
    u, v, z = kinect.project(np.array([0.05, 0.04, TABLE_HEIGHT + 2 * BOX_HALF[2]]))
    assert depth[int(round(v)), int(round(u))] == pytest.approx(z, abs=2e-4)
    assert v < 240 and u > 320  # camera y = world -y


@pytest.mark.parametrize("rows, cols, z", [((200, 280), (285, 355), 0.7), ((20, 120), (20, 160), 1.0)])
def test_flat_patch_statistics_follow_the_noise_model(
    scene: kinect.DepthScene, rows: tuple[int, int], cols: tuple[int, int], z: float,
) -> None:
    frames = _frames(scene, 6)
    patch = frames[:, rows[0]:rows[1], cols[0]:cols[1]]
    valid = patch[patch > 0]
    assert valid.size > 0.98 * patch.size
    sigma = 0.0012 + 0.0019 * (z - 0.4) ** 2
    step = 2.9e-3 * z * z
    expected_std = math.sqrt(sigma**2 + step**2 / 12.0)
    assert abs(valid.mean() - z) < 0.0006
    assert valid.std() == pytest.approx(expected_std, rel=0.15)


def test_depth_is_quantised_in_eighth_pixel_disparity_steps(scene: kinect.DepthScene) -> None:
    frames = _frames(scene, 2, seed=3)
    values = np.unique(frames[frames > 0])
    disparity_steps = 8.0 * kinect.BASELINE_FOCAL / values
    # Millimetre rounding of the output moves a step by at most 0.5 mm.
    tolerance = 8.0 * kinect.BASELINE_FOCAL * 0.0005 / values**2
    assert np.all(np.abs(disparity_steps - np.round(disparity_steps)) <= tolerance + 1e-9)
    near_one = values[(values > 0.98) & (values < 1.02)]
    gaps = np.diff(near_one)
    assert set(np.round(gaps * 1000).astype(int)) <= {2, 3, 4}
    assert gaps.mean() == pytest.approx(2.9e-3, abs=0.3e-3)


def test_holes_appear_on_the_shadow_side_of_depth_edges(scene: kinect.DepthScene) -> None:
    frames = _frames(scene, 4, seed=1)
    holes = (frames == 0).mean(axis=0)
    left, right = _box_columns()
    rows = slice(180, 300)
    shadow_side = holes[rows, left - 5:left].mean()
    lit_side = holes[rows, right:right + 5].mean()
    flat = holes[rows, 60:200].mean()
    assert shadow_side > 0.3
    assert lit_side < 0.5 * shadow_side
    assert flat < 0.002
    # The projector's shadow of a 30 cm step is a few pixels wide: k (1/z_near - 1/z_far).
    width = kinect.FX * kinect.PROJECTOR_BASELINE * (1 / 0.7 - 1 / 1.0)
    assert holes[rows, left - int(width) + 1:left].mean() > 0.95


def test_out_of_range_depth_is_missing(client: int) -> None:
    pb.resetSimulation(physicsClientId=client)
    build_compound(client, [box((0.3, 0.3, 0.01), (0.0, 0.0, 0.0), (1, 1, 1, 1))], 0.0,
                   (0.0, 0.0, TABLE_HEIGHT + kinect.CAMERA_HEIGHT - 0.4), (0.0, 0.0, 0.0, 1.0))
    depth = kinect.noisy_depth_mm(kinect.analyse(kinect.render_depth(client)), np.random.default_rng(0))
    assert np.all(depth == 0)  # a surface 0.39 m away is too near, and beside it there is nothing


def test_calibration_and_pose_events() -> None:
    calib = kinect.calibration(Header(seq=0, stamp_ns=5))
    assert calib.K == [525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0]
    assert (calib.width, calib.height) == (640, 480)
    tf = kinect.camera_pose(Header(seq=0, stamp_ns=5))
    assert (tf.parent_frame_id, tf.child_frame_id) == ("world", "kinect")
    assert tf.translation.z == pytest.approx(TABLE_HEIGHT + 1.0)
    q = tf.rotation
    assert abs(q.x) == pytest.approx(1.0)  # half a turn about x: y -> -y, z -> -z


@pytest.mark.parametrize("tilt_deg, lost", [(40.0, (0.0, 0.02)), (84.0, (0.95, 1.0))])
def test_grazing_surfaces_lose_their_depth(client: int, tilt_deg: float, lost: tuple[float, float]) -> None:
    pb.resetSimulation(physicsClientId=client)
    build_table(client, (0.0, 0.0), (1.6, 1.2))
    # A large thin plate tilted about the image's horizontal axis, its centre on the optical axis.
    tilt = math.radians(tilt_deg)
    build_compound(client, [box((0.3, 0.3, 0.002), (0.0, 0.0, 0.0), (1, 1, 1, 1))], 0.0,
                   (0.0, 0.0, TABLE_HEIGHT + 0.2), pb.getQuaternionFromEuler((tilt, 0.0, 0.0)))
    frames = _frames(kinect.analyse(kinect.render_depth(client)), 2, seed=2)
    centre = frames[:, 236:244, 300:340]
    assert lost[0] <= (centre == 0).mean() <= lost[1]
