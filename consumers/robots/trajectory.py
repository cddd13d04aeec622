"""Joint trajectories as commands: sampled by the planners, followed by the robots (one definition for both).

A planner samples its motion at ``rate_hz`` into ``JointTrajectoryPoint``s (positions, velocities, accelerations,
time from the trajectory's start); a robot follows them from where its joints are when the trajectory starts,
interpolating linearly between points (the first point is reached from the start position).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from schemas import JointTrajectoryPoint

from .arm import min_jerk_rates


def min_jerk_points(path: Sequence[np.ndarray], duration_s: float, rate_hz: float) -> list[JointTrajectoryPoint]:
    """Points along the polyline ``path`` (its first entry the start) with one minimum-jerk progress over
    ``duration_s``, sampled every 1/``rate_hz`` s after the start and at the end."""
    knots = np.vstack([np.asarray(q, dtype=float) for q in path])
    legs = len(knots) - 1
    steps = max(1, round(duration_s * rate_hz))
    seconds = steps / rate_hz
    progress, rate, acceleration = (np.asarray(v) for v in min_jerk_rates(np.arange(1, steps + 1) / steps))
    s = progress * legs
    i = np.minimum(s.astype(int), legs - 1)
    leg = np.diff(knots, axis=0)[i]
    positions = knots[i] + (s - i)[:, None] * leg
    velocities = leg * (rate * legs / seconds)[:, None]
    accelerations = leg * (acceleration * legs / seconds**2)[:, None]
    return [JointTrajectoryPoint(positions=p.tolist(), velocities=v.tolist(), accelerations=a.tolist(),
                                 time_from_start_ns=round(k * 1e9 / rate_hz))
            for k, (p, v, a) in enumerate(zip(positions, velocities, accelerations), start=1)]


def constant_velocity_point(start: np.ndarray, goal: np.ndarray, duration_s: float) -> JointTrajectoryPoint:
    """One point: ``goal`` reached from ``start`` at constant velocity in ``duration_s``."""
    return JointTrajectoryPoint(positions=np.asarray(goal, float).tolist(),
                                velocities=((np.asarray(goal) - start) / duration_s).tolist(),
                                accelerations=[0.0] * len(goal), time_from_start_ns=round(duration_s * 1e9))


class Standing:
    """Joints standing still at ``q``: the path of a robot with no trajectory to follow."""

    def __init__(self, q: np.ndarray):
        self.goal = np.asarray(q, dtype=float)

    def at(self, elapsed_ns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rest = np.zeros_like(self.goal)
        return self.goal, rest, rest


class FollowedTrajectory:
    """A trajectory as a robot follows it: from ``start`` (its joints when it begins) through its points."""

    def __init__(self, start: np.ndarray, points: Sequence[JointTrajectoryPoint]):
        first = points[0]
        self.times = np.array([0, *(p.time_from_start_ns for p in points)], dtype=np.int64)
        self.positions = np.vstack([start, *(p.positions for p in points)])
        self.velocities = np.vstack([first.velocities, *(p.velocities for p in points)])
        self.accelerations = np.vstack([first.accelerations, *(p.accelerations for p in points)])

    @property
    def duration_ns(self) -> int:
        return int(self.times[-1])

    @property
    def goal(self) -> np.ndarray:
        return self.positions[-1]

    def at(self, elapsed_ns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations ``elapsed_ns`` after the start; at rest at the goal after the end."""
        if elapsed_ns >= self.times[-1]:
            rest = np.zeros_like(self.goal)
            return self.goal, rest, rest
        k = int(np.searchsorted(self.times, max(0, elapsed_ns), side="right")) - 1
        f = (max(0, elapsed_ns) - self.times[k]) / (self.times[k + 1] - self.times[k])
        return tuple(a[k] + f * (a[k + 1] - a[k]) for a in (self.positions, self.velocities, self.accelerations))


def trajectory_problem(joint_names: Sequence[str], points: Sequence[JointTrajectoryPoint], expected: Sequence[str],
                       lower: np.ndarray, upper: np.ndarray, joints: np.ndarray, max_jump: float) -> str:
    """Why a robot cannot follow a trajectory ('' when it can): wrong joints, no points, values not finite,
    times not increasing, positions beyond the joint limits, a first point more than ``max_jump`` from the
    ``joints`` the robot is at."""
    if list(joint_names) != list(expected):
        return f"joints {list(joint_names)} are not the arm's {list(expected)}"
    if not points:
        return "the trajectory has no points"
    n = len(expected)
    if any(len(p.positions) != n or len(p.velocities) != n or len(p.accelerations) != n for p in points):
        return f"a point does not have {n} positions, velocities and accelerations"
    values = np.array([[*p.positions, *p.velocities, *p.accelerations] for p in points], dtype=float)
    if not np.all(np.isfinite(values)):
        return "the trajectory holds values that are not finite"
    times = np.array([p.time_from_start_ns for p in points])
    if times[0] <= 0 or np.any(np.diff(times) <= 0) or times[-1] > 600 * 10**9:
        return "point times must increase from above 0 and stay within 600 s"
    positions = values[:, :n]
    beyond = (positions < lower - 1e-6) | (positions > upper + 1e-6)
    if np.any(beyond):
        j = int(np.nonzero(beyond.any(axis=0))[0][0])
        return f"joint {expected[j]} goes beyond its limits [{lower[j]:.3f}, {upper[j]:.3f}] rad"
    jump = float(np.max(np.abs(positions[0] - joints)))
    if jump > max_jump:
        return f"the first point is {jump:.2f} rad from the joints (at most {max_jump} rad)"
    return ""
