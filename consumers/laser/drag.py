"""Drag -> point group: the laser spots of each button press-to-release, in the pan-tilt frame."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Literal

import msgspec
import numpy as np

from schemas import Event, LaserButton, LaserSample, TrialStart, topics
from schemas.conventions.laser import point_from_sample
from schemas.conventions.transforms import vector3
from schemas.laser import DragPoints

from ..base import Consumer, Output

LASER_FRAME = "laser"
"""The pan-tilt frame's name (schemas/conventions/laser.py)."""


@dataclass
class _OpenDrag:
    mode: Literal["right", "left"]
    start_ns: int
    readings: list[tuple[float, float, float]] = field(default_factory=list)
    samples: int = 0


class LaserDrag(Consumer):
    """Groups ``LaserSample`` readings between a ``LaserButton`` press and its release.

    Samples outside a drag are ignored; dropouts (range 0 or not finite) are counted, not kept.
    A drag still open when the next trial starts, the button is pressed again, or the stream ends
    is closed there with ``released=False``.
    """

    name = "laser.drag"
    version = "1"
    inputs = (topics.TRIAL, topics.LASER_BUTTON, topics.LASER_SAMPLE)
    outputs = {topics.LASER_DRAG: DragPoints}

    def __init__(self, params: msgspec.Struct | None = None, files: Mapping[str, bytes] | None = None) -> None:
        super().__init__(params, files)
        self._trial = 0
        self._object_id = ""
        self._drag: _OpenDrag | None = None
        self._last_ns = 0

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        self._last_ns = event.header.stamp_ns
        if isinstance(event, TrialStart):
            closed = self._close(event.header.stamp_ns, released=False)
            if event.scenario == "laser":
                self._trial, self._object_id = event.trial, event.object_id
            return closed
        if isinstance(event, LaserButton):
            closed = self._close(event.header.stamp_ns, released=not event.pressed)
            if event.pressed:
                self._drag = _OpenDrag(mode=event.mode, start_ns=event.header.stamp_ns)
            return closed
        if isinstance(event, LaserSample) and self._drag is not None:
            self._drag.samples += 1
            self._drag.readings.append((event.pan_rad, event.tilt_rad, event.range_m))
        return ()

    def finish(self) -> Iterable[Output]:
        return self._close(self._last_ns, released=False)

    def _close(self, stamp_ns: int, released: bool) -> list[Output]:
        drag, self._drag = self._drag, None
        if drag is None:
            return []
        readings = np.array(drag.readings, dtype=float).reshape(-1, 3)
        valid = np.isfinite(readings).all(axis=1) & (readings[:, 2] > 0.0)
        points = point_from_sample(readings[valid, 0], readings[valid, 1], readings[valid, 2])
        event = DragPoints(
            header=self.header(topics.LASER_DRAG, stamp_ns, LASER_FRAME),
            trial=self._trial, object_id=self._object_id, mode=drag.mode,
            points=[vector3(p) for p in points], samples=drag.samples, dropouts=int((~valid).sum()),
            start_ns=drag.start_ns, end_ns=stamp_ns, released=released,
        )
        return [(topics.LASER_DRAG, event)]
