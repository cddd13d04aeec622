"""What has no picture: unknown schemas as text logs of their JSON, foreign encodings, trials, invalid payloads."""

from __future__ import annotations

import rerun as rr
from mcap.records import Metadata

from eventlog.cli.console import human_bytes
from eventlog.files.reader import LogMessage
from eventlog.view.registry import shows
from eventlog.view.room import furnish
from eventlog.view.scene import LOG, REPORTS, Scene, entity_path
from schemas import InvalidMessage, TrialStart

MAX_TEXT = 4000
"""Longer JSON is cut to this many characters (the size is still given)."""
TRIAL_LOG = f"{LOG}/trial"


def topic_log(topic: str) -> str:
    """The text-log entity of a topic."""
    return entity_path(LOG, topic)


def as_json(scene: Scene, message: LogMessage) -> None:
    """A JSON message of a schema nothing draws, as its text."""
    text = message.data.decode("utf-8", errors="replace")
    if len(text) > MAX_TEXT:
        text = f"{text[:MAX_TEXT]}... ({human_bytes(len(message.data))})"
    scene.log(topic_log(message.topic), rr.TextLog(f"{message.schema or '(no schema)'}: {text}",
                                                   level=rr.TextLogLevel.INFO))


def foreign(scene: Scene, message: LogMessage) -> None:
    """A message in an encoding we do not decode: what it is and how big."""
    scene.log(topic_log(message.topic), rr.TextLog(
        f"{message.encoding} message, schema {message.schema or '(none)'}, {human_bytes(len(message.data))}",
        level=rr.TextLogLevel.INFO))


def unshowable(scene: Scene, message: LogMessage, reason: str) -> None:
    """A message that could not be decoded or drawn, and why."""
    scene.log(topic_log(message.topic), rr.TextLog(
        f"{message.schema or '(no schema)'} message {message.sequence} not shown: {reason}",
        level=rr.TextLogLevel.WARN))


def note(scene: Scene, text: str, *, warn: bool = False) -> None:
    """A line about the conversion itself (a cut file, ...)."""
    scene.log(f"{LOG}/eventlog_view", rr.TextLog(text, level=rr.TextLogLevel.WARN if warn else rr.TextLogLevel.INFO))


@shows(TrialStart.__schema__)
def trial_start(scene: Scene, message: LogMessage, event: TrialStart) -> None:
    """A trial opens: its scenario and set-up; the room gets the scenario's table."""
    furnish(scene, event.scenario)
    setup = (f"{event.buttons} button(s)" if event.scenario == "teach"
             else f"object {event.object_id}, {event.drag_mode or '?'} drag")
    scene.log(TRIAL_LOG, rr.TextLog(f"trial {event.trial} ({event.scenario}): {setup}", level=rr.TextLogLevel.INFO))


@shows(InvalidMessage.__schema__)
def invalid(scene: Scene, message: LogMessage, event: InvalidMessage) -> None:
    """A payload the recorder could not decode: where it came from and why."""
    scene.log(topic_log(message.topic), rr.TextLog(
        f"invalid {event.schema or '(no schema)'} on {event.topic}: {event.error} ({human_bytes(len(event.payload))})",
        level=rr.TextLogLevel.WARN))


def file_metadata(scene: Scene, name: str, records: list[Metadata]) -> None:
    """A file's metadata records (session, provenance, ...) as a document."""
    if not records:
        return
    lines = [f"# {name}"]
    for record in records:
        lines += ["", f"## {record.name}", "", *(f"- **{k}**: {v}" for k, v in record.metadata.items())]
    scene.log(entity_path(REPORTS, "files", name), rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
              static=True)
