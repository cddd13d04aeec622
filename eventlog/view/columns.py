"""Rows kept back and sent in one ``send_columns`` call per entity: far cheaper than a log call per row.

Used for the high-rate streams (time series, the Leap palm, the laser spot), where a recording holds
tens of thousands of rows per entity.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

SIM_TIME = "sim_time"
"""The simulated-time timeline: every event's header stamp."""
TRIAL = "trial"
"""The per-trial sequence timeline."""


@dataclass
class _Rows:
    stamps: list[int] = field(default_factory=list)
    trials: list[int | None] = field(default_factory=list)
    values: list[np.ndarray] = field(default_factory=list)


class Columns:
    """Scalar and point rows by entity, with their stamps and trials, until ``send``."""

    def __init__(self) -> None:
        self._scalars: dict[str, _Rows] = defaultdict(_Rows)
        self._points: dict[str, _Rows] = defaultdict(_Rows)

    def scalars(self, entity: str, stamp_ns: int, trial: int | None, values: list[float]) -> None:
        """One row of scalars; every row of an entity has the same number of values."""
        self._add(self._scalars[entity], stamp_ns, trial, np.asarray(values, dtype=np.float64))

    def points(self, entity: str, stamp_ns: int, trial: int | None, positions: np.ndarray) -> None:
        """One row of 3D points, shape (k, 3)."""
        self._add(self._points[entity], stamp_ns, trial, np.asarray(positions, dtype=np.float32).reshape(-1, 3))

    @staticmethod
    def _add(rows: _Rows, stamp_ns: int, trial: int | None, value: np.ndarray) -> None:
        rows.stamps.append(stamp_ns)
        rows.trials.append(trial)
        rows.values.append(value)

    def rows(self) -> dict[str, int]:
        """Rows kept per entity."""
        return {e: len(r.stamps) for kind in (self._scalars, self._points) for e, r in kind.items()}

    def send(self, rec: rr.RecordingStream) -> None:
        """Send every kept row and forget them."""
        for entity, rows in self._scalars.items():
            for indexes, picked in _split_by_trial(rows):
                values = np.stack([rows.values[i] for i in picked])
                rec.send_columns(entity, indexes=indexes, columns=rr.Scalars.columns(scalars=values))
        for entity, rows in self._points.items():
            for indexes, picked in _split_by_trial(rows):
                chunks = [rows.values[i] for i in picked]
                columns = rr.Points3D.columns(positions=np.concatenate(chunks)).partition([len(c) for c in chunks])
                rec.send_columns(entity, indexes=indexes, columns=columns)
        self._scalars.clear()
        self._points.clear()


def _split_by_trial(rows: _Rows) -> list[tuple[list[rr.TimeColumn], list[int]]]:
    """The time columns of the rows inside a trial and of those before any, with their row numbers."""
    stamps = np.asarray(rows.stamps, dtype=np.int64)
    inside = [i for i, t in enumerate(rows.trials) if t is not None]
    outside = [i for i, t in enumerate(rows.trials) if t is None]
    parts = []
    if inside:
        parts.append(([rr.TimeColumn(SIM_TIME, duration=stamps[inside].astype("timedelta64[ns]")),
                       rr.TimeColumn(TRIAL, sequence=[rows.trials[i] for i in inside])], inside))
    if outside:
        parts.append(([rr.TimeColumn(SIM_TIME, duration=stamps[outside].astype("timedelta64[ns]"))], outside))
    return parts
