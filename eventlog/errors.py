"""The one error type the command line turns into a one-line message and exit code 2, and warnings."""

import sys


class EventlogError(Exception):
    """Bad input or a failed operation, with a message fit to show the user as it is."""


def warn(message: str) -> None:
    """Tell the user something that does not stop the command: one ``eventlog: warning: ...`` line on stderr."""
    sys.stderr.write(f"eventlog: warning: {' '.join(message.split())}\n")
