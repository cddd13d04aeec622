"""Consumers run live: subscribe to their inputs on zenoh, publish their outputs back on the bus."""

from __future__ import annotations

import queue
import threading
from collections.abc import Sequence

import msgspec
import zenoh

from eventlog.bus.session import EventPublisher, schema_of
from eventlog.files.codec import decode
from eventlog.runtime.consumer_specs import ConsumerSpec, build_graph, consumer_errors
from schemas import Event


def run_live(session: zenoh.Session, specs: Sequence[ConsumerSpec], stop: threading.Event) -> dict[str, int]:
    """Feed the graph every event on its input topics until ``stop``; return counts in and out.

    Events are fed one at a time from a single thread, in the order they arrive.
    """
    with consumer_errors():
        return _run(session, specs, stop)


def _run(session: zenoh.Session, specs: Sequence[ConsumerSpec], stop: threading.Event) -> dict[str, int]:
    graph = build_graph(specs)
    inbox: queue.Queue[tuple[str, str, bytes]] = queue.Queue()
    publisher = EventPublisher(session)
    subscribers = [session.declare_subscriber(
        topic, lambda s: inbox.put((str(s.key_expr), schema_of(s.encoding)[1], s.payload.to_bytes())))
        for topic in sorted(graph.inputs)]
    counts = {"in": 0, "out": 0, "undecodable": 0}
    try:
        while not stop.is_set():
            try:
                topic, schema, payload = inbox.get(timeout=0.1)
            except queue.Empty:
                continue
            try:
                event = decode(schema, payload)
            except msgspec.DecodeError:
                counts["undecodable"] += 1
                continue
            if not isinstance(event, Event):
                counts["undecodable"] += 1
                continue
            counts["in"] += 1
            for out_topic, derived in graph.feed(topic, event):
                publisher.publish(out_topic, derived)
                counts["out"] += 1
        for out_topic, derived in graph.finish():
            publisher.publish(out_topic, derived)
            counts["out"] += 1
    finally:
        for subscriber in subscribers:
            subscriber.undeclare()
        publisher.close()
    return counts
