"""Robot planners: from grasps and the robots' reported state to command events (the robots themselves, simulated
or real, are drivers on the bus: producers/robots/)."""

from .mobile import MobilePlanner
from .teach_arm import TeachArmPlanner

__all__ = ["MobilePlanner", "TeachArmPlanner"]
