"""The Leap Motion controller: irregular ~110 Hz sampling, positional noise, hand frames and taps.

Leap frame "leap": millimetres, origin at the device centre, y up, z towards the user. Its pose in
the world (published once per trial on ``topics.LEAP_POSE``) maps a displacement (lx, ly, lz) mm
to (lx, -lz, ly) / 1000 m: the user stands at the world -y side facing +y.

Figures (sensor-facts.md): static positional deviation below 0.2 mm, dynamic about 1.2 mm
(Weichert et al. 2013, Sensors 13(5)); static standard deviation below 0.5 mm, worse with
distance, accuracy dropping above ~250 mm over the device; irregular sampling interval (Guna et
al. 2014, Sensors 14(2)); nominal frame rate ~100-120 Hz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from schemas import FrameTransform, Header, LeapFrame, LeapGesture, Vector3
from schemas.conventions.transforms import frame_transform

FRAME_ID = "leap"
RATE_HZ = 110.0
"""Mean frame rate (nominal 100-120 Hz, Guna et al. 2014)."""
INTERVAL_SPREAD = 0.15
"""Relative spread (lognormal sigma) of the sampling interval (Guna et al. 2014: irregular)."""
SKIP_RATE = 0.02
"""Share of frames after which one frame is missing (the interval doubles)."""
STATIC_SIGMA_MM = 0.2
"""Per-axis position noise of a still hand (Weichert et al. 2013: below 0.2 mm)."""
DYNAMIC_SIGMA_MM = 1.2
"""Per-axis position noise of a moving hand (Weichert et al. 2013: about 1.2 mm)."""
DYNAMIC_SPEED_MM_S = 200.0
"""Hand speed at which the noise reaches the dynamic figure."""
ACCURATE_HEIGHT_MM = 250.0
"""Above this height over the device the noise grows (Guna et al. 2014)."""
DIRECTION_SIGMA_RAD = 0.004
"""Angular noise of the palm direction and normal."""
LEAP_POSITION = (0.0, -0.7, 0.75)
"""The device on the user's desk, world m."""
ROTATION = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Leap -> world rotation: world = (lx, -lz, ly)."""

FINGER_OFFSETS_MM = np.array([
    (40.0, -55.0, 15.0), (90.0, -22.0, 5.0), (98.0, 0.0, 5.0), (92.0, 20.0, 5.0), (78.0, 38.0, 8.0),
])
"""Thumb ... pinky tips relative to the palm of a relaxed right hand: (forward, right, down) mm."""
INDEX = 1


def leap_pose(header: Header) -> FrameTransform:
    """The world -> leap FrameTransform."""
    return frame_transform(header, "world", FRAME_ID, LEAP_POSITION, ROTATION)


def world_to_leap(displacement_m: np.ndarray) -> np.ndarray:
    """A world displacement (m) as a Leap displacement (mm): the inverse of (lx, -lz, ly) / 1000."""
    return 1000.0 * (np.asarray(displacement_m, dtype=float) @ ROTATION)


def sample_times(rng: np.random.Generator, start: float, duration: float) -> np.ndarray:
    """Frame times (s) from ``start`` over ``duration``: irregular intervals, a few skipped frames."""
    n = int(duration * RATE_HZ * 1.3) + 8
    intervals = rng.lognormal(np.log(1.0 / RATE_HZ) - 0.5 * INTERVAL_SPREAD**2, INTERVAL_SPREAD, n)
    intervals *= np.where(rng.random(n) < SKIP_RATE, 2.0, 1.0)
    times = start + np.concatenate([[0.0], np.cumsum(intervals)])
    return times[times <= start + duration]


@dataclass(frozen=True)
class HandMotion:
    """The true hand over a trial, in the Leap frame, at the sensor's frame times."""

    times: np.ndarray
    """(N,) s."""
    palm: np.ndarray
    """(N, 3) palm centre, mm."""
    yaw: np.ndarray
    """(N,) world yaw of the palm direction (fingers), rad."""
    pitch: float
    """Fingers raised above the horizontal, rad."""
    tap: np.ndarray
    """(N,) index fingertip flexion towards the palm normal, mm."""


def hand_axes(yaw: np.ndarray, pitch: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward (palm direction), right, and palm normal (down) unit vectors in the Leap frame, (N, 3) each."""
    cp, sp = np.cos(pitch), np.sin(pitch)
    # World yaw psi: the world direction (cos psi, sin psi) is the Leap direction (cos psi, 0, -sin psi).
    forward = np.stack([cp * np.cos(yaw), np.full_like(yaw, sp), -cp * np.sin(yaw)], axis=1)
    right = np.stack([np.sin(yaw), np.zeros_like(yaw), np.cos(yaw)], axis=1)
    normal = np.cross(forward, right)
    return forward, right, normal


def _noise_sigma(palm: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Per-frame position noise (mm): static to dynamic with speed, growing above the accurate height."""
    speed = np.linalg.norm(np.gradient(palm, times, axis=0), axis=1)
    sigma = STATIC_SIGMA_MM + (DYNAMIC_SIGMA_MM - STATIC_SIGMA_MM) * np.clip(speed / DYNAMIC_SPEED_MM_S, 0.0, 1.0)
    return sigma * (1.0 + np.clip((palm[:, 1] - ACCURATE_HEIGHT_MM) / ACCURATE_HEIGHT_MM, 0.0, None))


def _rotate(v: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    noisy = v + rng.normal(0.0, DIRECTION_SIGMA_RAD, v.shape)
    return noisy / np.linalg.norm(noisy, axis=1, keepdims=True)


def measure(motion: HandMotion, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What the Leap reports: palm (N, 3), direction (N, 3), normal (N, 3), fingertips (N, 5, 3), with noise."""
    forward, right, normal = hand_axes(motion.yaw, motion.pitch)
    offsets = FINGER_OFFSETS_MM[None, :, :]
    tips = motion.palm[:, None, :] + (offsets[..., 0:1] * forward[:, None] + offsets[..., 1:2] * right[:, None]
                                      + offsets[..., 2:3] * normal[:, None])
    tips[:, INDEX] += motion.tap[:, None] * normal
    sigma = _noise_sigma(motion.palm, motion.times)
    palm = motion.palm + sigma[:, None] * rng.standard_normal(motion.palm.shape)
    tips = tips + sigma[:, None, None] * rng.standard_normal(tips.shape)
    return palm, _rotate(forward, rng), _rotate(normal, rng), tips


def _v(p: np.ndarray) -> Vector3:
    return Vector3(float(p[0]), float(p[1]), float(p[2]))


def leap_frame(header: Header, palm: np.ndarray, direction: np.ndarray, normal: np.ndarray, tips: np.ndarray,
               grab: float, pinch: float) -> LeapFrame:
    """One measured hand frame as a LeapFrame event."""
    return LeapFrame(header=header, palm_position=_v(palm), palm_normal=_v(normal), palm_direction=_v(direction),
                     fingertips=[_v(t) for t in tips], grab_strength=grab, pinch_strength=pinch)


def key_tap(header: Header, tip: np.ndarray) -> LeapGesture:
    """The index-finger key tap the Leap recognised at ``tip`` (mm)."""
    return LeapGesture(header=header, kind="key_tap", finger=INDEX, position=_v(tip))
