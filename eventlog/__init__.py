"""eventlog: event-sourced logging and replay for robot grasping experiments."""

from importlib.metadata import PackageNotFoundError, version

from .quiet_import import import_silently

try:
    __version__ = version("eventlog")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0"

# pybullet prints its build time on stderr when first imported; load it quietly here, once, so
# that every command's output (one-line errors, JSON) stays clean.
import_silently("pybullet")
