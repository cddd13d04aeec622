"""Rows kept back and sent in one ``send_columns`` call per entity: far cheaper than a log call per row.

Used for the high-rate streams (time series, the Leap palm, the laser spot, robot targets and links),
where a recording holds tens of thousands of rows per entity.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import rerun as rr

SIM_TIME = "sim_time"
"""The session's timeline: every event's header stamp, UTC (the session's start plus simulated time)."""
TRIAL = "trial"
"""The per-trial sequence timeline."""

Builder = Callable[[list[np.ndarray]], rr.ComponentColumnList]
"""Turns the kept rows of one entity into rerun component columns."""


def scalar_columns(rows: list[np.ndarray]) -> rr.ComponentColumnList:
    """Rows of scalars (one or more per row, the same count in every row)."""
    return rr.Scalars.columns(scalars=np.stack(rows))


def point_columns(rows: list[np.ndarray]) -> rr.ComponentColumnList:
    """Rows of 3D points, (k, 3) each."""
    return rr.Points3D.columns(positions=np.concatenate(rows)).partition([len(r) for r in rows])


def strip_columns(rows: list[np.ndarray]) -> rr.ComponentColumnList:
    """Rows of one 3D line strip each, (k, 3)."""
    return rr.LineStrips3D.columns(strips=rows)


def transform_columns(rows: list[np.ndarray]) -> rr.ComponentColumnList:
    """Rows of rigid transforms child -> parent: translation then quaternion (x, y, z, w)."""
    poses = np.stack(rows)
    return rr.Transform3D.columns(translation=poses[:, :3], quaternion=poses[:, 3:])


@dataclass
class _Rows:
    builder: Builder
    stamps: list[int] = field(default_factory=list)
    trials: list[int | None] = field(default_factory=list)
    values: list[np.ndarray] = field(default_factory=list)


class Columns:
    """Rows by entity, with their stamps and trials, until ``send``; one kind of rows per entity."""

    def __init__(self) -> None:
        self._rows: dict[str, _Rows] = {}

    def add(self, entity: str, builder: Builder, stamp_ns: int, trial: int | None, value: np.ndarray) -> None:
        rows = self._rows.get(entity)
        if rows is None:
            rows = self._rows[entity] = _Rows(builder)
        elif rows.builder is not builder:
            raise ValueError(f"{entity} already holds rows of another kind")
        elif value.ndim == 1 and value.shape != rows.values[0].shape:
            raise ValueError(f"{entity}: a row of {value.size} values after rows of {rows.values[0].size}")
        rows.stamps.append(stamp_ns)
        rows.trials.append(trial)
        rows.values.append(value)

    def rows(self) -> dict[str, int]:
        """Rows kept per entity."""
        return {entity: len(rows.stamps) for entity, rows in self._rows.items()}

    def send(self, rec: rr.RecordingStream) -> None:
        """Send every kept row and forget them."""
        for entity, rows in self._rows.items():
            for indexes, picked in _split_by_trial(rows):
                rec.send_columns(entity, indexes=indexes, columns=rows.builder([rows.values[i] for i in picked]))
        self._rows.clear()


def _split_by_trial(rows: _Rows) -> list[tuple[list[rr.TimeColumn], list[int]]]:
    """The time columns of the rows inside a trial and of those before any, with their row numbers."""
    stamps = np.asarray(rows.stamps, dtype=np.int64)
    trials = [-1 if t is None else t for t in rows.trials]
    inside = [i for i, t in enumerate(rows.trials) if t is not None]
    outside = [i for i, t in enumerate(rows.trials) if t is None]
    parts = []
    if inside:
        parts.append(([rr.TimeColumn(SIM_TIME, timestamp=stamps[inside].astype("datetime64[ns]")),
                       rr.TimeColumn(TRIAL, sequence=[trials[i] for i in inside])], inside))
    if outside:
        parts.append(([rr.TimeColumn(SIM_TIME, timestamp=stamps[outside].astype("datetime64[ns]"))], outside))
    return parts
