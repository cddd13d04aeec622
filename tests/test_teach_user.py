"""The simulated teacher: errors from perception figures, larger on a one-button collar, per-user habits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from producers import teach_user
from producers.scenes import shirt
from schemas.conventions.rng import seeded_rng
from schemas.conventions.rotations import wrap_half_turn


def test_the_depth_error_is_the_stereo_threshold_at_the_viewing_distance() -> None:
    # d^2 * eta / I with 60 arcsec and 63 mm at 0.8 m: about 3 mm.
    assert teach_user.DEPTH_SIGMA_M == pytest.approx(0.64 * math.radians(1 / 60) / 0.063)
    assert 0.0028 < teach_user.DEPTH_SIGMA_M < 0.0031


def _label_errors(buttons: int) -> tuple[list[float], list[float]]:
    """Over five seeds, the distance (m) and yaw difference (rad) from the good grasp to the user's aim."""
    distances, turns = [], []
    for seed in range(5):
        user = teach_user.sample_user(seeded_rng(seed, 99))
        for trial in range(5):
            params = shirt.sample_shirt(seeded_rng(seed, trial, 0), buttons)
            surface = shirt.shirt_surface(params)
            good, theta = shirt.good_grasp(params, surface)
            aim, aim_theta = teach_user.perceive(seeded_rng(seed, trial, 2), user, params, surface)
            distances.append(float(np.linalg.norm(aim - good)))
            turns.append(abs(wrap_half_turn(aim_theta - theta)))
    return distances, turns


def test_a_one_button_collar_is_harder_to_read_than_a_two_button_one() -> None:
    one, two = _label_errors(1), _label_errors(2)
    # Two buttons: a few millimetres (bisection, stereo depth, the user's own idea of the point).
    assert 0.002 < np.mean(two[0]) < 0.008 and np.mean(two[1]) < 0.1
    # One button: the tips fall open unevenly, so the middle the user judges moves off the collar's back.
    assert np.mean(one[0]) > 1.3 * np.mean(two[0])
    assert np.mean(one[1]) > np.mean(two[1])


def test_users_differ_in_their_habits() -> None:
    users = [teach_user.sample_user(seeded_rng(k, 99)) for k in range(30)]
    for field in ("radial_m", "depth_m", "bias_theta", "care", "speed"):
        assert np.std([getattr(u, field) for u in users]) > 0
    assert all(0.7 <= u.care <= 1.4 for u in users)
    params = shirt.sample_shirt(seeded_rng(3, 0, 0), 2)
    surface = shirt.shirt_surface(params)
    careful, careless = (teach_user.UserTraits(0.0, 0.0, 0.0, care, 1.0, 0.5) for care in (1.4, 0.7))
    good, _ = shirt.good_grasp(params, surface)

    def scatter(user: teach_user.UserTraits) -> float:
        aims = [teach_user.perceive(np.random.default_rng(k), user, params, surface)[0] for k in range(60)]
        return float(np.mean([np.linalg.norm(a - good) for a in aims]))

    assert scatter(careless) > 1.5 * scatter(careful)
