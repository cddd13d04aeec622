"""The ``eventlog`` command line: one verb per job, one-line errors, exit 2 on bad input."""

from __future__ import annotations

import os
import sys

from ..errors import EventlogError
# Importing the verb modules registers their commands, listed by --help in this order.
from . import log_verbs  # noqa: F401, I001
from . import derive_verbs  # noqa: F401
from . import experiment_verbs  # noqa: F401
from . import golden_verbs  # noqa: F401
from . import bench_verbs  # noqa: F401
from .options import app

__all__ = ["app", "main"]


def main() -> None:
    """Entry point: run the app, turning every error into one line on stderr."""
    try:
        app()
    except EventlogError as e:
        fail(str(e), 2)
    except Exception as e:  # the last line of defence: users never see a traceback
        if os.environ.get("EVENTLOG_DEBUG"):
            raise
        fail(f"internal error: {type(e).__name__}: {e} (EVENTLOG_DEBUG=1 shows the traceback)", 1)


def fail(message: str, code: int) -> None:
    """Print ``eventlog: message`` as one line on stderr and exit with ``code``."""
    sys.stderr.write(f"eventlog: {' '.join(message.split())}\n")
    sys.exit(code)
