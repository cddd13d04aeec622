"""Noise and outlier removal for a drag's spot sequence, before the plane fit.

Two robust steps, both vectorised over the sequence:
- a Hampel filter on the spot distance from the pan-tilt origin: a range spike moves a spot along its
  beam, which for a depth-profile drag lies in the contour's own plane, so RANSAC cannot see it;
- the longest spatially continuous run: a drag that slides off the grasp part onto the table or the
  background jumps in 3D, and the part beyond the jump is not the grasp part's contour.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

MAD_TO_SIGMA = 1.4826
"""Scale from the median absolute deviation to the standard deviation of a normal distribution."""


def hampel_keep(values: np.ndarray, half_window: int, n_sigmas: float, floor: float) -> np.ndarray:
    """Mask of the values within ``n_sigmas`` robust deviations (at least ``floor``) of their window median."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return np.zeros(0, dtype=bool)
    padded = np.pad(values, half_window, mode="edge")
    windows = sliding_window_view(padded, 2 * half_window + 1)
    median = np.median(windows, axis=1)
    sigma = MAD_TO_SIGMA * np.median(np.abs(windows - median[:, None]), axis=1)
    return np.abs(values - median) <= np.maximum(n_sigmas * sigma, floor)


def longest_run(points: np.ndarray, max_gap: float) -> np.ndarray:
    """Mask of the longest run of consecutive points whose steps are all at most ``max_gap`` long.

    Ties go to the earliest run.
    """
    n = len(points)
    mask = np.zeros(n, dtype=bool)
    if n == 0:
        return mask
    breaks = np.flatnonzero(np.linalg.norm(np.diff(points, axis=0), axis=1) > max_gap) + 1
    starts = np.concatenate(([0], breaks))
    ends = np.concatenate((breaks, [n]))
    best = int(np.argmax(ends - starts))
    mask[starts[best]:ends[best]] = True
    return mask
