"""The topic (zenoh key / MCAP channel) names of both experiments, in one place."""

PREFIX = "eventlog"
INVALID = "eventlog/_invalid"
TRIAL = "eventlog/trial"

KINECT_POSE = "eventlog/kinect/pose"
KINECT_DEPTH = "eventlog/kinect/depth"
KINECT_CALIBRATION = "eventlog/kinect/calibration"
COLLAR_BOX = "eventlog/kinect/collar_box"
LEAP_POSE = "eventlog/leap/pose"
LEAP_HAND = "eventlog/leap/hand"
LEAP_GESTURE = "eventlog/leap/gesture"
LASER_POSE = "eventlog/laser/pose"
LASER_SAMPLE = "eventlog/laser/sample"
LASER_BUTTON = "eventlog/laser/button"
LASER_DRAG = "eventlog/laser/drag"
LASER_GRASP = "eventlog/laser/grasp"
LASER_RESULT = "eventlog/laser/result"
LASER_EVALUATION = "eventlog/laser/evaluation"

LAPEL_SCORES = "eventlog/teach/lapel_scores"
BASELINE_GRASP = "eventlog/teach/grasp/baseline"
GRASP_FEATURES = "eventlog/teach/features"
USER_GRASP = "eventlog/teach/grasp/user"
VAR_MODEL = "eventlog/teach/var_model"
VAR_GRASP = "eventlog/teach/grasp/var"
TEACH_EVALUATION = "eventlog/teach/evaluation"
SKIPPED_PREFIX = "eventlog/teach/skipped"

ROBOT_PREFIX = "eventlog/robot"
TEACH_COMMAND = "eventlog/robot/teach_arm/command"
"""Teleoperation set-points (Cartesian, before IK), from the teach consumers to the teach arm's planner."""


def robot_topics(robot: str) -> dict[str, str]:
    """A robot's command topics (planner -> robot) and state topics (robot -> everyone), by role."""
    root = f"{ROBOT_PREFIX}/{robot}"
    return {role: f"{root}/{role}" for role in
            ("trajectory", "gripper_command", "base_goal", "joints", "gripper", "fault", "result")}


_MOBILE = robot_topics("mobile")
MOBILE_TRAJECTORY = _MOBILE["trajectory"]
MOBILE_GRIPPER_COMMAND = _MOBILE["gripper_command"]
MOBILE_BASE_GOAL = _MOBILE["base_goal"]
MOBILE_JOINTS = _MOBILE["joints"]
MOBILE_GRIPPER = _MOBILE["gripper"]
MOBILE_FAULT = _MOBILE["fault"]
MOBILE_RESULT = _MOBILE["result"]
_TEACH_ARM = robot_topics("teach_arm")
TEACH_ARM_TRAJECTORY = _TEACH_ARM["trajectory"]
TEACH_ARM_GRIPPER_COMMAND = _TEACH_ARM["gripper_command"]
TEACH_ARM_JOINTS = _TEACH_ARM["joints"]
TEACH_ARM_GRIPPER = _TEACH_ARM["gripper"]
TEACH_ARM_FAULT = _TEACH_ARM["fault"]
TEACH_ARM_RESULT = _TEACH_ARM["result"]

TRUTH_PREFIX = "eventlog/truth"
TRUTH_SHIRT = "eventlog/truth/shirt"
TRUTH_OBJECT = "eventlog/truth/object"


def skipped_topic(consumer: str) -> str:
    """The topic on which a teach consumer reports the inputs it had to skip."""
    return f"{SKIPPED_PREFIX}/{consumer}"


def is_truth(topic: str) -> bool:
    """Whether a topic carries ground truth, which no predicting consumer may read."""
    return topic == TRUTH_PREFIX or topic.startswith(TRUTH_PREFIX + "/")
