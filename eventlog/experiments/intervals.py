"""Confidence intervals for the experiments' tables: a bootstrap over trials for means, Wilson for rates."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

LEVEL = 0.95
"""Confidence level of every interval."""
Z = 1.959963984540054
"""The standard normal quantile of (1 + LEVEL) / 2."""
RESAMPLES = 2000
"""Bootstrap resamples."""
BOOTSTRAP_SEED = 0
"""The bootstrap's own RNG seed: the same trials give the same interval."""


@dataclass(frozen=True)
class Interval:
    """An estimate with its LEVEL confidence interval."""

    value: float
    low: float
    high: float

    def text(self, fmt: str = ".2f", unit: str = "") -> str:
        """``value [low, high]unit``."""
        return f"{self.value:{fmt}} [{self.low:{fmt}}, {self.high:{fmt}}]{unit}"


def bootstrap_mean(values: Sequence[float], resamples: int = RESAMPLES, seed: int = BOOTSTRAP_SEED) -> Interval | None:
    """The mean of ``values`` with a percentile-bootstrap interval (trials resampled with replacement);
    None without values."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return None
    if not np.all(np.isfinite(x)):
        raise ValueError("bootstrap_mean needs finite values")
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, (resamples, x.size))].mean(axis=1)
    low, high = np.quantile(means, [(1.0 - LEVEL) / 2, (1.0 + LEVEL) / 2])
    return Interval(float(x.mean()), float(low), float(high))


def wilson(successes: int, trials: int) -> Interval | None:
    """The rate successes / trials with its Wilson score interval; None without trials."""
    if not 0 <= successes <= trials:
        raise ValueError(f"wilson needs 0 <= successes <= trials, not {successes} of {trials}")
    if trials == 0:
        return None
    p = successes / trials
    denominator = 1.0 + Z * Z / trials
    centre = (p + Z * Z / (2 * trials)) / denominator
    half = Z * math.sqrt(p * (1.0 - p) / trials + Z * Z / (4 * trials * trials)) / denominator
    return Interval(p, max(0.0, centre - half), min(1.0, centre + half))
