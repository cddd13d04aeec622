"""The one mapping between MCAP topics and zenoh key expressions, used by record and play.

An MCAP topic is any string; a zenoh key is not: no leading, trailing or double ``/`` (empty chunks), no
``*``, ``$``, ``?`` or ``#``, and a chunk starting with ``@`` is special. Those characters are
percent-escaped (``%2F``, ``%2A``, ``%24``, ``%3F``, ``%23``, ``%40``, and ``%`` itself as ``%25``), so
``/tf`` goes out on ``%2Ftf`` and comes back as ``/tf``; the empty topic is the key ``%``. Every topic
eventlog writes (``eventlog/leap/hand``) is its own key. ``key_to_topic(topic_to_key(t)) == t`` for
every topic.
"""

from __future__ import annotations

import re

import zenoh

from eventlog.errors import EventlogError

CONTROL_ROOT = "_eventlog"
"""Keys under ``_eventlog/`` are eventlog's control traffic (progress, pause, schemas): never recorded."""
_ALWAYS = {"%": "%25", "*": "%2A", "$": "%24", "?": "%3F", "#": "%23"}
_ESCAPE = re.compile(r"%([0-9A-Fa-f]{2})")
EMPTY_TOPIC_KEY = "%"


def topic_to_key(topic: str) -> str:
    """The zenoh key a topic is published on."""
    if not topic:
        return EMPTY_TOPIC_KEY
    out: list[str] = []
    for i, c in enumerate(topic):
        if c == "/":
            empty_chunk = i == 0 or i == len(topic) - 1 or topic[i + 1] == "/"
            out.append("%2F" if empty_chunk else "/")
        elif c == "@" and (i == 0 or topic[i - 1] == "/"):
            out.append("%40")
        else:
            out.append(_ALWAYS.get(c, c))
    return "".join(out)


def key_to_topic(key: str) -> str:
    """The MCAP topic a received key is recorded on."""
    if key == EMPTY_TOPIC_KEY:
        return ""
    return _ESCAPE.sub(lambda m: chr(int(m.group(1), 16)), key)


def is_control(key: str) -> bool:
    """Whether a received key is eventlog's own control traffic (not data to record)."""
    return key == CONTROL_ROOT or key.startswith(CONTROL_ROOT + "/")


def check_keyexpr(keyexpr: str) -> str:
    """A key expression given by a user, checked by zenoh; a one-line error when zenoh refuses it."""
    try:
        zenoh.KeyExpr(keyexpr)
    except zenoh.ZError as e:
        reason = str(e).split(" at ")[0].removeprefix("Invalid Key Expr ")
        raise EventlogError(f"invalid key expression {keyexpr!r}: {reason}") from None
    return keyexpr
