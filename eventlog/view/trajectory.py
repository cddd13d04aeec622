"""A path drawn as one line strip per trial, for streams too dense to redraw at every point."""

from __future__ import annotations

import numpy as np
import rerun as rr

from eventlog.view.scene import Scene


class Trajectory:
    """The points of the trial in progress, drawn as one strip when the trial changes or at the end.

    A trial's strip is logged at the stamp of its first point, so it is on screen for the whole trial.
    """

    def __init__(self, entity: str, color: tuple[int, int, int]):
        self.entity, self.color = entity, color
        self.trial: int | None = None
        self.start_ns = 0
        self.points: list[tuple[float, float, float]] = []

    def add(self, scene: Scene, position: tuple[float, float, float]) -> None:
        """A point at the scene's current time and trial."""
        if self.points and scene.trial != self.trial:
            self.draw(scene)
        if not self.points:
            self.trial, self.start_ns = scene.trial, scene.stamp_ns
        self.points.append(position)

    def draw(self, scene: Scene) -> None:
        """Log the strip gathered so far at its start, then go back to the current time; the trial's strip is
        complete."""
        self.flush(scene)
        self.points = []

    def flush(self, scene: Scene) -> None:
        """Log the strip gathered so far at its start (a later, longer one at the same time replaces it)."""
        if not self.points:
            return
        now, trial = scene.stamp_ns, scene.trial
        scene.at(self.start_ns, self.trial)
        scene.log(self.entity, rr.LineStrips3D([np.asarray(self.points, dtype=np.float32)], colors=self.color,
                                               radii=0.002))
        scene.at(now, trial)
