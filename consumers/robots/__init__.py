"""Simulated robots in pybullet: the laser experiment's mobile manipulator and the teach experiment's arm."""

from .mobile import MobileGrasp
from .teach_arm import TeachArm

__all__ = ["MobileGrasp", "TeachArm"]
