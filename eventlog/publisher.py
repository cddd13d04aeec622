"""Publishing events from a lab's own process: one topic, one schema, on a zenoh peer like the CLI's."""

from __future__ import annotations

import time
from collections.abc import Sequence

import zenoh

from eventlog.bus.session import EventPublisher, announce_schema, open_peer_session, schema_key
from eventlog.errors import EventlogError
from eventlog.files import protobuf
from eventlog.files.codec import header_problem
from eventlog.files.writer import schema_record
from schemas import Event, Header

MAX_WAIT_S = 86_400.0
"""The longest ``wait_for_subscriber`` takes: a day."""


class Publisher:
    """Publishes events of one ``schema`` on ``topic``.

    Without ``listen``/``connect`` (or a ``session``) it connects to the default loopback endpoint the
    recorder listens on, as ``eventlog play`` and ``eventlog run`` do. ``header(stamp_ns)`` numbers the
    events it stamps, and they are to be published in that order: one publisher a thread (threads sharing one
    would publish numbers out of order, which the recorder counts as losses and restarts).
    """

    def __init__(self, topic: str, schema: type[Event], *, connect: Sequence[str] = (), listen: Sequence[str] = (),
                 session: zenoh.Session | None = None):
        if not isinstance(schema, type) or not issubclass(schema, Event):
            raise EventlogError(f"{schema!r} is not an event schema (a subclass of schemas.Event)")
        if not topic or "*" in topic or topic.startswith("/") or topic.endswith("/"):
            raise EventlogError(f"{topic!r}: not a topic (a zenoh key like lab/thermometer)")
        self.topic, self.schema = topic, schema
        self._own = session is None
        self._session = open_peer_session(listen, connect, listens=False) if session is None else session
        self._publisher = EventPublisher(self._session)
        # its schema, for a recorder without the plugin that defines it: announced before the first event (as a
        # player does) and served to a recorder that asks later
        self._schema_record = schema_record(schema)
        self._schema_server = self._session.declare_queryable(schema_key(schema.__schema__), self._serve_schema)
        self._announced = False
        self._seq = 0
        self._closed = False

    @property
    def session(self) -> zenoh.Session:
        """The zenoh session it publishes on."""
        return self._session

    def header(self, stamp_ns: int, frame_id: str = "") -> Header:
        """The next header: sequence numbers from 0, the given simulated (or sensor) stamp."""
        header = Header(seq=self._seq, stamp_ns=stamp_ns, frame_id=frame_id)
        self._seq += 1
        return header

    def wait_for_subscriber(self, timeout: float = 10.0) -> None:
        """Return once a subscriber (the recorder, a live consumer) receives this topic; raise after ``timeout`` s."""
        if not isinstance(timeout, (int, float)) or not 0 <= timeout <= MAX_WAIT_S:
            raise EventlogError(f"timeout must be a number of seconds from 0 to {MAX_WAIT_S:g}, not {timeout!r}")
        self._check_open()
        deadline = time.monotonic() + timeout
        while not self._publisher.matching(self.topic):
            if time.monotonic() > deadline:
                raise EventlogError(f"no subscriber to {self.topic} within {timeout:g} s (is the recorder running?)")
            time.sleep(0.01)

    def publish(self, event: Event) -> int:
        """Put one event; return the payload bytes sent. An event that does not fit its schema (a NaN, a field of
        the wrong type) or whose header is out of range is refused, as the recorder would refuse it; the sequence
        number ``header()`` gave a refused event is given to the next, so the refusal counts as no loss."""
        if type(event) is not self.schema:
            raise EventlogError(f"{self.topic} carries {self.schema.__schema__}, not {type(event).__name__}")
        self._check_open()
        header = event.header
        try:
            problem = header_problem(header)
            if problem:
                raise ValueError(problem)
            if self.schema.__schema__ in protobuf.SCHEMAS and header.seq > protobuf.MAX_SEQ:  # the attachment's
                raise ValueError(f"seq {header.seq}: a protobuf event's seq travels in the sample's attachment, "
                                 f"at most {protobuf.MAX_SEQ}")
            if not self._announced:
                announce_schema(self._session, self.schema.__schema__, *self._schema_record)
                self._announced = True
            return self._publisher.publish(self.topic, event)
        except ValueError as e:
            if header.seq == self._seq - 1:  # the number header() gave it is given again: nothing was lost
                self._seq -= 1
            raise EventlogError(f"{self.topic}: {e}") from None

    def _serve_schema(self, query: zenoh.Query) -> None:
        encoding, data = self._schema_record
        query.reply(schema_key(self.schema.__schema__), data, attachment=encoding.encode())

    def _check_open(self) -> None:
        if self._closed:
            raise EventlogError(f"{self.topic}: the publisher is closed")

    def close(self) -> None:
        """Undeclare the publisher and close the session it opened (not one it was given); again does nothing."""
        if self._closed:
            return
        self._closed = True
        self._schema_server.undeclare()
        self._publisher.close()
        if self._own:
            self._session.close()

    def __enter__(self) -> Publisher:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
