"""eventlog: event-sourced logging and replay for robot grasping experiments."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("eventlog")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0"
