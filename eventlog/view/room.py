"""The room both experiments share (``schemas.layout``): the tables, drawn once a trial says which room it is in."""

from __future__ import annotations

import rerun as rr

from eventlog.view.scene import WORLD, Scene
from schemas.layout import LASER_TABLE_CENTRE, LASER_TABLE_SIZE, TABLE_HEIGHT, TEACH_TABLE_SIZE

TABLE = f"{WORLD}/room/table"
TABLE_COLOR = (110, 85, 60)
TOP_GAP_M = 0.003
"""The drawn top sits this far under the real one, so what lies on the table (the depth cloud) stays visible."""
TABLES = {"teach": ((0.0, 0.0), TEACH_TABLE_SIZE), "laser": (LASER_TABLE_CENTRE, LASER_TABLE_SIZE)}
"""Each scenario's table: centre (x, y) and top extents, m."""


class RoomState:
    """The scenarios whose table is drawn."""

    def __init__(self) -> None:
        self.furnished: set[str] = set()


def furnish(scene: Scene, scenario: str) -> None:
    """The scenario's table as a solid box from the floor to its top, static (so it is there from the first frame)."""
    state = scene.state(RoomState)
    if scenario not in TABLES or scenario in state.furnished:
        return
    state.furnished.add(scenario)
    (x, y), (sx, sy) = TABLES[scenario]
    top = TABLE_HEIGHT - TOP_GAP_M
    scene.look_at(f"{scenario} table", (x, y, TABLE_HEIGHT))
    scene.log(TABLE if len(state.furnished) == 1 else f"{TABLE}_{scenario}",
              rr.Boxes3D(centers=[[x, y, top / 2]], half_sizes=[[sx / 2, sy / 2, top / 2]], colors=[TABLE_COLOR],
                         fill_mode="solid", labels=[f"{scenario} table"], show_labels=False), static=True)
