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
MOBILE_COMMAND = "eventlog/robot/mobile/command"
MOBILE_JOINTS = "eventlog/robot/mobile/joints"
TEACH_ARM_EXECUTED = "eventlog/robot/teach_arm/executed"
TEACH_ARM_JOINTS = "eventlog/robot/teach_arm/joints"

TRUTH_PREFIX = "eventlog/truth"
TRUTH_SHIRT = "eventlog/truth/shirt"
TRUTH_OBJECT = "eventlog/truth/object"


def skipped_topic(consumer: str) -> str:
    """The topic on which a teach consumer reports the inputs it had to skip."""
    return f"{SKIPPED_PREFIX}/{consumer}"


def is_truth(topic: str) -> bool:
    """Whether a topic carries ground truth, which no predicting consumer may read."""
    return topic == TRUTH_PREFIX or topic.startswith(TRUTH_PREFIX + "/")
