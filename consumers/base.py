"""The consumer interface: a pure, deterministic map from events to events.

A consumer declares the topics it reads (``inputs``) and the topics and schemas it writes
(``outputs``), takes its parameters as a msgspec Struct (``Params``), and keeps whatever state it
needs in the object, built only from the events it is fed. It never imports zenoh and never opens
files: parameters named in ``file_params`` are paths that the shell reads and hands over as bytes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable, Mapping
from typing import ClassVar

import msgspec

from schemas import Event, Header
from schemas._base import same_definition
from schemas.conventions.clock import Stamper

Output = tuple[str, Event]
"""A derived event and the topic it goes on."""

CONSUMERS: dict[str, type[Consumer]] = {}
"""Every consumer class, by name."""


class NoParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Parameters of a consumer that takes none."""


class Consumer(ABC):
    """Base class of consumers; subclasses set the class attributes and ``on_event``."""

    name: ClassVar[str]
    version: ClassVar[str] = "1"
    Params: ClassVar[type[msgspec.Struct]] = NoParams
    inputs: ClassVar[tuple[str, ...]] = ()
    outputs: ClassVar[dict[str, type[Event]]] = {}
    file_params: ClassVar[tuple[str, ...]] = ()
    """Names of ``Params`` fields that are file paths; their bytes arrive in ``files``."""
    model_files: ClassVar[tuple[str, ...]] = ()
    """Files the consumer's code loads by itself (robot models such as URDFs): named so provenance hashes them."""

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if "name" in cls.__dict__:
            known = CONSUMERS.get(cls.name)
            if known is not None and not same_definition(known, cls):
                raise TypeError(f"consumer {cls.name} is defined twice")  # not just this one run again
            CONSUMERS[cls.name] = cls

    def __init__(self, params: msgspec.Struct | None = None, files: Mapping[str, bytes] | None = None):
        self.params = params if params is not None else self.Params()
        self.files = dict(files or {})
        missing = [f for f in self.file_params if f not in self.files]
        if missing:
            raise ValueError(f"consumer {self.name} needs the contents of {', '.join(missing)}")
        self._stamper = Stamper()

    def header(self, topic: str, stamp_ns: int, frame_id: str = "") -> Header:
        """The next header on an output topic: its own sequence, the stamp of the causing event."""
        return self._stamper.header(topic, stamp_ns, frame_id)

    @classmethod
    def check_file(cls, param: str, data: bytes) -> None:
        """Refuse the contents of file parameter ``param`` with a ValueError when they cannot be what it names
        (checked when the shell reads the file, before any event); the default takes any bytes."""
        return None

    @abstractmethod
    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        """Take one input event; return the events it derives (possibly none)."""

    def finish(self) -> Iterable[Output]:
        """The end of the stream: return whatever is derived from all events together."""
        return ()
