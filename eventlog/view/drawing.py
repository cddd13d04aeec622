"""Messages -> the rerun scene: the one drawing path of the file view and the live view.

Each message is decoded (unless it comes decoded) and shown by the handler of its schema
(``registry.HANDLERS``); what no handler draws becomes a text log. The layout follows the entities
that hold data, re-sent whenever a new group of them appears.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from fnmatch import fnmatchcase

import rerun as rr

from eventlog.files.codec import decodable, decode
from eventlog.files.reader import LogMessage
from eventlog.view import frames, kinect, laser, leap, robot, robot_tasks, teach, text, truth  # noqa: F401  (they register handlers)
from eventlog.view.blueprint import blueprint, layout_key
from eventlog.view.plugin_views import plugin_handler
from eventlog.view.registry import HANDLERS
from eventlog.view.scene import Scene
from schemas import Event, TrialStart

APPLICATION_ID = "eventlog"


@dataclass
class DrawStats:
    """What was drawn."""

    messages: int = 0
    drawn: Counter[str] = field(default_factory=Counter)
    """Messages shown by a handler, by schema."""
    as_text: Counter[str] = field(default_factory=Counter)
    """Messages shown only as a text log (unknown schemas, foreign encodings, undrawable), by schema."""


def selected(topic: str, patterns: Sequence[str] | None) -> bool:
    """Whether a topic is among ``patterns`` (exact names or shell-style patterns; None or empty: all)."""
    return not patterns or any(fnmatchcase(topic, p) for p in patterns)


def recording(recording_id: str | None, name: str) -> rr.RecordingStream:
    """A recording stream on the simulated-time timelines only (no wall-clock log time, no ticks)."""
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    rec.send_recording_name(name)
    return rec


class Drawer:
    """A scene fed message by message; ``flush`` sends what is batched and the layout when it changed."""

    def __init__(self, rec: rr.RecordingStream):
        self.rec = rec
        self.scene = Scene(rec)
        self.stats = DrawStats()
        self._layout: tuple[object, ...] = ()

    def show(self, message: LogMessage) -> None:
        """Decode one message (unless ``message.event`` holds it) and show it with its schema's handler, or as
        text."""
        scene, stats = self.scene, self.stats
        stats.messages += 1
        if not decodable(message.schema, message.encoding):
            scene.at(message.log_time, scene.current_trial)
            text.foreign(scene, message)
            stats.as_text[message.schema] += 1
            return
        try:
            event = message.event if message.event is not None else decode(message.schema, message.data,
                                                                            message.encoding, message.sequence)
        except ValueError as e:
            scene.at(message.log_time, scene.current_trial)
            text.unshowable(scene, message, f"does not match its schema: {e}")
            stats.as_text[message.schema] += 1
            return
        scene.at(message.log_time, _trial(scene, event))
        handler = (HANDLERS.get(message.schema) or plugin_handler(message.schema)) if isinstance(event, Event) \
            else None
        if handler is None:
            text.as_json(scene, message)
            stats.as_text[message.schema] += 1
            return
        try:
            handler(scene, message, event)
        except ValueError as e:
            text.unshowable(scene, message, str(e))
            stats.as_text[message.schema] += 1
            return
        stats.drawn[message.schema] += 1

    def flush(self) -> None:
        """Send the batched rows (and partial trajectories), then the layout if new views have data."""
        self.scene.flush()
        self._send_layout()

    def finish(self) -> dict[str, int]:
        """Draw what was held back, send everything and the final layout; the rows sent per entity."""
        rows = self.scene.finish()
        self._send_layout()
        return rows

    def _send_layout(self) -> None:
        entities, focus = self.scene.entities(), list(self.scene.focus.values())
        key = layout_key(entities, focus)
        if key != self._layout:
            self._layout = key
            self.rec.send_blueprint(blueprint(entities, focus), make_active=True, make_default=True)


def _trial(scene: Scene, event: object) -> int | None:
    """The trial an event belongs to: its own ``trial`` field, else the one the last TrialStart opened."""
    if isinstance(event, TrialStart):
        scene.current_trial = event.trial
    trial = getattr(event, "trial", None) if isinstance(event, Event) else None
    return trial if isinstance(trial, int) and trial >= 0 else scene.current_trial
