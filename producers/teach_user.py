"""The simulated user of the teach experiment: corrects the robot's proposal by Leap teleoperation.

The teleoperation consumer maps the hand to the gripper as
``gripper = proposal + 0.5 * world(hand - hand_at_first_frame)`` and
``theta = proposal theta + (hand_yaw - hand_yaw_at_first_frame)`` (paper Sec. 2.1: hand motion
scaled down by 2), and the key tap closes the gripper there. So the user, starting with the
gripper at the proposal, aims for where they judge the good grasp to be (their own aiming error),
reaches there with a minimum-jerk primary movement and a small corrective one, holds still, and
taps with the index finger. Their hand trembles (8-12 Hz) all along.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from schemas.conventions.rotations import wrap_half_turn

from .hand import POSTURE_TREMOR_MM, Segment, trajectory, tremor
from .leap import HandMotion, sample_times, world_to_leap

SCALE = 0.5
"""Gripper displacement per hand displacement (paper Sec. 2.1: scaled down by 2)."""
AIM_SIGMA_M = (0.004, 0.004, 0.003)
"""The user's aiming error per world axis, m: a few mm up to about 1 cm."""
AIM_THETA_SIGMA = 0.12
"""The user's error in gripper yaw, rad (paper Table 2: theta differences ~0.1-0.2 rad)."""
TAP_DEPTH_MM = 25.0
TAP_DURATION = 0.25


@dataclass(frozen=True)
class UserTraits:
    """What stays the same for one user over a session."""

    bias_m: np.ndarray
    """Their systematic offset from the good grasp, world m."""
    bias_theta: float
    speed: float
    """Movement time factor (1 = average)."""
    tremor_mm: float


def sample_user(rng: np.random.Generator) -> UserTraits:
    """A user: small systematic bias, own speed and tremor."""
    return UserTraits(bias_m=rng.normal(0.0, 0.002, 3), bias_theta=float(rng.normal(0.0, 0.04)),
                      speed=float(rng.uniform(0.8, 1.25)), tremor_mm=float(POSTURE_TREMOR_MM * rng.uniform(0.6, 1.4)))


@dataclass(frozen=True)
class Correction:
    """One trial's hand motion and where the user meant the gripper to end."""

    motion: HandMotion
    tap_time: float
    """When the index tip reaches the bottom of the tap, s."""
    aim_position: np.ndarray
    """World, m."""
    aim_theta: float


def plan_correction(
    rng: np.random.Generator, user: UserTraits, start: float, proposal_position: np.ndarray, proposal_theta: float,
    good_position: np.ndarray, good_theta: float,
) -> Correction:
    """The user's hand from ``start`` (s) moving the gripper from the proposal to their aim, then tapping."""
    aim = good_position + user.bias_m + rng.normal(0.0, AIM_SIGMA_M)
    aim_theta = wrap_half_turn(good_theta + user.bias_theta + float(rng.normal(0.0, AIM_THETA_SIGMA)))
    hand_move = world_to_leap((aim - proposal_position) / SCALE)
    turn = wrap_half_turn(aim_theta - proposal_theta)
    distance = float(np.linalg.norm(hand_move)) / 1000.0

    rest = float(rng.uniform(0.3, 0.6))
    primary = user.speed * float(np.clip(0.6 + 4.0 * distance + 0.5 * abs(turn), 0.6, 2.2))
    overshoot = rng.normal(0.0, 0.06) * hand_move + rng.normal(0.0, 3.0, 3)
    correct_at = rest + 0.8 * primary
    corrective = user.speed * float(rng.uniform(0.3, 0.5))
    hold = float(rng.uniform(0.5, 0.9))
    tap_start = correct_at + corrective + hold
    duration = tap_start + TAP_DURATION + float(rng.uniform(0.2, 0.4))

    times = sample_times(rng, start, duration)
    local = times - start
    origin = np.array([rng.normal(0.0, 15.0), rng.normal(190.0, 15.0), rng.normal(0.0, 15.0), 0.0])
    origin[3] = 0.5 * math.pi + rng.normal(0.0, 0.08)
    first = np.concatenate([hand_move + overshoot, [turn + rng.normal(0.0, 0.03)]])
    final = np.concatenate([hand_move, [turn]])
    path = trajectory(local, origin, [Segment(rest, primary, np.zeros(4), first),
                                      Segment(correct_at, corrective, first, final)])
    palm = path[:, :3] + tremor(rng, local, user.tremor_mm)
    phase = np.clip((local - tap_start) / TAP_DURATION, 0.0, 1.0)
    tap = TAP_DEPTH_MM * 0.5 * (1.0 - np.cos(2 * np.pi * phase))
    motion = HandMotion(times=times, palm=palm, yaw=path[:, 3], pitch=float(rng.uniform(0.0, 0.15)), tap=tap)
    return Correction(motion=motion, tap_time=start + tap_start + 0.5 * TAP_DURATION, aim_position=aim,
                      aim_theta=aim_theta)
