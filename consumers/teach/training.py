"""Training pixels for the lapel model, from labelled recordings (the truth topic ShirtTruth).

Labels per pixel come from the truth geometry: inside the TRUE collar box, a pixel lies on the
lapel when its fused depth stands at least ``raise_m`` above the shirt surface of the box,
the ``surface_percentile`` of the box's valid depths (the folded collar is the raised fabric;
the surface is the shirt body around and inside the collar). Pixels of the box outside that are
negatives; pixels without depth are left out.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator

import msgspec
import numpy as np

from schemas import CameraCalibration, Event, RawImage, ShirtTruth, TrialStart, topics

from .camera import InputError, Intrinsics, depth_metres
from .collar import Box, collar_descriptors, fuse_depth
from .finddd import FindddParams
from .lapel_model import LapelSample

TRAINING_TOPICS = (topics.TRIAL, topics.KINECT_CALIBRATION, topics.KINECT_DEPTH, topics.TRUTH_SHIRT)


class LabelParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    raise_m: float = 0.004
    surface_percentile: float = 75.0
    max_frames: int = 3
    """Depth frames of a trial fused, as the scorer does."""
    pixels: int = 1500
    """Training pixels drawn per trial (seeded), half from each class when it has enough."""
    seed: int = 0

    def describe(self) -> str:
        return (f"lapel = true collar box pixel at least {self.raise_m * 1000:.1f} mm above the "
                f"{self.surface_percentile:.0f}th percentile of the box depth")


def lapel_labels(depth: np.ndarray, params: LabelParams) -> np.ndarray:
    """Lapel labels (h, w) of the box's fused depth: -1 no depth, 1 lapel, 0 not lapel."""
    valid = depth > 0
    labels = np.full(depth.shape, -1, np.int8)
    if not valid.any():
        return labels
    surface = np.percentile(depth[valid], params.surface_percentile)
    labels[valid] = (depth[valid] <= surface - params.raise_m).astype(np.int8)
    return labels


def truth_box(truth: ShirtTruth, width: int, height: int) -> Box | None:
    """The true collar box clipped to the image, or None when nothing of it is inside."""
    u0, v0 = max(truth.collar_u0, 0), max(truth.collar_v0, 0)
    u1, v1 = min(truth.collar_u1, width), min(truth.collar_v1, height)
    return (u0, v0, u1, v1) if u1 > u0 and v1 > v0 else None


def trial_sample(trial: int, frames: list[np.ndarray], intr: Intrinsics, truth: ShirtTruth,
                 finddd: FindddParams, params: LabelParams) -> LapelSample | None:
    """The labelled training pixels of one trial, or None when it has none of both classes."""
    depth = fuse_depth(frames)
    box = truth_box(truth, depth.shape[1], depth.shape[0])
    if box is None:
        return None
    u0, v0, u1, v1 = box
    labels = lapel_labels(depth[v0:v1, u0:u1], params).ravel()
    descriptors = collar_descriptors(depth, intr, box, finddd).reshape(finddd.dims, -1)
    rng = np.random.default_rng(np.random.SeedSequence([params.seed, trial]))
    chosen = []
    for cls in (1, 0):
        idx = np.flatnonzero(labels == cls)
        if idx.size == 0:
            return None
        chosen.append(rng.choice(idx, size=min(idx.size, params.pixels // 2), replace=False))
    pick = np.sort(np.concatenate(chosen))
    return LapelSample(trial=trial, descriptors=descriptors[:, pick].T.copy(), labels=labels[pick] == 1)


def training_samples(events: Iterable[tuple[str, Event]], finddd: FindddParams,
                     params: LabelParams) -> Iterator[LapelSample | str]:
    """Labelled pixels of every trial of a recording's events, or a one-line reason per trial skipped."""
    intr: Intrinsics | None = None
    trial, frames, truth = -1, [], None

    def close() -> LapelSample | str | None:
        if trial < 0:
            return None
        if truth is None or not frames or intr is None:
            what = "no ShirtTruth" if truth is None else "no usable depth" if not frames else "no calibration"
            return f"trial {trial}: {what}, not used for training"
        sample = trial_sample(trial, frames, intr, truth, finddd, params)
        return sample if sample is not None else f"trial {trial}: collar box has no pixels of both classes"

    for topic, event in events:
        if isinstance(event, TrialStart):
            done = close()
            if done is not None:
                yield done
            trial, frames, truth = event.trial, [], None
        elif isinstance(event, CameraCalibration):
            try:
                intr = Intrinsics.from_calibration(event)
            except InputError:
                intr = None
        elif isinstance(event, RawImage) and topic == topics.KINECT_DEPTH and len(frames) < params.max_frames:
            try:
                depth = depth_metres(event)
            except InputError:
                continue
            if depth.any() and (not frames or depth.shape == frames[0].shape):
                frames.append(depth)
        elif isinstance(event, ShirtTruth):
            truth = event
    done = close()
    if done is not None:
        yield done
