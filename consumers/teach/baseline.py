"""The baseline grasp: the best lapel score of the collar box, at the default depth and yaw."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Annotated

import msgspec
import numpy as np

from schemas import Event, GraspPoint, topics
from schemas.teach import BASELINE_GRASP, LAPEL_SCORES, LapelScores

from ..base import Output
from ..graph import ConsumerGraph
from .camera_state import CAMERA_TOPICS, CameraState
from .lapel import LapelParams, LapelScorer, score_map
from .skips import TeachConsumer


class BaselineParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Parameters of ``teach.baseline``: the depth offset and yaw the robot grasps with at the best pixel."""

    grasp_depth_m: Annotated[float, msgspec.Meta(ge=-1.0, le=1.0)] = 0.0
    """Added to the measured surface depth at the best pixel (the robot's constant grasp depth), m,
    within 1 m either way (the Kinect stands about 1 m above the table)."""
    theta: Annotated[float, msgspec.Meta(ge=-math.pi, le=math.pi)] = 0.0
    """The robot's constant gripper yaw about the world vertical, rad, in [-pi, pi]."""


class BaselineGrasp(TeachConsumer):
    """Proposes the argmax of each trial's lapel score map as the robot's grasp (source "baseline")."""

    name = "teach.baseline"
    version = "1"
    Params = BaselineParams
    params: BaselineParams
    inputs = (topics.TRIAL, LAPEL_SCORES, *CAMERA_TOPICS)
    outputs = {BASELINE_GRASP: GraspPoint}

    def __init__(self, params: BaselineParams | None = None, files: Mapping[str, bytes] | None = None):
        super().__init__(params, files)
        self.camera = CameraState()

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        if isinstance(event, LapelScores):
            return self._propose(event)
        if topic in CAMERA_TOPICS:
            error = self.camera.take(event)
            return [self.skip(topic, error, event.header.stamp_ns)] if error else ()
        return ()

    def _propose(self, event: LapelScores) -> list[Output]:
        stamp = event.header.stamp_ns
        missing = self.camera.missing()
        if missing:
            return [self.skip(LAPEL_SCORES, f"{missing}, cannot place the baseline grasp", stamp, event.trial)]
        scores, depth = score_map(event)
        i, j = np.unravel_index(int(np.argmax(scores)), scores.shape)
        if scores[i, j] <= 0.0:
            return [self.skip(LAPEL_SCORES, "the score map is zero everywhere", stamp, event.trial)]
        u, v = event.u0 + float(j), event.v0 + float(i)
        z = float(depth[i, j]) + self.params.grasp_depth_m
        header = self.header(BASELINE_GRASP, stamp, self.camera.world_frame)
        return [(BASELINE_GRASP, self.camera.grasp(header, event.trial, "baseline", u, v, z, self.params.theta))]


class Proposer:
    """The live baseline chain: a callable object that runs ``teach.lapel`` and ``teach.baseline`` on
    one trial's events and returns the robot's proposal, the grasp replay derives from them.

    Calling it with the trial's events so far (calibration, pose, depth, collar box, in stream
    order) returns the baseline grasp, or None when the chain could not place one; every call
    builds fresh consumers. Not to be confused with ``producers.teach.Proposer``, the simulator's
    type of any ``propose(events) -> GraspPoint`` function, which ``eventlog/runtime/scenarios.py`` builds
    from this class.
    """

    def __init__(self, model: bytes, lapel: LapelParams | None = None, baseline: BaselineParams | None = None):
        self.model = model
        self.lapel = lapel or LapelParams()
        self.baseline = baseline or BaselineParams()

    def __call__(self, events: Sequence[tuple[str, Event]]) -> GraspPoint | None:
        graph = ConsumerGraph([LapelScorer(self.lapel, {"model": self.model}), BaselineGrasp(self.baseline)])
        proposal = None
        for topic, event in events:
            for out_topic, out in graph.feed(topic, event):
                if out_topic == BASELINE_GRASP and isinstance(out, GraspPoint):
                    proposal = out
        return proposal
