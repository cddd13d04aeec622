"""Where things stand in the laser one-drag experiment (Shintani et al. 2021, Sec. 4.1, Figs. 2 and 13).

World frame: origin on the floor at the mobile robot's base, +x the robot's forward, z up. The
object stands on a wooden table about 22 cm high, about 50 cm in front of the robot. The pan-tilt
laser (the "real world clicker") is near the user's head, behind and to the right of the robot,
looking down at the object over it. A consumer that rebuilds the world calls
``build_table(client, TABLE_CENTRE, TABLE_SIZE)`` and places the object from ``ObjectTruth``.
"""

from __future__ import annotations

import math

import numpy as np

from schemas.layout import LASER_TABLE_CENTRE as TABLE_CENTRE
from schemas.layout import LASER_TABLE_SIZE as TABLE_SIZE
from schemas.layout import MOBILE_START as ROBOT_BASE

from .objects import object_spec

__all__ = ["ROBOT_BASE", "TABLE_CENTRE", "TABLE_SIZE"]  # the shared room map's (schemas/layout.py)
OBJECT_DISTANCE = 0.5
"""Object to robot, m: "approximately 50 cm away from the mobile robot" (Sec. 4.1)."""
PTU_POSITION = (-0.35, -0.45, 1.05)
"""The pan-tilt unit's beam origin, world m: beside the seated user's head."""
PLACEMENT_JITTER = (0.03, 0.05)
"""Half-ranges of the object's random (x, y) offset from its nominal spot, m."""
YAW_JITTER = 0.25
"""Half-range of the random turn of the object from its set-up yaw, rad."""


def ptu_yaw() -> float:
    """The pan-tilt frame's yaw: its x axis points (horizontally) at the nominal object spot."""
    return math.atan2(-PTU_POSITION[1], OBJECT_DISTANCE - PTU_POSITION[0])


def place_object(rng: np.random.Generator, object_id: str) -> tuple[float, float, float]:
    """A random (x, y, yaw) for the object: near its nominal spot, its front turned to the laser."""
    x = OBJECT_DISTANCE + float(rng.uniform(-PLACEMENT_JITTER[0], PLACEMENT_JITTER[0]))
    y = float(rng.uniform(-PLACEMENT_JITTER[1], PLACEMENT_JITTER[1]))
    facing = math.atan2(PTU_POSITION[1] - y, PTU_POSITION[0] - x)
    yaw = facing + object_spec(object_id).view_yaw + float(rng.uniform(-YAW_JITTER, YAW_JITTER))
    return x, y, yaw
