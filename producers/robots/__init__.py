"""Simulated robots on the bus: drivers that take command events and publish the robot's state."""

from .driver import Driver
from .mobile import MobileDriver
from .teach_arm import TeachArmDriver

DRIVERS: dict[str, type[Driver]] = {d.name: d for d in (MobileDriver, TeachArmDriver)}
"""Every simulated robot, by name."""

__all__ = ["DRIVERS", "Driver", "MobileDriver", "TeachArmDriver"]
