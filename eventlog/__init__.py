"""eventlog: event-sourced logging and replay for robot grasping experiments."""

from eventlog.quiet_import import import_silently

__version__ = "0.1.0"
"""The one version number: the package's, and the one results files record in their provenance."""

# pybullet prints its build time on stderr when first imported; load it quietly here, once, so
# that every command's output (one-line errors, JSON) stays clean.
import_silently("pybullet")
