"""The simulated hand and Leap Motion: minimum jerk, tremor spectrum, sampling, teleoperation mapping."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import periodogram

from producers import leap
from producers.hand import min_jerk, tremor
from producers.scenes import shirt
from producers.teach_user import SCALE, Correction, plan_correction, sample_user
from schemas import Header
from schemas.conventions.rng import seeded_rng

PROPOSAL = np.array([0.28, 0.03, 0.235])


def _correction(seed: int) -> tuple[Correction, np.ndarray]:
    """A user correcting the proposal on a two-button shirt of ``seed``, and that shirt's good grasp."""
    user = sample_user(seeded_rng(seed, 0))
    params = shirt.sample_shirt(seeded_rng(seed, 2), 2)
    surface = shirt.shirt_surface(params)
    good, _ = shirt.good_grasp(params, surface)
    return plan_correction(seeded_rng(seed, 1), user, 10.0, PROPOSAL, 0.3, params, surface), good


def test_minimum_jerk_profile() -> None:
    tau = np.linspace(0.0, 1.0, 1001)
    s = min_jerk(tau)
    assert s[0] == 0.0 and s[-1] == 1.0 and s[500] == pytest.approx(0.5)
    velocity = np.gradient(s, tau)
    assert abs(velocity[0]) < 1e-3 and abs(velocity[-1]) < 1e-3
    assert velocity.max() == pytest.approx(1.875, abs=1e-3)  # the bell peak of Flash & Hogan
    assert np.all(np.diff(s) >= 0)


def test_sampling_is_irregular_around_110_hz() -> None:
    times = leap.sample_times(np.random.default_rng(0), 0.0, 20.0)
    intervals = np.diff(times)
    assert 100.0 < 1.0 / np.median(intervals) < 120.0
    assert intervals.std() / intervals.mean() > 0.1
    assert np.all(intervals > 0)


def test_tremor_spectrum_peaks_between_8_and_12_hz() -> None:
    for seed in range(3):
        correction, _ = _correction(seed)
        motion = correction.motion
        palm, _, _, _ = leap.measure(motion, seeded_rng(seed, 2))
        # The hold before the tap: the hand is still but for tremor and sensor noise.
        hold = (motion.times > correction.tap_time - 0.9) & (motion.times < correction.tap_time - 0.15)
        t, p = motion.times[hold], palm[hold]
        grid = np.arange(t[0], t[-1], 1.0 / 110.0)
        for axis in range(3):
            signal = np.interp(grid, t, p[:, axis])
            signal = signal - np.polyval(np.polyfit(grid, signal, 2), grid)
            f, power = periodogram(signal, fs=110.0)
            assert 7.0 <= f[np.argmax(power)] <= 13.0
            assert 0.1 < signal.std() < 3.0  # sub-millimetre to millimetre


def test_tremor_amplitude_and_band() -> None:
    times = np.arange(0.0, 8.0, 1.0 / 200.0)
    shake = tremor(np.random.default_rng(4), times, 0.5)
    assert shake.std(axis=0) == pytest.approx([0.5, 0.5, 0.5], rel=0.2)
    f, power = periodogram(shake[:, 0], fs=200.0)
    assert power[(f >= 8) & (f <= 12)].sum() > 0.95 * power.sum()


def test_teleoperation_of_the_simulated_hand_ends_at_the_users_aim() -> None:
    """The consumer's mapping, applied to the measured frames, puts the gripper where the user aimed."""
    rotation = leap.ROTATION
    tf = leap.leap_pose(Header(seq=0, stamp_ns=0))
    assert (tf.parent_frame_id, tf.child_frame_id) == ("world", "leap")
    for seed in range(4):
        correction, good = _correction(seed)
        palm, direction, _, tips = leap.measure(correction.motion, seeded_rng(seed, 3))
        at_tap = int(np.searchsorted(correction.motion.times, correction.tap_time))
        gripper = PROPOSAL + SCALE * rotation @ (palm[at_tap] - palm[0]) / 1000.0
        world_dir = direction @ rotation.T
        yaw = np.arctan2(world_dir[:, 1], world_dir[:, 0])
        theta = 0.3 + (yaw[at_tap] - yaw[0])
        assert np.linalg.norm(gripper - correction.aim_position) < 0.004
        assert abs((theta - correction.aim_theta + math.pi / 2) % math.pi - math.pi / 2) < 0.03
        # The user's aim is a few mm to about 1 cm from the good grasp.
        assert np.linalg.norm(correction.aim_position - good) < 0.02
        # The index finger taps: its tip dips below the other fingers' line at the tap.
        dip = tips[:, leap.INDEX, 1] - palm[:, 1]
        assert dip[at_tap] < dip[0] - 15.0


def test_hand_stays_over_the_device_in_the_leap_frame() -> None:
    correction, _ = _correction(7)
    palm = correction.motion.palm
    assert np.all(palm[:, 1] > 80.0) and np.all(palm[:, 1] < 400.0)
    forward, right, normal = leap.hand_axes(np.array([math.pi / 2]), 0.0)
    assert np.allclose(forward, [[0, 0, -1]]) and np.allclose(right, [[1, 0, 0]]) and np.allclose(normal, [[0, -1, 0]])
