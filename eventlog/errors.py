"""The one error type the command line turns into a one-line message and exit code 2."""


class EventlogError(Exception):
    """Bad input or a failed operation, with a message fit to show the user as it is."""
