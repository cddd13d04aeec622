"""Seeded random streams of the consumers: one numpy Generator per (seed, keys...)."""

from __future__ import annotations

import numpy as np

WORD = 2 ** 64
"""Seeds and keys are taken modulo this (numpy's seed words are unsigned)."""


def seeded_rng(seed: int, *keys: int) -> np.random.Generator:
    """The Generator of ``SeedSequence([seed, *keys])``, every number taken modulo 2**64.

    ``SeedSequence`` refuses negative entropy; modulo 2**64 a negative trial number still names
    one fixed stream (-1 is 2**64 - 1). Numbers in [0, 2**64) are used as they are, so
    ``seeded_rng(seed, trial)`` draws what ``SeedSequence([seed, trial])`` does.
    """
    return np.random.default_rng(np.random.SeedSequence([int(k) % WORD for k in (seed, *keys)]))
