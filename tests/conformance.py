"""The MCAP conformance suite's files, vendored in ``tests/data/mcap-conformance`` (foxglove/mcap, MIT License).

For each variant the suite gives a ``.json`` listing the records of the file (chunks opened, message indexes and
padding left out) and the real ``.mcap`` beside it; the tests check eventlog's verbs against those listings.
"""

from __future__ import annotations

import json
import typing
from collections import Counter
from dataclasses import dataclass, fields
from functools import cached_property
from pathlib import Path
from typing import Any

from mcap import records as mcap_records
from mcap.records import Channel, DataEnd, McapRecord, Message

CONFORMANCE_DIR = Path(__file__).resolve().parent / "data" / "mcap-conformance"


def _record_types() -> dict[str, type[McapRecord]]:
    return {name: cls for name, cls in vars(mcap_records).items()
            if isinstance(cls, type) and issubclass(cls, McapRecord) and cls is not McapRecord}


RECORD_TYPES = _record_types()


def _value(kind: Any, raw: Any) -> Any:
    """A listing's field value (numbers as strings, bytes as lists of strings) as ``kind``."""
    if kind is int:
        return int(raw)
    if kind is str:
        return raw
    if kind is bytes:
        return bytes(int(b) for b in raw)
    key, value = typing.get_args(kind)
    return {_value(key, k): _value(value, v) for k, v in raw.items()}


def parse_record(entry: dict[str, Any]) -> McapRecord:
    """One ``{"type": ..., "fields": [[name, value], ...]}`` entry as its ``mcap.records`` object."""
    cls = RECORD_TYPES[entry["type"]]
    hints = typing.get_type_hints(cls)
    values = dict(entry["fields"])
    return cls(**{f.name: _value(hints[f.name], values[f.name]) for f in fields(cls)})


@dataclass(frozen=True)
class Case:
    """One conformance variant: its listing, its records and the writer features in its name."""

    listing: Path

    @property
    def name(self) -> str:
        return self.listing.stem

    @property
    def features(self) -> frozenset[str]:
        return frozenset(self.name.split("-")[1:])

    @property
    def mcap(self) -> Path:
        return self.listing.with_suffix(".mcap")

    @cached_property
    def records(self) -> tuple[McapRecord, ...]:
        return tuple(parse_record(entry) for entry in json.loads(self.listing.read_text())["records"])

    def data_records(self) -> list[McapRecord]:
        """The listed records of the data section (between the header and DataEnd)."""
        end = next(i for i, r in enumerate(self.records) if isinstance(r, DataEnd))
        return list(self.records[1:end])

    def of_type(self, cls: type[McapRecord]) -> list[Any]:
        return [r for r in self.data_records() if isinstance(r, cls)]

    @property
    def topics(self) -> Counter[str]:
        """Messages per topic, from the data section's channels and messages."""
        topic_of = {c.id: c.topic for c in self.of_type(Channel)}
        return Counter(topic_of[m.channel_id] for m in self.of_type(Message))


def cases(directory: Path = CONFORMANCE_DIR) -> list[Case]:
    """Every variant with a listing, sorted by name."""
    return sorted((Case(p) for p in directory.glob("*/*.json")), key=lambda c: c.name)
