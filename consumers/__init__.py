"""Pure, deterministic algorithms that map events to events."""

from . import (  # noqa: F401  (registers the laser and robot consumers)
    laser,
    robots,
    teach,  # noqa: F401  (registers the teach consumers)
)
from .base import CONSUMERS, Consumer, NoParams, Output
from .graph import ConsumerFailed, ConsumerGraph, GraphError

__all__ = ["CONSUMERS", "Consumer", "ConsumerFailed", "ConsumerGraph", "GraphError", "NoParams", "Output"]
