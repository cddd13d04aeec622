"""Grasp features: the strongest local maxima of a lapel score map (the paper's feature row Y)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Annotated

import cv2
import msgspec
import numpy as np

from schemas import Event
from schemas.teach import GRASP_FEATURES, LAPEL_SCORES, GraspFeatures, LapelScores, ScoreMaximum

from ..base import Output
from .lapel import score_map
from .skips import TeachConsumer


def local_maxima(scores: np.ndarray, count: int, radius: int, min_score: float = 0.0) -> list[tuple[int, int, float]]:
    """The ``count`` strongest local maxima (row, col, score) of a map, strongest first, at least
    ``radius`` pixels apart (Chebyshev): peaks of a (2r+1)^2 dilation, then greedy suppression.
    Ties break by position (row-major), so the result is deterministic."""
    k = np.ones((2 * radius + 1, 2 * radius + 1), np.uint8)
    peaks = (scores >= cv2.dilate(scores, k, borderType=cv2.BORDER_REPLICATE)) & (scores > min_score)
    rows, cols = np.nonzero(peaks)
    order = np.lexsort((cols, rows, -scores[rows, cols]))
    kept: list[tuple[int, int, float]] = []
    for r, c in zip(rows[order], cols[order]):
        if all(max(abs(r - kr), abs(c - kc)) > radius for kr, kc, _ in kept):
            kept.append((int(r), int(c), float(scores[r, c])))
            if len(kept) == count:
                break
    return kept


def feature_row(maxima: list[ScoreMaximum], count: int) -> list[float]:
    """[u1..un, v1..vn, z1..zn, s1..sn] of the maxima, the last one repeated up to ``count``."""
    padded = maxima + [maxima[-1]] * (count - len(maxima))
    return ([m.u for m in padded] + [m.v for m in padded] + [m.z for m in padded] + [m.score for m in padded])


class FeatureParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Parameters of ``teach.features``: how many score maxima make a trial's feature row, how far apart."""

    count: Annotated[int, msgspec.Meta(ge=1, le=64)] = 4
    """Maxima per trial (4 in the paper: 16 features), 1 to 64."""
    radius: Annotated[int, msgspec.Meta(ge=0, le=320)] = 4
    """Non-maximum suppression radius, px: 0 to 320 (half the Kinect's 640 px width)."""


class GraspFeatureExtractor(TeachConsumer):
    """Turns each trial's score map into its feature row of local maxima (u, v, z, score)."""

    name = "teach.features"
    version = "1"
    Params = FeatureParams
    params: FeatureParams
    inputs = (LAPEL_SCORES,)
    outputs = {GRASP_FEATURES: GraspFeatures}

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        if not isinstance(event, LapelScores):
            return ()
        scores, depth = score_map(event)
        peaks = local_maxima(scores, self.params.count, self.params.radius)
        if not peaks:
            return [self.skip(topic, "the score map has no local maximum above 0", event.header.stamp_ns, event.trial)]
        maxima = [ScoreMaximum(u=float(event.u0 + c), v=float(event.v0 + r), z=float(depth[r, c]), score=s)
                  for r, c, s in peaks]
        features = GraspFeatures(header=self.header(GRASP_FEATURES, event.header.stamp_ns, event.header.frame_id),
                                 trial=event.trial, maxima=maxima, row=feature_row(maxima, self.params.count),
                                 found=len(maxima))
        return [(GRASP_FEATURES, features)]
