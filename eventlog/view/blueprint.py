"""The default layout: the 3D scene, the Kinect image with its overlays, time series and text logs."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import rerun.blueprint as rrb

from eventlog.view.columns import SIM_TIME
from eventlog.view.scene import IMAGE, LEGEND, LOG, PLOTS, REPORTS, WORLD


def _roots(entities: Iterable[str], prefix: str, depth: int) -> list[str]:
    """The distinct paths ``depth`` levels below ``prefix`` that hold entities, sorted."""
    found = set()
    for e in entities:
        if e.startswith(prefix + "/"):
            parts = e.split("/")
            found.add("/".join(parts[:prefix.count("/") + 1 + depth]))
    return sorted(found)


UNITS = ("mm", "m", "rad", "N", "0-1")
"""Units a plot's root name may end in (``plots/leap_palm_mm``: the Leap palm, in mm)."""


def plot_name(root: str) -> str:
    """A plot's title from its root entity: ``plots/leap_palm_mm`` -> ``leap palm (mm)``."""
    words = root.removeprefix(PLOTS + "/").replace("\\", "").split("_")
    if len(words) > 1 and words[-1] in UNITS:
        return f"{' '.join(words[:-1])} ({words[-1]})"
    return " ".join(words)


EYE_OFFSET = np.array([1.0, -1.3, 0.9])
"""Where the 3D camera sits relative to the middle of what it frames, for a scene 1 m across."""


def eye(focus: Iterable[tuple[float, float, float]]) -> rrb.EyeControls3D | None:
    """A camera looking at the middle of the focus points from the front right, far enough to see them all."""
    points = np.asarray(list(focus), dtype=float).reshape(-1, 3)
    if len(points) == 0:
        return None
    target = (points.min(axis=0) + points.max(axis=0)) / 2
    size = max(1.0, float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))))
    return rrb.EyeControls3D(position=target + size * EYE_OFFSET, look_target=target, eye_up=[0.0, 0.0, 1.0])


def layout_key(entities: Iterable[str], focus: Iterable[tuple[float, float, float]] = ()) -> tuple[object, ...]:
    """What the layout depends on: the view roots that hold data and the points the camera frames."""
    entities = list(entities)
    return tuple([*sorted(focus), *_roots(entities, IMAGE, 1), *_roots(entities, "images", 1),
                  *_roots(entities, PLOTS, 1), *_roots(entities, LOG, 1), *_roots(entities, REPORTS, 1)])


def blueprint(entities: Iterable[str], focus: Iterable[tuple[float, float, float]] = ()) -> rrb.Blueprint:
    """A layout for the entities that hold data (views with nothing to show are left out), the 3D camera framing
    the focus points."""
    entities = list(entities)
    side: list[rrb.Container | rrb.View] = []
    if _roots(entities, IMAGE, 1):
        side.append(rrb.Spatial2DView(origin=IMAGE, name="Kinect depth and scores"))
    side.extend(rrb.Spatial2DView(origin=root, name=root) for root in _roots(entities, "images", 1))
    plots = [rrb.TimeSeriesView(origin=root, name=plot_name(root))
             for root in _roots(entities, PLOTS, 1)]
    if plots:
        side.append(rrb.Grid(*plots) if len(plots) > 1 else plots[0])
    texts: list[rrb.View] = [rrb.TextLogView(origin=LOG, name="logs")] if _roots(entities, LOG, 1) else []
    if _roots(entities, REPORTS, 1):
        texts.append(rrb.TextDocumentView(origin=REPORTS, name="reports"))
    if texts:
        side.append(rrb.Tabs(*texts))
    scene = rrb.Spatial3DView(origin=WORLD, name="scene", eye_controls=eye(focus),
                              contents=["$origin/**", f"- /{LEGEND}/**"])
    layout = rrb.Horizontal(scene, rrb.Vertical(*side), column_shares=[3, 2]) if side else scene
    return rrb.Blueprint(layout, rrb.TimePanel(timeline=SIM_TIME), collapse_panels=False)
