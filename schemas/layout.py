"""Where the furniture and the robots stand in both experiments' rooms: the map both sides share.

The simulated world (producers) builds its tables here; a robot's planner (consumers) knows the same map, as a
real robot knows its room's. World frame: z up, metres, origin on the floor.
"""

from __future__ import annotations

TABLE_HEIGHT = 0.22
"""Table top height, m: "a wooden table approximately 22 cm high" (Shintani et al. 2021, Sec. 4.1); the teach
table is the same height."""

LASER_TABLE_CENTRE = (0.7, 0.0)
LASER_TABLE_SIZE = (0.6, 0.8)
"""The laser experiment's table top (centre and extents, m); its near edge is 40 cm in front of the robot."""
MOBILE_START = (0.0, 0.0, 0.0)
"""The mobile manipulator's base pose (x, y, yaw) at the start of every laser trial; it faces +x."""

TEACH_TABLE_SIZE = (1.4, 1.0)
"""The teach table top, m, centred on the origin: wider than the Kinect's view of it."""
TEACH_ARM_BASE = (-0.3, 0.0, TABLE_HEIGHT)
"""The teach arm's base on the teach table, about 0.5 m from where the shirts' collars lie (x 0.2-0.3 m)."""
