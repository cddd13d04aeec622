"""Sensor and scene frames: FrameTransform poses as rerun transforms, and where each frame's entity is."""

from __future__ import annotations

import rerun as rr

from eventlog.files.reader import LogMessage
from eventlog.view.registry import shows
from eventlog.view.scene import WORLD, Scene, entity_path
from schemas import FrameTransform, Pose, PoseInFrame, Quaternion, Vector3, topics

KINECT = f"{WORLD}/kinect"
LEAP = f"{WORLD}/leap"
LASER = f"{WORLD}/laser"
POSE_ENTITIES = {topics.KINECT_POSE: KINECT, topics.LEAP_POSE: LEAP, topics.LASER_POSE: LASER}
"""The entity each sensor pose topic places."""
PAN_TILT_HALF_SIZE_M = (0.04, 0.04, 0.03)
PAN_TILT_COLOR = (120, 120, 140)
AXIS_LENGTH = 0.1
"""Length of the drawn frame axes, m."""


class Frames:
    """Frame name -> entity path, for the frames seen so far (``world`` is the root)."""

    def __init__(self) -> None:
        self.entities: dict[str, str] = {"": WORLD, "world": WORLD}
        self.poses: dict[str, FrameTransform] = {}
        """The latest transform on each topic."""

    def entity(self, frame: str) -> str:
        """The entity of a frame; a frame never placed hangs under ``world/frames``."""
        return self.entities.get(frame) or entity_path(WORLD, "frames", frame)


def transform(position: Vector3, orientation: Quaternion) -> rr.Transform3D:
    """The rerun transform child -> parent of a position and orientation."""
    return rr.Transform3D(translation=[position.x, position.y, position.z],
                          quaternion=rr.Quaternion(xyzw=[orientation.x, orientation.y, orientation.z, orientation.w]),
                          relation=rr.TransformRelation.ParentFromChild)


def pose_transform(pose: Pose) -> rr.Transform3D:
    """The rerun transform of a Pose (child in parent)."""
    return transform(pose.position, pose.orientation)


@shows(FrameTransform.__schema__)
def frame_transform(scene: Scene, message: LogMessage, event: FrameTransform) -> None:
    """A frame's pose in its parent: the transform of its entity, with axes."""
    frames = scene.state(Frames)
    entity = POSE_ENTITIES.get(message.topic) or entity_path(frames.entity(event.parent_frame_id),
                                                             event.child_frame_id or "unnamed")
    frames.entities[event.child_frame_id] = entity
    frames.poses[message.topic] = event
    if message.topic in POSE_ENTITIES:
        t = event.translation
        scene.look_at(message.topic, (t.x, t.y, t.z))
    if message.topic == topics.LASER_POSE:
        scene.log(f"{LASER}/pan_tilt_unit", rr.Boxes3D(half_sizes=[PAN_TILT_HALF_SIZE_M], colors=[PAN_TILT_COLOR],
                                                       fill_mode="solid", labels=["pan-tilt unit"],
                                                       show_labels=False), static=True)
    scene.log(entity, transform(event.translation, event.rotation), rr.TransformAxes3D(AXIS_LENGTH))


@shows(PoseInFrame.__schema__)
def pose_in_frame(scene: Scene, message: LogMessage, event: PoseInFrame) -> None:
    """A pose in a named frame: a transform with axes under that frame's entity, one entity per topic."""
    parent = scene.state(Frames).entity(event.header.frame_id)
    scene.log(entity_path(parent, "poses", message.topic), pose_transform(event.pose), rr.TransformAxes3D(AXIS_LENGTH))
