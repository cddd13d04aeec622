"""Seeded random streams: one independent numpy Generator per (session seed, key...)."""

from __future__ import annotations

import numpy as np


def rng_for(seed: int, *key: int) -> np.random.Generator:
    """The Generator of one stream of a session, e.g. ``rng_for(seed, trial, STREAM)``.

    Streams are derived with ``numpy.random.SeedSequence`` spawn keys, so they do not overlap and
    adding a stream never changes another.
    """
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(key)))
