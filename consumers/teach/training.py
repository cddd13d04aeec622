"""Training pixels for the lapel model, from labelled recordings (the truth topic ShirtTruth).

Labels per pixel come from the truth geometry. Inside the TRUE collar box, a pixel lies on the
lapel when both
- its fused depth stands at least ``raise_m`` above the shirt surface of the box, the
  ``surface_percentile`` of the box's valid depths (the collar is the raised, folded fabric; the
  surface is the shirt body round and inside it), and
- it lies in front of the neck: its surface point, back-projected through the camera and taken
  into the shirt frame of ShirtTruth (origin at the neck centre, +x towards the back of the
  neck), has x below ``front_m`` (the lapels are the collar leaves folding down towards the
  placket, not the band standing at the back of the neck).
Every other box pixel with depth is a negative; pixels without depth are left out.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Annotated

import msgspec
import numpy as np

from schemas import Event, RawImage, ShirtTruth, TrialStart, topics
from schemas.conventions.rng import seeded_rng
from schemas.conventions.rotations import rotation
from schemas.conventions.transforms import array

from .camera import InputError, Intrinsics, Rigid, depth_metres
from .camera_state import CAMERA_TOPICS, CameraState
from .collar import Box, collar_descriptors, fuse_depth
from .finddd import FindddParams
from .lapel_model import LapelSample

TRAINING_TOPICS = (topics.TRIAL, *CAMERA_TOPICS, topics.KINECT_DEPTH, topics.TRUTH_SHIRT)


class LabelParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """How the lapel model's training pixels are labelled and drawn (``eventlog train finddd``; the module
    docstring gives the labelling rule)."""

    raise_m: Annotated[float, msgspec.Meta(ge=0.0)] = 0.004
    """Height above the shirt surface from which a box pixel is raised (collar), m."""
    surface_percentile: Annotated[float, msgspec.Meta(ge=0.0, le=100.0)] = 75.0
    """Percentile of the box's valid depths taken as the shirt surface."""
    front_m: float = 0.0
    """Lapel pixels lie below this shirt-frame x (m; 0 is the neck centre)."""
    max_frames: Annotated[int, msgspec.Meta(ge=1)] = 3
    """Depth frames of a trial fused, as the scorer does."""
    pixels: Annotated[int, msgspec.Meta(ge=2)] = 1500
    """Training pixels drawn per trial (seeded), half from each class when it has enough."""
    seed: Annotated[int, msgspec.Meta(ge=0)] = 0
    """Seed of the pixel draw."""

    def describe(self) -> str:
        """The labelling rule in words, as the model file records it."""
        return (f"lapel = true collar box pixel at least {self.raise_m * 1000:.1f} mm above the "
                f"{self.surface_percentile:.0f}th percentile of the box depth, with shirt-frame x < "
                f"{self.front_m * 1000:.0f} mm (in front of the neck centre)")


def lapel_labels(depth: np.ndarray, front: np.ndarray, params: LabelParams) -> np.ndarray:
    """Lapel labels (h, w) of the box's fused depth and its in-front-of-the-neck mask:
    -1 no depth, 1 lapel, 0 not lapel."""
    valid = depth > 0
    labels = np.full(depth.shape, -1, np.int8)
    if not valid.any():
        return labels
    surface = np.percentile(depth[valid], params.surface_percentile)
    raised = depth <= surface - params.raise_m
    labels[valid] = (raised & front)[valid].astype(np.int8)
    return labels


def shirt_x(depth: np.ndarray, box: Box, intr: Intrinsics, camera: Rigid, truth: ShirtTruth) -> np.ndarray:
    """The shirt-frame x (m) of the surface point of every box pixel (depth (h, w) of the box)."""
    u0, v0, u1, v1 = box
    u, v = np.meshgrid(np.arange(u0, u1, dtype=float), np.arange(v0, v1, dtype=float))
    cam = np.stack([(u - intr.cx) * depth / intr.fx, (v - intr.cy) * depth / intr.fy, depth], axis=-1)
    world = cam @ camera.R.T + camera.t
    shirt = Rigid(rotation(truth.pose.orientation), array(truth.pose.position))
    return (world - shirt.t) @ shirt.R[:, 0]


def truth_box(truth: ShirtTruth, width: int, height: int) -> Box | None:
    """The true collar box clipped to the image, or None when nothing of it is inside."""
    u0, v0 = max(truth.collar_u0, 0), max(truth.collar_v0, 0)
    u1, v1 = min(truth.collar_u1, width), min(truth.collar_v1, height)
    return (u0, v0, u1, v1) if u1 > u0 and v1 > v0 else None


def trial_sample(trial: int, frames: list[np.ndarray], intr: Intrinsics, camera: Rigid, truth: ShirtTruth,
                 finddd: FindddParams, params: LabelParams) -> LapelSample | None:
    """The labelled training pixels of one trial, or None when it has none of both classes."""
    depth = fuse_depth(frames)
    box = truth_box(truth, depth.shape[1], depth.shape[0])
    if box is None:
        return None
    u0, v0, u1, v1 = box
    region = depth[v0:v1, u0:u1]
    front = shirt_x(region, box, intr, camera, truth) < params.front_m
    labels = lapel_labels(region, front, params).ravel()
    descriptors = collar_descriptors(depth, intr, box, finddd).reshape(finddd.dims, -1)
    rng = seeded_rng(params.seed, trial)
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
    """Labelled pixels of every trial of a recording's events, or a one-line reason per trial skipped.
    Any trial number will do, negative ones too."""
    camera = CameraState()
    trial: int | None = None
    frames: list[np.ndarray] = []
    truth: ShirtTruth | None = None

    def close() -> LapelSample | str | None:
        if trial is None:
            return None
        missing = camera.missing()
        if truth is None or not frames or missing:
            what = "no ShirtTruth" if truth is None else "no usable depth" if not frames else missing
            return f"trial {trial}: {what}, not used for training"
        assert camera.intrinsics is not None and camera.pose is not None
        sample = trial_sample(trial, frames, camera.intrinsics, camera.pose, truth, finddd, params)
        return sample if sample is not None else f"trial {trial}: collar box has no pixels of both classes"

    for topic, event in events:
        if isinstance(event, TrialStart):
            done = close()
            if done is not None:
                yield done
            trial, frames, truth = event.trial, [], None
        elif topic in CAMERA_TOPICS:
            camera.take(event)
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
