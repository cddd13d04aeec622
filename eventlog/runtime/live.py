"""Consumers run live: subscribe to their inputs on zenoh, publish their outputs back on the bus."""

from __future__ import annotations

import queue
import threading
from collections.abc import Sequence

import zenoh

from eventlog.bus.session import EventPublisher, schema_of, seq_of_sample
from eventlog.files.codec import PROTOBUF, decode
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
    inbox: queue.Queue[tuple[str, str, str, int | None, bytes]] = queue.Queue()
    publisher = EventPublisher(session)

    def receive(sample: zenoh.Sample) -> None:
        encoding, schema = schema_of(sample.encoding)
        try:
            seq = seq_of_sample(sample) if encoding == PROTOBUF else 0
        except ValueError:
            seq = None
        inbox.put((str(sample.key_expr), encoding, schema, seq, sample.payload.to_bytes()))

    subscribers = [session.declare_subscriber(topic, receive) for topic in sorted(graph.inputs)]
    counts = {"in": 0, "out": 0, "undecodable": 0}
    try:
        while not stop.is_set():
            try:
                topic, encoding, schema, seq, payload = inbox.get(timeout=0.1)
            except queue.Empty:
                continue
            try:  # a protobuf sample without its seq attachment (None) is undecodable too
                event = None if seq is None else decode(schema, payload, encoding, seq)
            except ValueError:  # msgspec.DecodeError is one
                event = None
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
