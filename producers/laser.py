"""The time-of-flight laser range finder on the pan-tilt unit, ray-cast into a pybullet scene.

Model (figures: Shintani et al. 2021, Sec. 2.2 and /work/shared/sensor-facts.md):

- ~100 Hz readings of (pan, tilt, range). The paper gives the measured point "a resolution of
  approximately 5 mm for approximately 5 m ahead" from the pan and tilt angles and the beam length.
  We read it as 1 mrad in angle (``ANGLE_STEP``) and 0.1% in range, both scaling with the distance:
  about 1.3 mm either way at the scene's 1.3 m (``range_step``); Gaussian range noise of
  ``RANGE_SIGMA_STEPS`` resolution steps comes before the quantisation;
- the pan-tilt unit (``actuate``): the beam goes where the unit really points (commanded plus a
  per-trial error of ``REPEATABILITY_STEPS`` and a reading-to-reading jitter, our assumptions: the
  paper names no actuator), the reading reports those angles to the encoder step, so a point is off
  the spot by up to half a step (about 0.7 mm at 1.3 m), and the spot is off the user's aim by the
  pointing error (the other reading, the error between the beam and its encoders, is discussed in
  docs/fidelity.md);
- the beam is a thin cone (``DIVERGENCE`` half-angle) traced as a centre ray and ``SPOT_RAYS`` rays
  round its rim; when the spot straddles a silhouette edge (its rays' ranges differ by more than
  ``MIXED_GAP``), the reading is, with ``MIXED_RATE``, a mixed pixel: a range between the near and
  the far surface, i.e. an outlier behind the object towards the table or background;
- dropouts (range 0): no return within ``MAX_RANGE``, ``DROPOUT_RATE`` at random, and ``GRAZING_DROPOUT``
  where the beam meets the surface at more than ``GRAZING_DEG``.

Angles follow ``schemas.conventions.laser``: beam = ray_direction(pan, tilt) in the pan-tilt frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from schemas.conventions.laser import ray_direction

FRAME_ID = "laser"
RATE_HZ = 100.0
RANGE_RESOLUTION = 0.005
"""m at ``RESOLUTION_RANGE`` (Shintani et al. 2021, Sec. 2.2)."""
RESOLUTION_RANGE = 5.0
"""m: the range the resolution is stated for; the resolution scales with the range."""
RANGE_SIGMA_STEPS = 0.5
"""Gaussian range noise before quantisation, in resolution steps at the range."""
ANGLE_STEP = RANGE_RESOLUTION / RESOLUTION_RANGE
"""Pan and tilt step the unit reports, rad: 5 mm at 5 m (Shintani et al. 2021, Sec. 2.2), 1 mrad."""
REPEATABILITY_STEPS = 1.0
"""Standard deviation of the unit's pointing error per axis and trial, in encoder steps (our assumption)."""
JITTER_STEPS = 0.25
"""Standard deviation of the pointing error from reading to reading, in encoder steps (our assumption)."""
MAX_RANGE = 6.0
DIVERGENCE = 0.0015
"""Beam half-angle, rad: a spot of about 4 mm across at 1.3 m."""
SPOT_RAYS = 6
MIXED_GAP = 0.02
"""Range spread over the spot above which it straddles an edge, m."""
MIXED_RATE = 0.6
"""Chance that a straddling spot returns a mixed range."""
DROPOUT_RATE = 0.01
GRAZING_DEG = 80.0
GRAZING_DROPOUT = 0.5


@dataclass(frozen=True)
class Readings:
    """What the sensor reports for a batch of beams, and how each reading came about."""

    range_m: np.ndarray
    """Reported ranges, m (0 = dropout)."""
    true_range: np.ndarray
    """Range of the centre ray's hit, m (0 = no hit)."""
    straddling: np.ndarray
    """The spot straddled a silhouette edge."""
    mixed: np.ndarray
    """The reading is a mixed pixel."""


def _rim_directions(directions: np.ndarray) -> np.ndarray:
    """The spot's rim rays round each beam (N, SPOT_RAYS, 3), in the same frame."""
    up = np.where(np.abs(directions[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(directions, up)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(directions, e1)
    angles = 2 * np.pi * np.arange(SPOT_RAYS) / SPOT_RAYS
    rim = (directions[:, None, :] + DIVERGENCE * (np.cos(angles)[None, :, None] * e1[:, None, :]
                                                  + np.sin(angles)[None, :, None] * e2[:, None, :]))
    return rim / np.linalg.norm(rim, axis=2, keepdims=True)


def _cast(client_id: int, origin: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ranges (0 = no hit) and hit normals of rays from ``origin`` (world), in batches pybullet accepts."""
    ranges = np.zeros(len(directions))
    normals = np.zeros((len(directions), 3))
    batch = 8192
    for i in range(0, len(directions), batch):
        d = directions[i:i + batch]
        starts = np.broadcast_to(origin, d.shape)
        hits = pb.rayTestBatch(starts.tolist(), (origin + MAX_RANGE * d).tolist(), physicsClientId=client_id)
        hit = np.array([h[0] >= 0 for h in hits])
        ranges[i:i + len(d)] = np.where(hit, np.array([h[2] for h in hits]) * MAX_RANGE, 0.0)
        normals[i:i + len(d)] = np.where(hit[:, None], np.array([h[4] for h in hits]), 0.0)
    return ranges, normals


def read(client_id: int, origin: np.ndarray, rotation: np.ndarray, pan: np.ndarray, tilt: np.ndarray,
         rng: np.random.Generator) -> Readings:
    """Readings of beams at (pan, tilt) from a pan-tilt unit at ``origin`` with frame ``rotation`` (world)."""
    beams = ray_direction(pan, tilt) @ rotation.T
    rim = _rim_directions(beams)
    rays = np.concatenate([beams[:, None, :], rim], axis=1).reshape(-1, 3)
    ranges, normals = _cast(client_id, np.asarray(origin, dtype=float), rays)
    ranges = ranges.reshape(len(beams), SPOT_RAYS + 1)
    centre = ranges[:, 0]
    normal = normals.reshape(len(beams), SPOT_RAYS + 1, 3)[:, 0]
    hit = ranges > 0
    far = np.where(hit, ranges, MAX_RANGE)
    near_r, far_r = far.min(axis=1), far.max(axis=1)
    straddling = (centre > 0) & (far_r - near_r > MIXED_GAP)
    mixed = straddling & (rng.random(len(beams)) < MIXED_RATE)
    blend = near_r + rng.random(len(beams)) * (far_r - near_r)
    step = range_step(np.where(hit[:, 0], centre, MAX_RANGE))
    measured = np.where(mixed, blend, centre) + RANGE_SIGMA_STEPS * step * rng.standard_normal(len(beams))
    measured = np.round(measured / step) * step
    incidence = np.degrees(np.arccos(np.clip(np.abs(np.einsum("ij,ij->i", normal, beams)), 0.0, 1.0)))
    lost = (centre <= 0) | (measured >= MAX_RANGE) | (rng.random(len(beams)) < DROPOUT_RATE)
    lost |= (incidence > GRAZING_DEG) & (rng.random(len(beams)) < GRAZING_DROPOUT)
    return Readings(range_m=np.where(lost, 0.0, measured), true_range=centre, straddling=straddling,
                    mixed=mixed & ~lost)


def sample_times(start: float, duration: float) -> np.ndarray:
    """Reading times (s) at the sensor's rate over ``duration`` from ``start``."""
    return start + np.arange(int(math.floor(duration * RATE_HZ)) + 1) / RATE_HZ


def range_step(range_m: np.ndarray) -> np.ndarray:
    """The range resolution at ``range_m``, m: ``RANGE_RESOLUTION`` at ``RESOLUTION_RANGE``, in proportion."""
    return RANGE_RESOLUTION * np.asarray(range_m, dtype=float) / RESOLUTION_RANGE


def actuate(rng: np.random.Generator, pan: np.ndarray,
            tilt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Commanded angles (rad) -> where the unit points (the beam) and what its encoders report.

    Returns (actual pan, actual tilt, reported pan, reported tilt): actual = commanded + a per-trial
    error (``REPEATABILITY_STEPS``) + reading-to-reading jitter; reported = actual to the encoder step.
    """
    offset = rng.normal(0.0, REPEATABILITY_STEPS * ANGLE_STEP, 2)
    jitter = rng.normal(0.0, JITTER_STEPS * ANGLE_STEP, (2, len(pan)))
    actual_pan, actual_tilt = pan + offset[0] + jitter[0], tilt + offset[1] + jitter[1]
    return (actual_pan, actual_tilt, np.round(actual_pan / ANGLE_STEP) * ANGLE_STEP,
            np.round(actual_tilt / ANGLE_STEP) * ANGLE_STEP)
