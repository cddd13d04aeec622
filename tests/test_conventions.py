"""The shared conventions (schemas/conventions) against scipy's Rotation and their own definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from schemas import FrameTransform, Header, Quaternion, Vector3
from schemas.conventions.clock import Stamper, ns
from schemas.conventions.laser import pan_tilt_towards, point_from_sample
from schemas.conventions.rng import seeded_rng
from schemas.conventions.rotations import (
    matrix_quaternion,
    quaternion_yaw,
    rotation,
    rotation_vector,
    wrap_half_turn,
    wrap_turn,
    yaw_matrix,
    yaw_quaternion,
)
from schemas.conventions.transforms import (
    checked_transform,
    frame_transform,
    homogeneous,
    inverse,
    matrix_pose,
    pose_matrix,
)

RNG = np.random.default_rng(5)
ROTATION_VECTORS = [*RNG.normal(size=(200, 3)), [np.pi, 0, 0], [0, -np.pi + 1e-9, 0], [0, 0, 1e-6], [0, 0, 0],
                    [np.pi / 2, 0, 0], [0, np.pi, 0], [0, 0, -np.pi]]


@pytest.mark.parametrize("vector", ROTATION_VECTORS)
def test_rotation_conversions_agree_with_scipy_at_every_angle(vector: np.ndarray) -> None:
    m = Rotation.from_rotvec(vector).as_matrix()
    q = matrix_quaternion(m)
    assert np.allclose(q, Rotation.from_matrix(m).as_quat(), atol=1e-12)
    assert np.allclose(rotation(Quaternion(*(3.0 * np.array(q)))), m, atol=1e-12)  # normalised first
    assert np.allclose(Rotation.from_rotvec(rotation_vector(m)).as_matrix(), m, atol=1e-12)
    assert np.linalg.norm(rotation_vector(m)) <= np.pi + 1e-12


@pytest.mark.parametrize("broken", [Quaternion(0.0, 0.0, 0.0, 0.0), Quaternion(float("nan"), 0.0, 0.0, 1.0),
                                    Quaternion(float("inf"), 0.0, 0.0, 1.0)])
def test_a_zero_or_non_finite_quaternion_is_no_rotation(broken: Quaternion) -> None:
    with pytest.raises(ValueError, match="no rotation"):
        rotation(broken)
    tf = FrameTransform(header=Header(seq=0, stamp_ns=0), parent_frame_id="world", child_frame_id="x",
                        translation=Vector3(0.0, 0.0, 0.0), rotation=broken)
    assert checked_transform(tf) is None


@pytest.mark.parametrize("yaw", [-3.0, -math.pi / 2, -0.1, 0.0, 0.4, 2.5, math.pi - 1e-9])
def test_yaw_helpers_agree_with_scipy(yaw: float) -> None:
    scipy = Rotation.from_euler("z", yaw)
    assert np.allclose(yaw_matrix(yaw), scipy.as_matrix(), atol=1e-15)
    q = yaw_quaternion(yaw)
    assert np.allclose([q.x, q.y, q.z, q.w], scipy.as_quat(canonical=True), atol=1e-15)
    assert quaternion_yaw(q) == pytest.approx(yaw, abs=1e-12)
    tilted = Rotation.from_euler("ZYX", [yaw, 0.3, -0.2])  # the heading of a tilted frame is its z-yaw
    assert quaternion_yaw(Quaternion(*tilted.as_quat())) == pytest.approx(yaw, abs=1e-12)


@pytest.mark.parametrize("angle", [-7.0, -math.pi, -1.6, 0.0, 1.6, math.pi, 7.0, 100.0])
def test_wrapping_lands_in_half_open_intervals_and_keeps_the_direction(angle: float) -> None:
    full, half = wrap_turn(angle), wrap_half_turn(angle)
    assert -math.pi <= full < math.pi and -math.pi / 2 <= half < math.pi / 2
    assert math.cos(full) == pytest.approx(math.cos(angle)) and math.sin(full) == pytest.approx(math.sin(angle))
    assert math.tan(half) == pytest.approx(math.tan(angle), rel=1e-9, abs=1e-9) or abs(math.cos(angle)) < 1e-9


def test_transforms_compose_invert_and_round_trip_through_pose_and_frame_transform() -> None:
    for vector in ROTATION_VECTORS[:50]:
        t = homogeneous(Rotation.from_rotvec(vector).as_matrix(), RNG.normal(size=3))
        assert np.allclose(inverse(t) @ t, np.eye(4), atol=1e-12)
        assert np.allclose(pose_matrix(matrix_pose(t)), t, atol=1e-12)
        tf = frame_transform(Header(seq=0, stamp_ns=0), "world", "child", t[:3, 3], t[:3, :3])
        assert np.allclose(checked_transform(tf), t, atol=1e-12)


def test_laser_samples_and_aims_invert_each_other() -> None:
    pan, tilt = RNG.uniform(-math.pi, math.pi, 100), RNG.uniform(-1.5, 1.5, 100)
    points = point_from_sample(pan, tilt, np.full(100, 2.0))
    assert np.allclose(np.linalg.norm(points, axis=1), 2.0)
    back_pan, back_tilt = pan_tilt_towards(points)
    assert np.allclose(back_pan, pan) and np.allclose(back_tilt, tilt)
    assert np.allclose(point_from_sample(0.0, 0.0, 1.0), [1.0, 0.0, 0.0])  # x is the beam at pan = tilt = 0
    assert np.allclose(point_from_sample(math.pi / 2, 0.0, 1.0), [0.0, 1.0, 0.0], atol=1e-15)  # pan towards +y
    assert np.allclose(point_from_sample(0.0, math.pi / 2, 1.0), [0.0, 0.0, 1.0], atol=1e-15)  # tilt up


def test_seeded_streams_are_reproducible_independent_and_take_negative_keys() -> None:
    assert seeded_rng(3, 1).integers(0, 2**63, 4).tolist() == seeded_rng(3, 1).integers(0, 2**63, 4).tolist()
    keys = [(), (0,), (0, 0), (1,), (1, 0), (0, 1), (-1,)]
    draws = {tuple(seeded_rng(3, *key).integers(0, 2**63, 4).tolist()) for key in keys}
    assert len(draws) == 7  # a trailing 0 key is a stream of its own
    assert seeded_rng(3, -1).random() == seeded_rng(3, 2**64 - 1).random()
    assert seeded_rng(3, 5).random() == np.random.default_rng(np.random.SeedSequence(3, spawn_key=(5,))).random()


def test_the_stamper_numbers_each_topic_from_zero() -> None:
    stamper = Stamper()
    headers = [stamper.header(topic, ns(t), "f") for topic, t in [("a", 0.5), ("b", 1.0), ("a", 1.25)]]
    assert [(h.seq, h.stamp_ns, h.frame_id) for h in headers] == [(0, 500_000_000, "f"), (0, 1_000_000_000, "f"),
                                                                  (1, 1_250_000_000, "f")]
