"""The consumer graph: wiring by declared topics, order, finish, and the errors it refuses with."""

from __future__ import annotations

from collections.abc import Iterable

import pytest

from consumers import Consumer, ConsumerGraph, GraphError, Output
from schemas import Event, Header, TrialStart


def marker(trial: int, stamp: int = 0) -> TrialStart:
    return TrialStart(header=Header(seq=trial, stamp_ns=stamp), trial=trial, scenario="teach")


class Relay(Consumer):
    """Passes trial markers from ``source`` to ``sink``, and on finish says how many it saw."""

    source = "a"
    sink = "b"

    def __init__(self) -> None:
        super().__init__()
        self.seen = 0

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        self.seen += 1
        assert isinstance(event, TrialStart)
        return [(self.sink, marker(event.trial * 10, event.header.stamp_ns))]

    def finish(self) -> Iterable[Output]:
        return [(self.sink, marker(-self.seen))]


def relay(name: str, source: str, sink: str) -> Relay:
    cls = type(name, (Relay,), {"name": f"test.graph.{name}", "inputs": (source,), "outputs": {sink: TrialStart},
                                "source": source, "sink": sink})
    return cls()


def test_outputs_flow_downstream_in_topological_order() -> None:
    second, first = relay("second", "b", "c"), relay("first", "a", "b")
    graph = ConsumerGraph([second, first])
    assert graph.consumers == [first, second]
    assert graph.inputs == {"a"}
    derived = graph.feed("a", marker(1))
    assert [(t, e.trial) for t, e in derived] == [("b", 10), ("c", 100)]


def test_finish_keeps_each_consumers_own_outputs_and_routes_them_on() -> None:
    first, second = relay("first_f", "a", "b"), relay("second_f", "b", "c")
    graph = ConsumerGraph([first, second])
    graph.feed("a", marker(1))
    finished = [(t, e.trial) for t, e in graph.finish()]
    # first's summary (-1 seen) goes to b and through second (x10); then second's own summary.
    assert finished == [("b", -1), ("c", -10), ("c", -2)]


def test_two_writers_of_one_topic_are_refused() -> None:
    with pytest.raises(GraphError, match="written by both"):
        ConsumerGraph([relay("w1", "a", "b"), relay("w2", "x", "b")])


def test_a_cycle_is_refused() -> None:
    with pytest.raises(GraphError, match="cycle"):
        ConsumerGraph([relay("c1", "a", "b"), relay("c2", "b", "a")])


def test_an_undeclared_output_is_refused() -> None:
    liar = relay("liar", "a", "b")
    liar.sink = "elsewhere"
    with pytest.raises(GraphError, match="undeclared topic elsewhere"):
        ConsumerGraph([liar]).feed("a", marker(1))
