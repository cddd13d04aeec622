"""The polo shirt scene, its true collar box and good grasp, and the collar detector."""

from __future__ import annotations

import math

import numpy as np
import pytest

from producers import kinect
from producers.collar_detector import OFF_RATE, detect_collar, true_collar_box
from producers.scenes import shirt
from schemas.conventions.rng import seeded_rng


def _shirt(seed: int, buttons: int) -> tuple[shirt.ShirtParams, shirt.ShirtSurface]:
    params = shirt.sample_shirt(seeded_rng(seed, 0), buttons)
    return params, shirt.shirt_surface(params)


def test_buttons_change_the_collar_opening() -> None:
    for seed in range(3):
        _, closed = _shirt(seed, 2)
        _, open_ = _shirt(seed, 1)
        opening = [(s.height <= shirt.INNER_HEIGHT + 1e-9) & s.inside for s in (closed, open_)]
        assert opening[1].sum() > 1.15 * opening[0].sum()
        # With one button the opening reaches down the placket, past the front of the neck.
        x = np.broadcast_to(closed.xs, closed.height.shape)
        front = -shirt.NECK_AXES[0]
        assert not np.any(opening[0] & (x < front - 0.01))
        assert np.any(opening[1] & (x < front - 0.03))


def test_collar_stands_above_the_body_and_the_grasp_is_on_it() -> None:
    params, surface = _shirt(5, 2)
    assert surface.height[surface.collar].max() == pytest.approx(shirt.COLLAR_HEIGHT[0], abs=0.002)
    body = surface.inside & ~surface.collar & (surface.height > shirt.INNER_HEIGHT)
    assert np.median(surface.height[body]) < 0.01
    position, theta = shirt.good_grasp(params, surface)
    u, v, z = kinect.project(position)
    u0, v0, u1, v1 = true_collar_box(params, surface)
    assert u0 <= u < u1 and v0 <= v < v1
    assert u > 0.5 * (u0 + u1)  # the upper centre: the back of the neck, towards +x / +u
    top = shirt.surface_height(surface, shirt.NECK_AXES[0] + 0.15 * shirt.COLLAR_WIDTH[0], 0.0)
    assert position[2] == pytest.approx(0.22 + top - shirt.GRASP_DEPTH, abs=1e-9)
    assert -math.pi / 2 <= theta < math.pi / 2 and theta == pytest.approx(params.yaw)


def test_placement_and_wrinkles_come_from_the_seed() -> None:
    a, sa = _shirt(1, 2)
    b, sb = _shirt(1, 2)
    c, sc = _shirt(2, 2)
    assert a == b and np.array_equal(sa.height, sb.height)
    assert (a.x, a.y, a.yaw, a.scale) != (c.x, c.y, c.yaw, c.scale)
    assert not np.array_equal(sa.height, sc.height)
    assert 0.95 <= a.scale <= 1.05 and abs(a.yaw) <= 0.15


def test_shirt_stays_in_the_kinect_view() -> None:
    for seed in range(10):
        params, surface = _shirt(seed, 1 + seed % 2)
        x, y = np.meshgrid(surface.xs, surface.ys)
        inside = surface.inside
        uvz = kinect.project(shirt.shirt_to_world(params, x[inside], y[inside], surface.height[inside]))
        assert uvz[:, 0].min() > 0 and uvz[:, 0].max() < kinect.WIDTH
        assert uvz[:, 1].min() > 0 and uvz[:, 1].max() < kinect.HEIGHT


def test_collar_box_contains_the_true_collar_in_most_trials() -> None:
    truths = [true_collar_box(*_shirt(seed, 1 + seed % 2)) for seed in range(40)]
    contains, off = 0, 0
    draws = 2000
    for k in range(draws):
        truth = truths[k % len(truths)]
        box, confidence, is_off = detect_collar(seeded_rng(k, 1), truth)
        off += is_off
        inside = box[0] <= truth[0] and box[1] <= truth[1] and box[2] >= truth[2] and box[3] >= truth[3]
        contains += inside
        assert 0.0 < confidence < 1.0
        if is_off:
            assert not inside
    assert contains >= 0.85 * draws
    # Binomial: the off rate is OFF_RATE within four standard deviations.
    assert abs(off / draws - OFF_RATE) < 4 * math.sqrt(OFF_RATE * (1 - OFF_RATE) / draws)
