"""The collar box as a bag-of-features detector would report it, and the true collar box.

The detector of the teaching-grasps paper (Sec. 2.2, after Ramisa et al.) slides windows over
appearance and 3D-geometry features and reports the best-scoring box. Simulated here: a window a
little larger than the collar (``MARGIN``), its edges jittered by ``JITTER_PX``; in ``OFF_RATE`` of
the trials it fires on a collar-sized patch of the shirt next to the collar instead. These two
rates are our choice (the paper publishes none).
"""

from __future__ import annotations

import numpy as np

from schemas import CollarBox, Header

from . import kinect
from .scenes.shirt import ShirtParams, ShirtSurface, shirt_to_world

Box = tuple[int, int, int, int]
"""Pixels u0 <= u < u1, v0 <= v < v1."""

MARGIN = 0.12
"""Window margin round the collar on each side, share of the collar box size."""
JITTER_PX = 3.0
"""Standard deviation of each box edge, px."""
OFF_RATE = 0.05
"""Share of trials in which the box is off the collar."""


def true_collar_box(params: ShirtParams, surface: ShirtSurface) -> Box:
    """The image bounding box of the collar (band and leaves)."""
    x, y = np.meshgrid(surface.xs, surface.ys)
    pts = shirt_to_world(params, x[surface.collar], y[surface.collar], surface.height[surface.collar])
    uvz = kinect.project(pts)
    u0, v0 = np.floor(uvz[:, :2].min(axis=0)).astype(int)
    u1, v1 = np.ceil(uvz[:, :2].max(axis=0)).astype(int) + 1
    return _clip((int(u0), int(v0), int(u1), int(v1)))


def _clip(box: Box) -> Box:
    u0, v0, u1, v1 = box
    u0, u1 = max(0, min(u0, kinect.WIDTH - 1)), max(1, min(u1, kinect.WIDTH))
    v0, v1 = max(0, min(v0, kinect.HEIGHT - 1)), max(1, min(v1, kinect.HEIGHT))
    return u0, v0, max(u1, u0 + 1), max(v1, v0 + 1)


def detect_collar(rng: np.random.Generator, truth: Box) -> tuple[Box, float, bool]:
    """One detection: the reported box, its confidence, and whether it is off the collar."""
    u0, v0, u1, v1 = truth
    w, h = u1 - u0, v1 - v0
    off = bool(rng.random() < OFF_RATE)
    du = dv = 0.0
    if off:
        # A collar-sized patch of the shirt beside the collar: towards the body (-u) or a shoulder.
        du = -float(rng.uniform(0.6, 1.4)) * w
        dv = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.0, 0.8)) * h
    edges = np.array([u0 - MARGIN * w + du, v0 - MARGIN * h + dv, u1 + MARGIN * w + du, v1 + MARGIN * h + dv])
    edges = edges + rng.normal(0.0, JITTER_PX, 4)
    a, b, c, d = (int(round(float(e))) for e in edges)
    box = _clip((a, b, c, d))
    confidence = float(rng.uniform(0.35, 0.7) if off else rng.uniform(0.65, 0.97))
    return box, confidence, off


def collar_box(header: Header, box: Box, confidence: float) -> CollarBox:
    """The detection as a CollarBox event."""
    u0, v0, u1, v1 = box
    return CollarBox(header=header, u0=u0, v0=v0, u1=u1, v1=v1, confidence=confidence)
