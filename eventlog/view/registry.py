"""Which function shows each schema: family modules register themselves with ``@shows(schema)``."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from eventlog.files.reader import LogMessage
from eventlog.view.scene import Scene

Handler = Callable[[Scene, LogMessage, Any], None]
"""Shows one decoded event (third argument) of a message in the scene."""

HANDLERS: dict[str, Handler] = {}
"""Schema name -> the handler that shows its events."""


def shows(*schemas: str) -> Callable[[Handler], Handler]:
    """Register the decorated handler for these schema names."""
    def register(handler: Handler) -> Handler:
        for schema in schemas:
            if schema in HANDLERS:
                raise TypeError(f"schema {schema} is shown twice")
            HANDLERS[schema] = handler
        return handler
    return register
