"""Simulated robots in pybullet: the laser experiment's mobile manipulator and the teach experiment's arm."""

from .mobile import MobileGrasp

__all__ = ["MobileGrasp"]
