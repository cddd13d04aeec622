"""The simulated user of the teach experiment: corrects the robot's proposal by Leap teleoperation.

The teleoperation consumer maps the hand to the gripper as
``gripper = proposal + 0.5 * world(hand - hand_at_first_frame)`` and
``theta = proposal theta + (hand_yaw - hand_yaw_at_first_frame)`` (paper Sec. 2.1: hand motion
scaled down by 2), and the key tap closes the gripper there. So the user, starting with the
gripper at the proposal, aims for where they see the good grasp (``perceive``), reaches there with
a minimum-jerk primary movement and a small corrective one, holds still, and taps with the index
finger. Their hand trembles (8-12 Hz) all along; the Leap adds its own noise (``producers.leap``).

Nothing here comes from the paper's result tables. The user's errors follow from what a person
standing at the table can see (figures cited at each constant): the middle of the collar judged
between its two tips, depth from stereo vision at the viewing distance, the band's direction at
the point they chose. Each user has habits: their own idea of the point and the depth, and care.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from schemas.conventions.rotations import wrap_half_turn

from .hand import POSTURE_TREMOR_MM, Segment, trajectory, tremor
from .leap import HandMotion, sample_times, world_to_leap
from .scenes.shirt import GRASP_DEPTH, ShirtParams, ShirtSurface, collar_grasp

SCALE = 0.5
"""Gripper displacement per hand displacement (paper Sec. 2.1: scaled down by 2)."""
VIEW_DISTANCE_M = 0.8
"""The user's eyes to the collar: standing at the table's -y side, looking down at the gripper."""
VIEW_ELEVATION = math.radians(50.0)
"""The line of sight's angle below the horizontal."""
STEREO_ACUITY_RAD = math.radians(60.0 / 3600.0)
"""Stereoacuity, 60 arcsec: the coarse end of a normal adult's 20-60 arcsec (clinical Randot/Titmus tests)."""
EYE_SEPARATION_M = 0.063
"""Interpupillary distance, mean adult (Dodgson 2004, "Variation and extrema of human interpupillary distance")."""
DEPTH_SIGMA_M = VIEW_DISTANCE_M**2 * STEREO_ACUITY_RAD / EYE_SEPARATION_M
"""Depth judged along the line of sight, from the stereo threshold: d^2 eta / I, about 3 mm at 0.8 m."""
BISECTION_SHARE = 0.02
"""Judging the middle between the collar's tips scatters by about 2% of the span (line bisection is
precise to about 1-3% of the line's length); this is our reading, the paper gives none."""
ORIENTATION_SIGMA_RAD = math.radians(3.0)
"""Setting the gripper across the band: orientation discrimination is 1-2 degrees for long lines, more
for oblique and short curved ones (the oblique effect, Appelle 1972); we take 3 degrees."""
TAP_DEPTH_MM = 25.0
TAP_DURATION = 0.25


@dataclass(frozen=True)
class UserTraits:
    """What stays the same for one user over a session: their habits."""

    radial_m: float
    """Their own idea of where on the band the upper centre is: further out (+) or in, m."""
    depth_m: float
    """Their own idea of "just deep enough": deeper (+) or shallower than the good grasp, m."""
    bias_theta: float
    """Their habitual turn of the wrist, rad."""
    care: float
    """How carefully they look and move (1 = average): their perception errors scale with 1 / care,
    their movement times with care ** 0.5."""
    speed: float
    """Movement time factor (1 = average)."""
    tremor_mm: float


def sample_user(rng: np.random.Generator) -> UserTraits:
    """A user: their own idea of the point and the depth (a few mm), their care, speed and tremor."""
    care = float(rng.uniform(0.7, 1.4))
    return UserTraits(radial_m=float(rng.normal(0.0, 0.002)), depth_m=float(rng.normal(0.0, 0.0015)),
                      bias_theta=float(rng.normal(0.0, 0.02)), care=care,
                      speed=float(rng.uniform(0.8, 1.25) * care**0.5),
                      tremor_mm=float(POSTURE_TREMOR_MM * rng.uniform(0.6, 1.4)))


def perceive(rng: np.random.Generator, user: UserTraits, params: ShirtParams,
             surface: ShirtSurface) -> tuple[np.ndarray, float]:
    """Where the user sees the good grasp: world position and gripper yaw they aim for.

    The upper centre is judged as the middle between the collar's two tips (so a collar fallen open
    unevenly moves it), with bisection scatter; the point is then misjudged in depth along the line of
    sight (from the user at -y, ``VIEW_ELEVATION`` down); the gripper is set across the band at the
    chosen point, with orientation scatter. A careless user scatters more (``care``).
    """
    collar = params.collar
    sloppy = 1.0 / user.care
    across = 2.0 * (collar.neck[1] + collar.width[0])
    phi = 0.5 * (collar.tips[0] - collar.tips[1])
    phi += float(rng.normal(0.0, sloppy * BISECTION_SHARE * across)) / collar.neck[1]
    position, theta = collar_grasp(params, surface, phi, user.radial_m, depth=GRASP_DEPTH + user.depth_m)
    sight = np.array([0.0, math.cos(VIEW_ELEVATION), -math.sin(VIEW_ELEVATION)])
    position = position + float(rng.normal(0.0, sloppy * DEPTH_SIGMA_M)) * sight
    theta = theta + user.bias_theta + float(rng.normal(0.0, sloppy * ORIENTATION_SIGMA_RAD))
    return position, wrap_half_turn(theta)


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
    params: ShirtParams, surface: ShirtSurface,
) -> Correction:
    """The user's hand from ``start`` (s) moving the gripper from the proposal to their aim, then tapping."""
    aim, aim_theta = perceive(rng, user, params, surface)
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
