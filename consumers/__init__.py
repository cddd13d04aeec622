"""Pure, deterministic algorithms that map events to events."""

from .base import CONSUMERS, Consumer, NoParams, Output
from .graph import ConsumerGraph, GraphError
from . import teach  # noqa: F401  (registers the teach consumers)
from . import laser, robots  # noqa: F401  (registers the laser and robot consumers)

__all__ = ["CONSUMERS", "Consumer", "ConsumerGraph", "GraphError", "NoParams", "Output"]
