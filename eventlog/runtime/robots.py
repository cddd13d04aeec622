"""Simulated robots beside the consumers: which drivers a session needs, and the closed loop in one process.

In a replay with ``--simulate`` the recorded robot reports are left out and the simulated drivers answer the
planners' new commands instead: consumer outputs go to the drivers, the drivers' reports back to the consumers.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Sequence

from consumers import Consumer, ConsumerGraph
from producers.robots import DRIVERS, Driver
from schemas import Event

Output = tuple[str, Event]


def drivers_for(consumers: Sequence[Consumer | type[Consumer]], seed: int) -> list[Driver]:
    """The simulated robots that take the commands some of ``consumers`` (instances or classes) write, seeded
    from the session."""
    written = {t for c in consumers for t in c.outputs}
    return [cls(seed) for _, cls in sorted(DRIVERS.items()) if written.intersection(cls.inputs)]


def robot_topics(drivers: Sequence[Driver]) -> set[str]:
    """The topics the drivers report on: in a simulated replay these come from the drivers, not the recording."""
    return {t for d in drivers for t in d.outputs}


class ClosedLoop:
    """Consumers and drivers wired to each other: each one's outputs are the other's inputs."""

    def __init__(self, graph: ConsumerGraph, drivers: Sequence[Driver]):
        self.graph = graph
        self.drivers = ConsumerGraph(drivers)  # type: ignore[arg-type]  # a driver has a consumer's shape

    @property
    def inputs(self) -> set[str]:
        """The topics the loop takes from the recording."""
        return (self.graph.inputs | self.drivers.inputs) - set(self.drivers.output_schemas)

    @property
    def output_schemas(self) -> dict[str, type[Event]]:
        return {**self.graph.output_schemas, **self.drivers.output_schemas}

    def feed(self, topic: str, event: Event) -> list[Output]:
        return self._settle([(topic, event, "")])

    def finish(self) -> list[Output]:
        derived = [(t, e, "consumers") for t, e in self.graph.finish()]
        out = self._settle(derived)
        drivers = [(t, e, "drivers") for t, e in self.drivers.finish()]
        return [*((t, e) for t, e, _ in derived), *out, *self._settle(drivers), *((t, e) for t, e, _ in drivers)]

    def _settle(self, pending: list[tuple[str, Event, str]]) -> list[Output]:
        """Route events back and forth until neither side derives anything more."""
        out: list[Output] = []
        queue = list(pending)
        while queue:
            topic, event, source = queue.pop(0)
            if source != "consumers":
                for t, e in self.graph.feed(topic, event):
                    out.append((t, e))
                    queue.append((t, e, "consumers"))
            if source != "drivers":
                for t, e in self.drivers.feed(topic, event):
                    out.append((t, e))
                    queue.append((t, e, "drivers"))
        return out


class TimeOrder:
    """Holds derived events until no earlier one can come: released in stamp order (ties in arrival order)."""

    def __init__(self) -> None:
        self._heap: list[tuple[int, int, str, Event]] = []
        self._count = 0

    def push(self, outputs: Iterable[Output]) -> None:
        for topic, event in outputs:
            heapq.heappush(self._heap, (event.header.stamp_ns, self._count, topic, event))
            self._count += 1

    def release(self, until_ns: int | None = None) -> list[Output]:
        """The held events stamped up to ``until_ns`` (all of them when None), in stamp order."""
        out = []
        while self._heap and (until_ns is None or self._heap[0][0] <= until_ns):
            _, _, topic, event = heapq.heappop(self._heap)
            out.append((topic, event))
        return out
