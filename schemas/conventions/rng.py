"""Seeded random streams of producers and consumers: one numpy Generator per (seed, keys...)."""

from __future__ import annotations

import numpy as np

WORD = 2 ** 64
"""Seeds and keys are taken modulo this (numpy's seed words are unsigned)."""
MAX_SEED = 2**63 - 1
"""The largest seed a command takes (an int64, as files and tables hold it)."""


def seeded_rng(seed: int, *keys: int) -> np.random.Generator:
    """The Generator of stream ``keys`` of ``seed``: ``SeedSequence(seed, spawn_key=keys)``, numbers modulo 2**64.

    Spawn keys keep every stream apart (``(trial, 0)`` is not ``(trial,)``, as it would be were the keys
    appended to the entropy), and adding a stream never changes another. ``SeedSequence`` refuses negative
    numbers; modulo 2**64 a negative trial number still names one fixed stream (-1 is 2**64 - 1).
    """
    return np.random.default_rng(np.random.SeedSequence(int(seed) % WORD, spawn_key=tuple(int(k) % WORD for k in keys)))
