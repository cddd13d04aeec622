"""Laser one-drag grasp instructions (Shintani et al. 2021): drag point groups, grasp poses, evaluation."""

from .drag import LaserDrag
from .grasp import LaserGraspPose

__all__ = ["LaserDrag", "LaserGraspPose"]
