"""Plugins: a lab's schemas, consumers and view hooks, declared under entry points by its own package.

- ``eventlog.schemas``: a module (or Struct) whose ``Event`` subclasses register by schema name;
- ``eventlog.consumers``: a module (or ``Consumer`` subclass) whose consumers register by name;
- ``eventlog.views``: a mapping from schema name to a view hook, ``hook(topic, event)`` returning
  ``(entity path, rerun archetype)`` pairs that ``eventlog view`` logs (``plots/...``, ``world/...``).

A plugin that fails to load (its import fails, or a name clashes with one already registered) is
skipped with a one-line message on stderr naming it; everything registered before stays as it was.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, MutableMapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from importlib.metadata import EntryPoint

SCHEMAS_GROUP = "eventlog.schemas"
CONSUMERS_GROUP = "eventlog.consumers"
VIEWS_GROUP = "eventlog.views"

ViewHook = Callable[[str, Any], Iterable[tuple[str, Any]]]
"""``hook(topic, event)`` -> ``[(entity path, rerun archetype), ...]``."""


@dataclass(frozen=True)
class Plugin:
    """The distribution an entry point belongs to."""

    package: str
    version: str

    def __str__(self) -> str:
        return f"{self.package} {self.version}"


SCHEMA_ORIGIN: dict[str, Plugin] = {}
"""Schema name -> the plugin that registered it (built-in schemas are absent)."""
CONSUMER_ORIGIN: dict[str, Plugin] = {}
"""Consumer name -> the plugin that registered it (built-in consumers are absent)."""
VIEWS: dict[str, ViewHook] = {}
"""Schema name -> the view hook a plugin gave it."""
ERRORS: list[str] = []
"""One line per plugin that failed to load, in the order they failed."""
_loaded: set[str] = set()


def load_schemas() -> None:
    """Register the schemas of every installed plugin (once per process)."""
    from schemas import SCHEMAS

    _load(SCHEMAS_GROUP, SCHEMAS, SCHEMA_ORIGIN)


def load_consumers() -> None:
    """Register the consumers (and, first, the schemas) of every installed plugin (once per process)."""
    from consumers import CONSUMERS

    load_schemas()
    _load(CONSUMERS_GROUP, CONSUMERS, CONSUMER_ORIGIN)


def load_views() -> None:
    """Collect the view hooks of every installed plugin (once per process)."""
    load_schemas()
    if VIEWS_GROUP in _loaded:
        return
    _loaded.add(VIEWS_GROUP)
    for ep in _entry_points(VIEWS_GROUP):
        plugin = plugin_of(ep)
        try:
            hooks = ep.load()
            if not isinstance(hooks, dict) or not all(callable(h) for h in hooks.values()):
                raise TypeError("a view entry point must be a dict of schema name -> callable")
        except Exception as e:  # any failure of a third-party import is reported, not raised
            _failed(plugin, ep, e)
            continue
        clash = sorted(set(hooks) & set(VIEWS))
        if clash:
            _failed(plugin, ep, TypeError(f"schema {clash[0]} already has a view hook"))
            continue
        VIEWS.update(hooks)


def _load(group: str, registry: MutableMapping[str, Any], origin: dict[str, Plugin]) -> None:
    if group in _loaded:
        return
    _loaded.add(group)
    for ep in _entry_points(group):
        plugin = plugin_of(ep)
        before = dict(registry)
        try:
            ep.load()
        except Exception as e:  # a plugin's failed import or a name clash: skip it, keep the rest
            for name in set(registry) - set(before):
                del registry[name]
            _failed(plugin, ep, e)
            continue
        for name in set(registry) - set(before):
            origin[name] = plugin


def _entry_points(group: str) -> list[EntryPoint]:
    from importlib.metadata import entry_points  # ~0.1 s to import: only when a log is read or written

    return sorted(entry_points(group=group), key=lambda ep: (ep.dist.name if ep.dist else "", ep.name))


def plugin_of(ep: EntryPoint) -> Plugin:
    """The package and version that declare an entry point."""
    return Plugin(ep.dist.name, ep.dist.version) if ep.dist is not None else Plugin(ep.value, "?")


def _failed(plugin: Plugin, ep: EntryPoint, error: BaseException) -> None:
    text = " ".join(str(error).split()) or type(error).__name__
    line = f"plugin {plugin} ({ep.group} {ep.name} = {ep.value}) skipped: {type(error).__name__}: {text}"
    ERRORS.append(line)
    sys.stderr.write(f"eventlog: {line}\n")


def origin_note(consumer: str) -> str:
    """`` (plugin NAME VERSION)`` for a plugin's consumer, "" for a built-in one (for error messages)."""
    plugin = CONSUMER_ORIGIN.get(consumer)
    return f" (plugin {plugin})" if plugin else ""
