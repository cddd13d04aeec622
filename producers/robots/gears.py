"""The twist of an arm joint's strain-wave gear under the load it carries: the link lags its motor by it.

A joint's encoder sits on the motor, before the gear, so it reads the motor's angle; the link stands off it by the
gear's elastic torsion under the torque the joint carries (``twist``). Figures: Harmonic Drive CSF component sets,
ratio 1/50, the torque-torsion curve as the catalog gives it, three straight lines, stiffness K1 from 0 to T1, K2
from T1 to T2 and K3 beyond (Harmonic Drive LLC, "CSF & CSG Series" catalog, Engineering data, Torsional
stiffness, Table 42; the angle as its "calculation of the torsion angle"). The table's K3 for ratio 1/50 is not
taken here: beyond T2 the twist grows at K2, which every size's K3 exceeds, so it is at most overstated; a joint
sized by ``smallest_size`` never carries more than T2 of its own weight.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

CSF_RATIO_50: dict[int, tuple[float, float, float, float]] = {
    8: (0.29, 0.044e4, 0.75, 0.067e4),
    11: (0.80, 0.22e4, 2.0, 0.30e4),
    14: (2.0, 0.34e4, 6.9, 0.47e4),
    17: (3.9, 0.81e4, 12.0, 1.1e4),
    20: (7.0, 1.3e4, 25.0, 1.8e4),
    25: (14.0, 2.5e4, 48.0, 3.4e4),
    32: (29.0, 5.4e4, 108.0, 7.8e4),
}
"""Gear size -> (T1 Nm, K1 Nm/rad, T2 Nm, K2 Nm/rad)."""


def twist(torques: Sequence[float] | np.ndarray, sizes: Sequence[int]) -> np.ndarray:
    """Each joint's gear torsion (rad, the torque's sign) under ``torques`` (Nm) for its gear ``sizes``."""
    t1, k1, _, k2 = np.array([CSF_RATIO_50[s] for s in sizes]).T
    load = np.abs(np.asarray(torques, float))
    angle = np.where(load <= t1, load / k1, t1 / k1 + (load - t1) / k2)
    return np.sign(torques) * angle


def smallest_size(torque: float) -> int:
    """The smallest gear whose T2 (the end of its middle stiffness line) covers ``torque`` (Nm)."""
    for size, (_, _, t2, _) in CSF_RATIO_50.items():
        if abs(torque) <= t2:
            return size
    raise ValueError(f"no CSF gear of the table carries {torque:.1f} Nm within T2")
