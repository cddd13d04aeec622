"""The event base class, its header, and the registry from schema name to Struct."""

from __future__ import annotations

from typing import Any, ClassVar

import msgspec

MAX_STAMP_NS = 2**63 - 1
"""The latest header stamp (int64 nanoseconds, as every timeline and table reads them): one before 1970 or past it
is out of range."""
SCHEMAS: dict[str, type[Event]] = {}
"""Every event type, by its schema name (e.g. ``eventlog.LeapFrame``)."""


class Header(msgspec.Struct, frozen=True):
    """Where an event stands in its stream: sequence number, simulated stamp and frame."""

    seq: int
    stamp_ns: int
    frame_id: str = ""


class Event(msgspec.Struct, kw_only=True, omit_defaults=True):
    """Base of every event. Public subclasses register as ``eventlog.<ClassName>`` or their ``__schema__``.

    Fields at their default are left out of the JSON (so None is absent, never null, as Foxglove reads it).
    """

    __schema__: ClassVar[str] = ""
    header: Header

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.__name__.startswith("_"):
            return
        name = cls.__dict__.get("__schema__") or f"eventlog.{cls.__name__}"
        known = SCHEMAS.get(name)
        if known is not None and known is not cls and not same_definition(known, cls):
            raise TypeError(f"schema name {name} is registered twice")
        cls.__schema__ = name
        SCHEMAS[name] = cls


def same_definition(old: type, new: type) -> bool:
    """Whether ``new`` is ``old`` defined again where it was (a notebook cell or a script run again): it replaces
    it, as a redefined function does (event and consumer registries both ask)."""
    return (old.__module__, old.__qualname__) == (new.__module__, new.__qualname__)


def lookup(name: str) -> type[Event] | None:
    """The Struct registered under a schema name, or None when it is unknown."""
    return SCHEMAS.get(name)
