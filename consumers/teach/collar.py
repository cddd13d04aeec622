"""The collar region of a trial: its box in the image, the fused depth and its descriptors."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from schemas import CollarBox

from .camera import InputError, Intrinsics
from .finddd import FindddParams, finddd

Box = tuple[int, int, int, int]
"""(u0, v0, u1, v1): pixels u0 <= u < u1, v0 <= v < v1."""


def clip_box(box: CollarBox, width: int, height: int) -> Box:
    """The collar box clipped to the image; an error when nothing of it is inside."""
    u0, v0 = max(box.u0, 0), max(box.v0, 0)
    u1, v1 = min(box.u1, width), min(box.v1, height)
    if u1 - u0 < 1 or v1 - v0 < 1:
        raise InputError(f"collar box u {box.u0}..{box.u1} v {box.v0}..{box.v1} is empty or outside "
                         f"the {width}x{height} image")
    return u0, v0, u1, v1


def fuse_depth(frames: Sequence[np.ndarray]) -> np.ndarray:
    """Per-pixel median of the valid (non-zero) readings of same-size depth frames; 0 where none.

    The frames are ordered pixel by pixel with a sorting network of whole-frame minima and maxima
    (odd-even transposition: as many rounds as frames), missing readings last."""
    ordered = [np.where(f > 0, f, np.inf).astype(np.float32) for f in frames]
    count = np.asarray(np.sum([f < np.inf for f in ordered], axis=0, dtype=np.intp))
    for start in range(len(ordered)):
        for i in range(start % 2, len(ordered) - 1, 2):
            low = np.minimum(ordered[i], ordered[i + 1])
            np.maximum(ordered[i], ordered[i + 1], out=ordered[i + 1])
            ordered[i] = low
    stack = np.stack(ordered)
    lo = np.take_along_axis(stack, np.maximum((count - 1) // 2, 0)[None], axis=0)[0]
    hi = np.take_along_axis(stack, count[None] // 2, axis=0)[0]
    fused = np.zeros(lo.shape, np.float32)
    np.multiply(lo + hi, 0.5, out=fused, where=count > 0)
    return fused


def with_margin(box: Box, margin: int, width: int, height: int) -> Box:
    """The box grown by ``margin`` pixels on every side, within the image."""
    u0, v0, u1, v1 = box
    return max(u0 - margin, 0), max(v0 - margin, 0), min(u1 + margin, width), min(v1 + margin, height)


def collar_descriptors(depth: np.ndarray, intr: Intrinsics, box: Box, params: FindddParams,
                       origin: tuple[int, int] = (0, 0)) -> np.ndarray:
    """FINDDD descriptors (D, h, w) of the box pixels, computed on the box plus the margin the
    descriptors depend on (depth outside the image counts as missing). ``depth`` may be a crop of
    the image whose top-left pixel is ``origin`` (u, v); ``box`` is in image pixels."""
    ou, ov = origin
    u0, v0, u1, v1 = box[0] - ou, box[1] - ov, box[2] - ou, box[3] - ov
    cu0, cv0, cu1, cv1 = with_margin((u0, v0, u1, v1), params.margin, depth.shape[1], depth.shape[0])
    crop = depth[cv0:cv1, cu0:cu1]
    return finddd(crop, intr.shifted(cu0 + ou, cv0 + ov), params, (u0 - cu0, v0 - cv0, u1 - cu0, v1 - cv0))
