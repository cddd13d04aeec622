"""Ground truth, each in its own subtree: ``world/truth`` in the scene, ``world/kinect/image/truth`` in pixels."""

from __future__ import annotations

import numpy as np
import rerun as rr

from eventlog.files.reader import LogMessage
from eventlog.view.frames import AXIS_LENGTH, pose_transform
from eventlog.view.registry import shows
from eventlog.view.scene import IMAGE, TRUTH, Scene
from eventlog.view.teach import SOURCE_COLORS, draw_grasp
from schemas import ObjectTruth, ShirtTruth

IMAGE_TRUTH = f"{IMAGE}/truth"
TRUTH_COLOR = SOURCE_COLORS["truth"]


@shows(ShirtTruth.__schema__)
def shirt_truth(scene: Scene, message: LogMessage, event: ShirtTruth) -> None:
    """The shirt's pose, its true collar box and its good grasp."""
    p = event.pose.position
    scene.look_at("truth", (p.x, p.y, p.z))
    scene.log(f"{TRUTH}/shirt", pose_transform(event.pose), rr.TransformAxes3D(AXIS_LENGTH))
    scene.log(f"{IMAGE_TRUTH}/collar_box", rr.Boxes2D(
        array=[event.collar_u0, event.collar_v0, event.collar_u1 - event.collar_u0, event.collar_v1 - event.collar_v0],
        array_format=rr.Box2DFormat.XYWH, colors=TRUTH_COLOR, labels=["true collar"], show_labels=False))
    p = event.grasp_position
    draw_grasp(scene, f"{TRUTH}/grasp", f"{IMAGE_TRUTH}/grasp", TRUTH_COLOR, event.grasp_u, event.grasp_v,
               np.array([p.x, p.y, p.z]), event.grasp_theta, f"true grasp {np.degrees(event.grasp_theta):.0f}°")


@shows(ObjectTruth.__schema__)
def object_truth(scene: Scene, message: LogMessage, event: ObjectTruth) -> None:
    """The laser trial's target object (one per trial, so each replaces the last): its frame (bottom centre,
    z up) and bounding box."""
    s, p = event.size, event.pose.position
    scene.look_at("truth", (p.x, p.y, p.z))
    entity = f"{TRUTH}/object"
    scene.log(entity, pose_transform(event.pose), rr.TransformAxes3D(AXIS_LENGTH / 2))
    scene.log(f"{entity}/box", rr.Boxes3D(centers=[[0.0, 0.0, s.z / 2]], half_sizes=[[s.x / 2, s.y / 2, s.z / 2]],
                                          colors=TRUTH_COLOR, labels=[f"{event.object_id}: {event.name}"],
                                          show_labels=False))
