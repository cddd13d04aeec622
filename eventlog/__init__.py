"""eventlog: event-sourced logging and replay for robot grasping experiments.

The public API (everything else is private by name)::

    import eventlog
    with eventlog.open("session.mcap", topics=["eventlog/laser/sample"]) as log:
        for topic, event in log.events():
            ...

Names load on first use, so opening a log does not import zenoh, rerun or pybullet.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
"""The one version number: the package's, and the one results files record in their provenance."""

_EXPORTS = {
    "open": "eventlog.log", "Log": "eventlog.log", "TopicInfo": "eventlog.log", "Summary": "eventlog.log",
    "Writer": "eventlog.files.writer", "Publisher": "eventlog.publisher", "replay": "eventlog.runner",
    "run": "eventlog.runner", "EventlogError": "eventlog.errors", "Event": "schemas", "Header": "schemas",
    "Consumer": "consumers", "Output": "consumers", "export": "eventlog.files.export",
}
_ALIASES = {"Writer": "LogWriter"}

__all__ = ["Consumer", "Event", "EventlogError", "Header", "Log", "Output", "Publisher", "Summary", "TopicInfo",
           "Writer", "__version__", "export", "open", "replay", "run"]

if TYPE_CHECKING:
    from consumers import Consumer, Output
    from eventlog.errors import EventlogError
    from eventlog.files.export import export
    from eventlog.files.writer import LogWriter as Writer
    from eventlog.log import Log, Summary, TopicInfo, open
    from eventlog.publisher import Publisher
    from eventlog.runner import replay, run
    from schemas import Event, Header


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'eventlog' has no attribute {name!r}")
    if module == "consumers":
        import_module("eventlog.runtime.consumer_specs")  # loads pybullet quietly first
    value = getattr(import_module(module), _ALIASES.get(name, name))
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
