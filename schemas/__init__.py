"""The one definition of every event: msgspec Structs, registered by schema name."""

from ._base import MAX_STAMP_NS, SCHEMAS, Event, Header, lookup
from ._jsonschema import json_schema
from .foxglove import CameraCalibration, FrameTransform, PoseInFrame, RawImage
from .geometry import IDENTITY, Pose, Quaternion, Time, Vector3
from .grasp import GraspPoint
from .laser import DragPoints, LaserEvaluation, LaserGrasp, LaserGraspResult, ObjectSuccess
from .log import InvalidMessage
from .robot import (
    BaseGoal,
    GripperCommand,
    GripperState,
    JointState,
    JointTrajectory,
    JointTrajectoryPoint,
    RobotCommand,
    RobotFault,
    TaskResult,
)
from .sensors import CollarBox, LaserButton, LaserSample, LeapFrame, LeapGesture
from .session import TrialStart
from .teach import GraspFeatures, LapelScores, TeachEvaluation, TeachSkip, VarModel
from .truth import ObjectTruth, ShirtTruth

__all__ = [
    "MAX_STAMP_NS", "SCHEMAS", "Event", "Header", "json_schema", "lookup",
    "CameraCalibration", "FrameTransform", "PoseInFrame", "RawImage",
    "GraspPoint", "IDENTITY", "Pose", "Quaternion", "Time", "Vector3",
    "DragPoints", "LaserEvaluation", "LaserGrasp", "LaserGraspResult", "ObjectSuccess",
    "InvalidMessage", "JointState", "RobotCommand", "BaseGoal", "GripperCommand", "GripperState", "JointTrajectory",
    "JointTrajectoryPoint", "RobotFault", "TaskResult",
    "CollarBox", "LaserButton", "LaserSample", "LeapFrame", "LeapGesture",
    "TrialStart", "ObjectTruth", "ShirtTruth",
    "GraspFeatures", "LapelScores", "TeachEvaluation", "TeachSkip", "VarModel",
]
