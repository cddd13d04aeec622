"""Consumers of the teaching-grasps experiment: FINDDD lapel scores, baseline and VAR grasps,
Leap teleoperation and the evaluation tables."""

from .baseline import BaselineGrasp, BaselineParams, Proposer
from .evaluate import TeachEvaluator
from .features import GraspFeatureExtractor
from .lapel import LapelParams, LapelScorer
from .teleop import Teleoperation
from .var import VarGrasp

__all__ = ["BaselineGrasp", "BaselineParams", "GraspFeatureExtractor", "LapelParams", "LapelScorer", "Proposer",
           "TeachEvaluator", "Teleoperation", "VarGrasp"]
