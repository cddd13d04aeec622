"""The default layout: the 3D scene, the Kinect image with its overlays, time series and text logs."""

from __future__ import annotations

from collections.abc import Iterable

import rerun.blueprint as rrb

from eventlog.view.columns import SIM_TIME
from eventlog.view.scene import IMAGE, LOG, PLOTS, REPORTS, WORLD


def _roots(entities: Iterable[str], prefix: str, depth: int) -> list[str]:
    """The distinct paths ``depth`` levels below ``prefix`` that hold entities, sorted."""
    found = set()
    for e in entities:
        if e.startswith(prefix + "/"):
            parts = e.split("/")
            found.add("/".join(parts[:prefix.count("/") + 1 + depth]))
    return sorted(found)


def layout_key(entities: Iterable[str]) -> tuple[str, ...]:
    """What the layout depends on: the view roots that hold data (the same key gives the same layout)."""
    entities = list(entities)
    return tuple([*_roots(entities, IMAGE, 1), *_roots(entities, "images", 1), *_roots(entities, PLOTS, 1),
                  *_roots(entities, LOG, 1), *_roots(entities, REPORTS, 1)])


def blueprint(entities: Iterable[str]) -> rrb.Blueprint:
    """A layout for the entities that hold data: views with nothing to show are left out."""
    entities = list(entities)
    side: list[rrb.Container | rrb.View] = []
    if _roots(entities, IMAGE, 1):
        side.append(rrb.Spatial2DView(origin=IMAGE, name="Kinect depth and scores"))
    side.extend(rrb.Spatial2DView(origin=root, name=root) for root in _roots(entities, "images", 1))
    plots = [rrb.TimeSeriesView(origin=root, name=root.removeprefix(PLOTS + "/"))
             for root in _roots(entities, PLOTS, 1)]
    if plots:
        side.append(rrb.Tabs(*plots))
    texts: list[rrb.View] = [rrb.TextLogView(origin=LOG, name="logs")] if _roots(entities, LOG, 1) else []
    if _roots(entities, REPORTS, 1):
        texts.append(rrb.TextDocumentView(origin=REPORTS, name="reports"))
    if texts:
        side.append(rrb.Tabs(*texts))
    scene = rrb.Spatial3DView(origin=WORLD, name="scene")
    layout = rrb.Horizontal(scene, rrb.Vertical(*side), column_shares=[3, 2]) if side else scene
    return rrb.Blueprint(layout, rrb.TimePanel(timeline=SIM_TIME), collapse_panels=False)
