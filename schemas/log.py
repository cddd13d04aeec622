"""Events the event log writes about itself."""

from __future__ import annotations

from ._base import Event


class InvalidMessage(Event, kw_only=True):
    """A payload received on the bus that could not be decoded as its claimed schema.

    Kept whole on ``eventlog/_invalid`` so nothing received is lost.
    """

    topic: str
    schema: str
    error: str
    payload: bytes
