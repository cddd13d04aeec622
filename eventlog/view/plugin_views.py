"""Plugin view hooks: a plugin's schema drawn by its own hook.

A hook returns ``(entity path, rerun archetype)`` pairs; paths under ``plots/`` are plotted against
simulated time, under ``world/`` drawn in the 3D scene, under ``log/`` shown as text (the default layout).
"""

from __future__ import annotations

from functools import cache

from eventlog import plugins
from eventlog.files.reader import LogMessage
from eventlog.view.registry import Handler
from eventlog.view.scene import Scene, entity_path


@cache
def plugin_handler(schema: str) -> Handler | None:
    """The handler that shows ``schema`` through a plugin's view hook, or None when no plugin gives one."""
    plugins.load_views()
    hook = plugins.VIEWS.get(schema)
    if hook is None:
        return None
    plugin = plugins.SCHEMA_ORIGIN.get(schema)

    def show(scene: Scene, message: LogMessage, event: object) -> None:
        try:
            drawn = list(hook(message.topic, event))
        except Exception as e:  # a third-party hook's failure shows the message as text instead
            raise ValueError(f"view hook of plugin {plugin or '?'} failed: {type(e).__name__}: {e}") from None
        for item in drawn:  # checked whole before any is logged: rerun only warns of what it cannot log
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str)
                    and hasattr(item[1], "as_component_batches")):
                raise ValueError(f"view hook of plugin {plugin or '?'} returned {_short(item)}, not an (entity path, "
                                 "rerun archetype) pair such as ('plots/x', rr.Scalars(v))")
        for path, archetype in drawn:
            scene.log(entity_path(path), archetype)

    return show


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
