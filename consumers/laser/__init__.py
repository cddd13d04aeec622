"""Laser one-drag grasp instructions (Shintani et al. 2021): drag point groups, grasp poses, evaluation."""

from .drag import LaserDrag
from .evaluation import LaserEvaluationConsumer, summarise
from .grasp import LaserGraspPose

__all__ = ["LaserDrag", "LaserEvaluationConsumer", "LaserGraspPose", "summarise"]
