"""Consumers (or simulated robots) run live: subscribe to their inputs on zenoh, publish their outputs back."""

from __future__ import annotations

import queue
import threading
from collections.abc import Sequence

import zenoh

from consumers import ConsumerFailed, ConsumerGraph
from eventlog import plugins
from eventlog.bus.samples import Received, decoded, received
from eventlog.bus.session import KEY_ROOT, EventPublisher
from eventlog.errors import EventlogError
from eventlog.runtime.consumer_specs import ConsumerSpec, build_graph, consumer_errors
from schemas import Event

READY_PREFIX = "_eventlog/ready"
"""A live graph (or a recorder) declares a liveliness token ``_eventlog/ready/<name>`` once its subscribers are in
place (``announce_ready``)."""


def announce_ready(session: zenoh.Session, name: str) -> zenoh.LivelinessToken:
    """Declare ``name``'s ready token on ``session``, whose subscribers are all declared (keep it while they are).

    Declarations travel in order, so a peer that sees the token knows those subscribers too. The live graphs
    subscribe to eventlog/** as well, so a subscriber matching the producers is no proof the recorder's is in place.
    """
    return session.liveliness().declare_token(f"{READY_PREFIX}/{name}")


def run_live(session: zenoh.Session, specs: Sequence[ConsumerSpec], stop: threading.Event) -> dict[str, int]:
    """Feed the graph every event on its input topics until ``stop``; return counts in and out."""
    return serve(session, build_graph(specs), stop)


def serve(session: zenoh.Session, graph: ConsumerGraph, stop: threading.Event, name: str = "",
          published: frozenset[str] | None = None) -> dict[str, int]:
    """Feed ``graph`` every event on its input topics until ``stop``, then what is still queued, then its end;
    return counts in and out. Events are fed one at a time from this thread, in the order they arrive. With a
    ``name``, a liveliness token under READY_PREFIX says when the subscribers are in place; with ``published``,
    only outputs on those topics go on the bus (the rest stay inside the graph)."""
    with consumer_errors():
        try:
            return _serve(session, graph, stop, name, published)
        except ConsumerFailed as e:  # live, the graph cannot go on without it: one line, naming its plugin
            raise EventlogError(f"{e}{plugins.origin_note(e.consumer)}") from None


def _serve(session: zenoh.Session, graph: ConsumerGraph, stop: threading.Event, name: str,
           published: frozenset[str] | None) -> dict[str, int]:
    inbox: queue.Queue[Received] = queue.Queue()
    publisher = EventPublisher(session)
    inputs = graph.inputs

    def take(sample: zenoh.Sample) -> None:
        if str(sample.key_expr) in inputs:
            inbox.put(received(sample))

    # One subscriber for all inputs: zenoh keeps one publisher's order within a subscriber, not across several.
    subscriber = session.declare_subscriber(KEY_ROOT, take)
    token = announce_ready(session, name) if name else None
    counts = {"in": 0, "out": 0, "undecodable": 0}
    try:
        while True:
            try:
                sample = inbox.get(timeout=0.05)
            except queue.Empty:
                if stop.is_set():
                    break
                continue
            event = decoded(sample)
            if event is None:
                counts["undecodable"] += 1
                continue
            counts["in"] += 1
            for out_topic, derived in graph.feed(sample[0], event):
                counts["out"] += _put(publisher, out_topic, derived, published, graph)
        for out_topic, derived in graph.finish():
            counts["out"] += _put(publisher, out_topic, derived, published, graph)
    finally:
        if token is not None:
            token.undeclare()
        subscriber.undeclare()
        publisher.close()
    return counts


def _put(publisher: EventPublisher, topic: str, event: Event, published: frozenset[str] | None,
         graph: ConsumerGraph) -> int:
    """Publish one output unless ``published`` leaves its topic out; 1 when it went out."""
    if published is not None and topic not in published:
        return 0
    try:
        publisher.publish(topic, event)
    except ValueError as e:  # a NaN or a numpy value in a field: the consumer's fault, not the bus's (named by serve)
        raise graph.output_failed(topic, f"cannot be published: {topic}: {e}") or EventlogError(f"{topic}: {e}") \
            from None
    return 1
