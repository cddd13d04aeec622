"""The old import path of ``schemas.conventions.rng``, kept only for ``consumers/robots`` (task D moves
those modules onto ``schemas.conventions`` and deletes this one)."""

from schemas.conventions.rng import seeded_rng

__all__ = ["seeded_rng"]
