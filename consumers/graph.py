"""A small DAG of consumers, wired by their declared topics, fed one event at a time."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Sequence

from schemas import Event

from .base import Consumer, Output


class GraphError(ValueError):
    """The consumers cannot be wired (two write one topic, they read each other in a cycle), or one of them
    wrote what it did not declare; ``consumer`` names the one at fault when there is one."""

    def __init__(self, message: str, consumer: str = ""):
        super().__init__(message)
        self.consumer = consumer


class ConsumerFailed(Exception):
    """A consumer raised while it took an event or finished (the cause is its error): the same events make it fail
    the same way, so it is reported, never retried; ``consumer`` names it."""

    def __init__(self, message: str, consumer: str = ""):
        super().__init__(message)
        self.consumer = consumer


def _failed(consumer: Consumer, where: str, error: Exception) -> ConsumerFailed:
    lines = str(error).strip().splitlines()
    return ConsumerFailed(f"consumer {consumer.name} failed {where}: {type(error).__name__}"
                          f"{': ' + lines[0] if lines else ''}", consumer.name)


class ConsumerGraph:
    """Routes every event to the consumers that read its topic, and their outputs onwards.

    Consumers run in a fixed topological order (ties by name), so the outputs of one input
    event come out in the same order every time.
    """

    def __init__(self, consumers: Sequence[Consumer]):
        writers: dict[str, Consumer] = {}
        for c in consumers:
            for topic in c.outputs:
                if topic in writers:
                    raise GraphError(f"topic {topic} is written by both {writers[topic].name} and {c.name}")
                writers[topic] = c
        self.consumers = _topological(consumers, writers)
        self._readers: dict[str, list[Consumer]] = defaultdict(list)
        for c in self.consumers:
            for topic in c.inputs:
                self._readers[topic].append(c)
        self.output_schemas = {t: s for c in self.consumers for t, s in c.outputs.items()}
        self._writers = {t: c.name for t, c in writers.items()}

    def output_failed(self, topic: str, why: str) -> ConsumerFailed | None:
        """The failure of the consumer whose event on ``topic`` could not go on (``why``: "cannot be written: ...");
        None when no consumer here writes that topic."""
        name = self._writers.get(topic)
        return None if name is None else ConsumerFailed(f"consumer {name} wrote an event that {why}", name)

    @property
    def inputs(self) -> set[str]:
        """The topics the graph needs from outside (read by a consumer, written by none)."""
        return {t for c in self.consumers for t in c.inputs} - set(self.output_schemas)

    def feed(self, topic: str, event: Event) -> list[Output]:
        """Push one event through the graph; return every event derived from it, in order."""
        derived: list[Output] = []
        self._route([(topic, event)], derived)
        return derived

    def finish(self) -> list[Output]:
        """End the stream: each consumer in order finishes, and what it derives flows downstream."""
        derived: list[Output] = []
        for c in self.consumers:
            try:
                outputs = _checked(c, c.finish())
            except (GraphError, ConsumerFailed):
                raise
            except Exception as e:
                raise _failed(c, "when the stream ended", e) from e
            derived.extend(outputs)
            self._route(outputs, derived)
        return derived

    def _route(self, pending: Iterable[Output], derived: list[Output]) -> None:
        for topic, event in pending:
            for c in self._readers.get(topic, ()):
                try:
                    outputs = _checked(c, c.on_event(topic, event))
                except (GraphError, ConsumerFailed):
                    raise
                except Exception as e:
                    raise _failed(c, f"on {topic} seq {event.header.seq}", e) from e
                derived.extend(outputs)
                self._route(outputs, derived)


def _checked(consumer: Consumer, outputs: Iterable[Output]) -> list[Output]:
    outputs = list(outputs)
    for topic, event in outputs:
        schema = consumer.outputs.get(topic)
        if schema is None:
            raise GraphError(f"consumer {consumer.name} wrote {type(event).__name__} on undeclared topic {topic}",
                             consumer.name)
        if type(event) is not schema:
            raise GraphError(f"consumer {consumer.name} wrote {type(event).__name__} on {topic}, "
                             f"declared as {schema.__name__}", consumer.name)
    return outputs


def _topological(consumers: Sequence[Consumer], writers: dict[str, Consumer]) -> list[Consumer]:
    ordered: list[Consumer] = []
    state: dict[int, str] = {}

    def visit(c: Consumer) -> None:
        if state.get(id(c)) == "done":
            return
        if state.get(id(c)) == "visiting":
            raise GraphError(f"consumers read each other in a cycle through {c.name}")
        state[id(c)] = "visiting"
        for topic in sorted(c.inputs):
            upstream = writers.get(topic)
            if upstream is not None:
                visit(upstream)
        state[id(c)] = "done"
        ordered.append(c)

    for c in sorted(consumers, key=lambda c: c.name):
        visit(c)
    return ordered
