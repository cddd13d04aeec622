"""A log opened from Python: typed events with topic and time filters, its topics, metadata and summary.

    import eventlog
    with eventlog.open("session.mcap", topics=["eventlog/laser/sample"], start=1.0, end=2.0) as log:
        for topic, event in log.events():
            ...
        table = log.to_pandas("eventlog/laser/sample")
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from eventlog.errors import EventlogError
from eventlog.files.codec import event_type
from eventlog.files.reader import LogMessage, LogReader
from schemas import MAX_STAMP_NS, Event

MAX_SECONDS = MAX_STAMP_NS / 1e9
"""The latest ``start``/``end`` (s): past it no stamp lies."""

if TYPE_CHECKING:
    import numpy
    import pandas
    import pyarrow


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a log: its schema name, message encoding and message count."""

    topic: str
    schema: str
    encoding: str
    messages: int


@dataclass(frozen=True)
class Summary:
    """What a log holds in numbers: messages, the log-time span, topics, and whether it is whole."""

    messages: int
    start_ns: int
    end_ns: int
    topics: int
    indexed: bool
    cut: str
    """Why reading stops early ("" when the file is whole)."""

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) / 1e9


class Log:
    """An MCAP log (a path or an fsspec URL) seen through optional topic and time filters.

    ``start`` and ``end`` are seconds from the log's first message; events are those with
    ``start <= t < end``. A cut file reads up to the damage when ``partial`` is set. Threads may read one log at
    once (each reads on a file handle of its own).
    """

    def __init__(self, source: str | Path, *, topics: Iterable[str] | str | None = None,
                 start: float | None = None, end: float | None = None, partial: bool = False):
        self._topics = [topics] if isinstance(topics, str) else None if topics is None else list(topics)
        for name, value in (("start", start), ("end", end)):
            if value is not None and (not math.isfinite(value) or not 0 <= value <= MAX_SECONDS):
                raise EventlogError(f"{name} must be a finite number of seconds from 0 to {MAX_SECONDS:.0f}, "
                                    f"not {value}")
        if start is not None and end is not None and end < start:
            raise EventlogError(f"end ({end} s) is before start ({start} s)")
        self._reader = LogReader(source, partial=partial)
        self.path = self._reader.source
        """The path or URL as given."""
        try:
            first = self.summary.start_ns
            self._start_ns = None if start is None else first + round(start * 1e9)
            self._end_ns = None if end is None else first + round(end * 1e9)
            self._check_topics(self._topics or (), in_view=False)
        except BaseException:
            self._reader.close()
            raise

    def close(self) -> None:
        """Close the file (``with eventlog.open(...) as log:`` does it at the end)."""
        self._reader.close()

    def __enter__(self) -> Log:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Every topic of the file (whatever the filter), by name, sorted."""
        contents = self._reader.contents
        counts = contents.statistics.channel_message_counts if contents.statistics else {}
        found = {}
        for channel in sorted(contents.channels.values(), key=lambda c: c.topic):
            schema = contents.schemas.get(channel.schema_id)
            found[channel.topic] = TopicInfo(channel.topic, schema.name if schema else "", channel.message_encoding,
                                             counts.get(channel.id, 0))
        return found

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """The file's metadata records (``session``, ``provenance``, ...) by name."""
        return {m.name: dict(m.metadata) for m in self._reader.contents.metadata}

    @property
    def summary(self) -> Summary:
        """Messages, log-time span, topic count, and whether the file is indexed and whole."""
        contents = self._reader.contents
        s = contents.statistics
        return Summary(messages=s.message_count if s else 0, start_ns=s.message_start_time if s else 0,
                       end_ns=s.message_end_time if s else 0, topics=len({c.topic for c in contents.channels.values()}),
                       indexed=contents.indexed, cut=contents.cut)

    def messages(self, topics: Iterable[str] | str | None = None, *, raw: bool = False) -> Iterator[LogMessage]:
        """Every message within the filters in (log_time, topic, sequence) order, with its bytes and times."""
        wanted = [topics] if isinstance(topics, str) else self._topics if topics is None else list(topics)
        if topics is not None:
            self._check_topics(wanted or (), in_view=True)
        return self._reader.messages(wanted, start_ns=self._start_ns, end_ns=self._end_ns, raw=raw)

    def _check_topics(self, topics: Iterable[str], *, in_view: bool) -> None:
        """Refuse topics the file does not have, or (``in_view``) that the topics it was opened with leave out."""
        unknown = sorted(set(topics) - set(self.topics))
        if unknown:
            raise EventlogError(f"{self.path}: no topic {', '.join(unknown)} (topics: {', '.join(self.topics)})")
        outside = sorted(set(topics) - set(self._topics)) if in_view and self._topics is not None else []
        if outside:
            raise EventlogError(f"{self.path}: topic {', '.join(outside)} is outside the topics this log was opened "
                                f"with ({', '.join(self._topics or ())})")

    def events(self, topics: Iterable[str] | str | None = None) -> Iterator[tuple[str, Event]]:
        """(topic, event) for every message of a known schema (built-in or plugin) within the filters; a topic
        named in ``topics`` whose schema is not registered is refused (``messages()`` reads it as bytes)."""
        for topic in [topics] if isinstance(topics, str) else topics or ():
            self._typed(topic)
        for m in self.messages(topics):
            if isinstance(m.event, Event):
                yield m.topic, m.event

    def _one_topic(self, topic: str) -> str:
        self._check_topics([topic], in_view=True)
        return topic

    def to_arrow(self, topic: str, *, images: bool = False) -> pyarrow.Table:
        """One topic as an Arrow table: ``log_time`` and the flattened fields (bytes fields only with ``images``)."""
        from eventlog.files.export import table_of

        return table_of(self.messages(self._one_topic(topic)), images=images)

    def to_pandas(self, topic: str, *, images: bool = False) -> pandas.DataFrame:
        """One topic as a pandas DataFrame (see ``to_arrow``)."""
        return self.to_arrow(topic, images=images).to_pandas()

    def array(self, topic: str, field: str) -> numpy.ndarray:
        """One field of a topic's events as a numpy array (``"range_m"``, ``"palm_position.x"``, ``"K"``)."""
        import numpy as np

        return np.asarray([_field(event, field, topic) for _, event in self.events(self._one_topic(topic))])

    def _typed(self, topic: str) -> None:
        """Refuse a topic with messages whose schema is not a registered event type."""
        info = self.topics.get(topic)
        if info is not None and info.messages and event_type(info.schema) is None:
            raise EventlogError(f"{self.path}: {topic} has no typed events (schema {info.schema!r} is not a "
                                "registered event type: is its plugin installed?): read it with messages() or "
                                "to_arrow()")

    def images(self, topic: str) -> Iterator[tuple[int, numpy.ndarray]]:
        """(log_time, pixels) of every ``foxglove.RawImage`` on a topic, as numpy arrays of height x width."""
        from eventlog.files.export import image_array

        for m in self.messages(self._one_topic(topic)):
            yield m.log_time, image_array(m.event, topic)


def _field(event: Event, path: Sequence[str] | str, topic: str) -> Any:
    value: Any = event
    for part in path.split(".") if isinstance(path, str) else path:
        if not hasattr(value, part):
            raise EventlogError(f"{topic}: {type(event).__name__} has no field {path}")
        value = getattr(value, part)
    return value


def open(source: str | Path, *, topics: Iterable[str] | str | None = None, start: float | None = None,
         end: float | None = None, partial: bool = False) -> Log:
    """Open an MCAP log (a path or any fsspec URL) for reading; see ``Log``."""
    return Log(source, topics=topics, start=start, end=end, partial=partial)
