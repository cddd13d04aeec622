"""The lapel scorer: FINDDD descriptors of the collar box scored by the lapel model."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Annotated

import msgspec
import numpy as np

from schemas import CameraCalibration, CollarBox, Event, RawImage, TrialStart, topics
from schemas.teach import LAPEL_SCORES, LapelScores

from ..base import Output
from .camera import InputError, depth_metres
from .camera_state import CameraState
from .collar import clip_box, collar_descriptors, fuse_depth, with_margin
from .lapel_model import LapelModel, ModelError, decode_lapel_model, lapel_probability, model_sha256
from .skips import TeachConsumer


class LapelParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    model: str = "recordings/models/lapel.json"
    """Path of the lapel model file (its bytes arrive in ``files``)."""
    max_frames: Annotated[int, msgspec.Meta(ge=1, le=1000)] = 3
    """Depth frames of a trial fused before scoring, at most."""


class LapelScorer(TeachConsumer):
    """Scores every collar-box pixel of a trial once its collar box and depth are in.

    The trial's depth frames up to the collar box (or the first frame after it) are fused by a
    per-pixel median; frames that arrive after the scores were computed are not used.
    """

    name = "teach.lapel"
    version = "1"
    Params = LapelParams
    params: LapelParams
    file_params = ("model",)

    @classmethod
    def check_file(cls, param: str, data: bytes) -> None:
        """The model file must be a lapel model."""
        decode_lapel_model(data)
    inputs = (topics.TRIAL, topics.KINECT_CALIBRATION, topics.KINECT_DEPTH, topics.COLLAR_BOX)
    outputs = {LAPEL_SCORES: LapelScores}

    def __init__(self, params: LapelParams | None = None, files: Mapping[str, bytes] | None = None):
        super().__init__(params, files)
        data = self.files["model"]
        self.model_sha256 = model_sha256(data)
        self.model: LapelModel | None = None
        self.model_error = ""
        try:
            self.model = decode_lapel_model(data)
        except ModelError as e:
            self.model_error = f"lapel model {self.params.model} (sha256 {self.model_sha256[:12]}): {e}"
        self.camera = CameraState()
        self.frame_id = "kinect"
        self._reset()

    def _reset(self) -> None:
        self.frames: list[np.ndarray] = []
        self.box: CollarBox | None = None
        self.scored = False
        self.had_depth = False

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        if isinstance(event, TrialStart):
            out = list(self._close_trial(event.header.stamp_ns))
            self.start_trial(event)
            self._reset()
            return out
        if isinstance(event, CameraCalibration):
            error = self.camera.take(event)
            return [self.skip(topic, error, event.header.stamp_ns)] if error else ()
        if self.trial < 0:
            return ()
        if isinstance(event, RawImage):
            return self._on_depth(topic, event)
        if isinstance(event, CollarBox):
            if self.box is not None or self.scored:
                return [self.skip(topic, "a second collar box in the trial is ignored", event.header.stamp_ns)]
            self.box = event
            return self._score(event.header.stamp_ns) if self.frames else ()
        return ()

    def finish(self) -> Iterable[Output]:
        return self._close_trial(self.trial_stamp_ns)

    def _on_depth(self, topic: str, image: RawImage) -> Iterable[Output]:
        self.had_depth = True
        self.frame_id = image.header.frame_id or self.frame_id
        if self.scored or len(self.frames) >= self.params.max_frames:
            return ()
        try:
            depth = depth_metres(image)
        except InputError as e:
            return [self.skip(topic, str(e), image.header.stamp_ns)]
        if not np.any(depth > 0):
            return [self.skip(topic, "depth frame is all holes (no valid depth)", image.header.stamp_ns)]
        if self.frames and depth.shape != self.frames[0].shape:
            return [self.skip(topic, f"depth frame size {depth.shape[1]}x{depth.shape[0]} differs from the "
                                     f"trial's first frame", image.header.stamp_ns)]
        self.frames.append(depth)
        return self._score(image.header.stamp_ns) if self.box is not None else ()

    def _close_trial(self, stamp_ns: int) -> Iterable[Output]:
        if self.trial < 0 or self.scored:
            return ()
        if not self.frames:
            what = "every depth frame was unusable" if self.had_depth else "no depth image in the trial"
            return [self.skip(topics.KINECT_DEPTH, f"{what}, no lapel scores", stamp_ns)]
        return [self.skip(topics.COLLAR_BOX, "no collar box in the trial, no lapel scores", stamp_ns)]

    def _score(self, stamp_ns: int) -> list[Output]:
        self.scored = True
        if self.model is None:
            return [self.skip("files/model", self.model_error, stamp_ns)]
        if self.camera.intrinsics is None:
            return [self.skip(topics.KINECT_CALIBRATION, "no camera calibration before the trial's depth", stamp_ns)]
        assert self.box is not None
        height, width = self.frames[0].shape
        try:
            box = clip_box(self.box, width, height)
        except InputError as e:
            return [self.skip(topics.COLLAR_BOX, str(e), stamp_ns)]
        cu0, cv0, cu1, cv1 = with_margin(box, self.model.finddd.margin, width, height)
        depth = fuse_depth([f[cv0:cv1, cu0:cu1] for f in self.frames])
        u0, v0, u1, v1 = box
        region = depth[v0 - cv0:v1 - cv0, u0 - cu0:u1 - cu0]
        if not np.any(region > 0):
            return [self.skip(topics.KINECT_DEPTH, f"no valid depth inside the collar box {box}", stamp_ns)]
        descriptors = collar_descriptors(depth, self.camera.intrinsics, box, self.model.finddd, (cu0, cv0))
        scores = lapel_probability(self.model, descriptors)
        scores[region <= 0] = 0.0
        event = LapelScores(
            header=self.header(LAPEL_SCORES, stamp_ns, self.frame_id), trial=self.trial, u0=u0, v0=v0,
            width=u1 - u0, height=v1 - v0, step=4 * (u1 - u0), data=scores.astype("<f4").tobytes(),
            depth=np.ascontiguousarray(region, dtype="<f4").tobytes(), frames=len(self.frames),
            model_sha256=self.model_sha256)
        return [(LAPEL_SCORES, event)]


def score_map(event: LapelScores) -> tuple[np.ndarray, np.ndarray]:
    """The scores and fused depth (h, w) float32 arrays of a score-map event."""
    shape = (event.height, event.width)
    return (np.frombuffer(event.data, "<f4").reshape(shape).astype(np.float32),
            np.frombuffer(event.depth, "<f4").reshape(shape).astype(np.float32))
