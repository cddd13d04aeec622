"""The human hand: minimum-jerk reaches and physiological tremor, vectorised over time.

- Point-to-point reaches follow s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / T
  (Flash & Hogan 1985, "The coordination of arm movements").
- Physiological tremor is a narrow-band oscillation at 8-12 Hz, sub-millimetre at rest and larger
  when holding a posture (sensor-facts.md, "The human hand").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

TREMOR_BAND_HZ = (8.0, 12.0)
REST_TREMOR_MM = 0.3
"""RMS tremor per axis of a hand at rest, mm."""
POSTURE_TREMOR_MM = 0.7
"""RMS tremor per axis of a hand held up in the air (posture), mm."""


def min_jerk(tau: np.ndarray) -> np.ndarray:
    """The minimum-jerk progress s(tau) in [0, 1] for tau clipped to [0, 1]."""
    t = np.clip(tau, 0.0, 1.0)
    return t**3 * (10.0 - 15.0 * t + 6.0 * t * t)


@dataclass(frozen=True)
class Segment:
    """One minimum-jerk movement from ``start`` to ``end`` (any dimension), at ``t0`` over ``duration`` s."""

    t0: float
    duration: float
    start: np.ndarray
    end: np.ndarray


def trajectory(times: np.ndarray, origin: np.ndarray, segments: Sequence[Segment]) -> np.ndarray:
    """Position at ``times`` (N,) of a hand at ``origin`` that makes the movements in turn, shape (N, D).

    Each segment adds its displacement ``end - start`` with a minimum-jerk profile, so a
    correction that starts before the previous movement ends blends into it (Flash & Hogan).
    """
    pos = np.broadcast_to(np.asarray(origin, dtype=float), (len(times), len(origin))).copy()
    for seg in segments:
        s = min_jerk((times - seg.t0) / seg.duration)
        pos += s[:, None] * (np.asarray(seg.end, dtype=float) - np.asarray(seg.start, dtype=float))[None, :]
    return pos


def tremor(rng: np.random.Generator, times: np.ndarray, rms_mm: float, axes: int = 3,
           components: int = 6) -> np.ndarray:
    """Narrow-band tremor at ``times`` (N,), shape (N, axes), mm, each axis with RMS ``rms_mm``.

    A person's tremor has a centre frequency in the 8-12 Hz band; it is a sum of sinusoids spread
    round it with random phases and a slow amplitude modulation.
    """
    lo, hi = TREMOR_BAND_HZ
    centre = rng.uniform(lo + 0.5, hi - 0.5)
    freqs = np.clip(rng.normal(centre, 0.6, (axes, components)), lo, hi)
    phases = rng.uniform(0.0, 2 * np.pi, (axes, components))
    weights = rng.uniform(0.5, 1.0, (axes, components))
    waves = np.sin(2 * np.pi * freqs[None] * times[:, None, None] + phases[None])
    signal = (waves * weights[None]).sum(axis=2)
    signal *= rms_mm / np.sqrt(0.5 * (weights**2).sum(axis=1))[None, :]
    envelope = 1.0 + 0.25 * np.sin(2 * np.pi * rng.uniform(0.2, 0.5) * times + rng.uniform(0.0, 2 * np.pi))
    return signal * envelope[:, None]
