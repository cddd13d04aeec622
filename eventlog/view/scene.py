"""The rerun recording being built: its timelines, the rows sent per entity, and per-family state.

Entity layout (the blueprint and the tests rely on it):

- ``world``: the 3D scene, z up, metres. Sensors hang under their pose: ``world/kinect``,
  ``world/leap``, ``world/laser``; robots under ``world/robots/<robot>``; ground truth under
  ``world/truth``.
- ``world/kinect/image``: the Kinect's pinhole and everything drawn in its pixels (depth, collar box,
  score map, maxima, grasps), with the pixel-space ground truth under ``world/kinect/image/truth``.
- ``plots``: time series; ``log``: text logs (one per topic shown as text); ``reports``: documents.
"""

from __future__ import annotations

from collections import Counter
from functools import cache
from typing import Any, TypeVar

import numpy as np
import rerun as rr

from eventlog.view.columns import (
    SIM_TIME,
    TRIAL,
    Columns,
    point_columns,
    scalar_columns,
    strip_columns,
    transform_columns,
)

WORLD = "world"
IMAGE = "world/kinect/image"
LEGEND = f"{IMAGE}/legend"
"""The grasp sources' colours, drawn in the image view only."""
TRUTH = "world/truth"
PLOTS = "plots"
LOG = "log"
REPORTS = "reports"

T = TypeVar("T")


LATEST_NS = 2**63 - 1
"""rerun's timelines are int64: MCAP stamps beyond (up to 2^64-1, after 2262-04-11) are shown at this one."""

class Scene:
    """A recording stream with the current simulated time and trial, and what was sent so far."""

    def __init__(self, rec: rr.RecordingStream):
        self.rec = rec
        self.stamp_ns = 0
        self.trial: int | None = None
        """The trial of the event being shown (None before the first trial)."""
        self.current_trial: int | None = None
        """The trial the latest ``TrialStart`` opened."""
        self.columns = Columns()
        self.logged: Counter[str] = Counter()
        """Timed rows sent per entity with ``log`` (clears included, static rows not)."""
        self.static: set[str] = set()
        """Entities given static data."""
        self.rows_sent: Counter[str] = Counter()
        """Batched rows sent per entity so far."""
        self._states: dict[type, Any] = {}
        self.focus: dict[str, tuple[float, float, float]] = {}
        """Points the 3D camera frames, by what they are (sensors, the first truth): the first of each counts."""
        self._series_trial: dict[str, int | None] = {}
        """The trial of each time series' latest row."""
        self._clock_moved = True
        rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def at(self, stamp_ns: int, trial: int | None) -> None:
        """Put the timelines at this stamp and trial for what is logged next.

        The recording stream's clock is only moved when something is logged, since most high-rate rows go
        into batched columns that carry their own times.
        """
        self.stamp_ns, self.trial = min(stamp_ns, LATEST_NS), trial
        self._clock_moved = True

    def log(self, entity: str, *archetypes: Any, static: bool = False) -> None:
        """Log archetypes on an entity at the current time (or statically)."""
        if self._clock_moved and not static:
            self.rec.set_time(SIM_TIME, timestamp=np.datetime64(self.stamp_ns, "ns"))
            if self.trial is None:
                self.rec.disable_timeline(TRIAL)
            else:
                self.rec.set_time(TRIAL, sequence=self.trial)
            self._clock_moved = False
        self.rec.log(entity, *archetypes, static=static)
        if static:
            self.static.add(entity)
        else:
            self.logged[entity] += 1

    def clear(self, root: str) -> None:
        """Clear ``root`` and every entity logged under it so far through ``log`` (time-series columns are not
        cleared here), each with its own flat clear (rerun deprecates recursive ones)."""
        below = root.rstrip("/") + "/"
        for entity in [root, *(e for e in self.logged if e.startswith(below))]:
            self.log(entity, rr.Clear(recursive=False))

    def scalars(self, entity: str, values: list[float]) -> None:
        """A time-series row at the current time, sent in a batch at the end. The first row of a new trial
        follows a clear (1 ns before it), so no line joins one trial's end to the next one's start."""
        if entity in self._series_trial and self._series_trial[entity] != self.trial:
            now, trial = self.stamp_ns, self.trial
            self.at(now - 1, trial)
            self.log(entity, rr.Clear(recursive=False))
            self.at(now, trial)
        self._series_trial[entity] = self.trial
        self.columns.add(entity, scalar_columns, self.stamp_ns, self.trial, np.asarray(values, dtype=np.float64))

    def points(self, entity: str, positions: np.ndarray) -> None:
        """A row of 3D points, shape (k, 3), at the current time, sent in a batch at the end."""
        self.columns.add(entity, point_columns, self.stamp_ns, self.trial,
                         np.asarray(positions, dtype=np.float32).reshape(-1, 3))

    def transform(self, entity: str, translation: list[float], quaternion_xyzw: list[float]) -> None:
        """An entity's transform child -> parent at the current time, sent in a batch at the end."""
        self.columns.add(entity, transform_columns, self.stamp_ns, self.trial,
                         np.asarray([*translation, *quaternion_xyzw], dtype=np.float64))

    def look_at(self, what: str, position: tuple[float, float, float]) -> None:
        """A point the 3D camera should frame (only the first position of each ``what`` is kept)."""
        self.focus.setdefault(what, position)

    def strips(self, entity: str, points: np.ndarray) -> None:
        """A line strip, shape (k, 3), at the current time, sent in a batch at the end."""
        self.columns.add(entity, strip_columns, self.stamp_ns, self.trial,
                         np.asarray(points, dtype=np.float32).reshape(-1, 3))

    def state(self, kind: type[T]) -> T:
        """The one state object of a family of handlers, made on first use."""
        found = self._states.get(kind)
        if found is None:
            found = self._states[kind] = kind()
        return found

    def flush(self) -> None:
        """Send the batched rows and let family states show what they hold so far (a live view's refresh)."""
        self._call_states("flush")
        self._send_columns()

    def finish(self) -> dict[str, int]:
        """Let family states draw what they held back, send the batched rows; the rows sent per entity."""
        self._call_states("finish")
        self._send_columns()
        rows = Counter(self.logged)
        rows.update(self.rows_sent)
        return dict(rows)

    def entities(self) -> set[str]:
        """Every entity given data so far (timed, batched or static)."""
        return {*self.logged, *self.rows_sent, *self.static}

    def _call_states(self, method: str) -> None:
        for state in list(self._states.values()):
            if hasattr(state, method):
                getattr(state, method)(self)

    def _send_columns(self) -> None:
        self.rows_sent.update(self.columns.rows())
        self.columns.send(self.rec)


@cache
def entity_path(*parts: str) -> str:
    """An entity path from parts that may contain slashes (topics) or characters rerun escapes."""
    pieces = [p for part in parts for p in part.split("/") if p]
    return "/".join(rr.escape_entity_path_part(p) for p in pieces)
