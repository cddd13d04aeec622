"""A joint motion on the simulated clock: where the joints are, how fast they move and accelerate."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm import min_jerk_rates


@dataclass(frozen=True)
class JointPath:
    """From ``start`` to ``goal`` over ``duration_ns`` from ``t0_ns``: a minimum-jerk profile when ``smooth``,
    else at constant velocity; at ``start`` before ``t0_ns`` and at ``goal`` from the end on, at rest."""

    start: np.ndarray
    goal: np.ndarray
    t0_ns: int
    duration_ns: int
    smooth: bool

    @classmethod
    def hold(cls, q: np.ndarray, t0_ns: int) -> JointPath:
        """Standing still at ``q``."""
        return cls(q, q, t0_ns, 0, False)

    def at(self, t_ns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint positions, velocities (/s) and accelerations (/s^2) at ``t_ns``."""
        elapsed = t_ns - self.t0_ns
        if self.duration_ns <= 0 or elapsed >= self.duration_ns or elapsed <= 0:
            at_rest = np.zeros_like(self.goal)
            return (self.start if elapsed <= 0 < self.duration_ns else self.goal), at_rest, at_rest
        tau, seconds, delta = elapsed / self.duration_ns, self.duration_ns * 1e-9, self.goal - self.start
        if not self.smooth:
            return self.start + tau * delta, delta / seconds, np.zeros_like(delta)
        s, ds, dds = min_jerk_rates(tau)
        return self.start + s * delta, (ds / seconds) * delta, (dds / seconds**2) * delta
