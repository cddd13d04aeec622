"""What the verbs share: the app, the zenoh and consumer options, and stopping on signals."""

from __future__ import annotations

import signal
import threading
from typing import Annotated

import typer
import zenoh

from eventlog.bus.session import open_peer_session
from eventlog.errors import EventlogError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Record, replay, diff and view robot grasping experiments.")

Listen = Annotated[list[str] | None, typer.Option("--listen", help="zenoh endpoint to listen on (repeatable).")]
Connect = Annotated[list[str] | None, typer.Option("--connect", help="zenoh endpoint to connect to (repeatable).")]
ConsumersOpt = Annotated[str | None, typer.Option("--consumers", help="Comma-separated consumer names "
                                                    "(default: all that the input feeds).")]
SetOpt = Annotated[list[str] | None, typer.Option("--set", help="consumer.param=value (repeatable).")]


def open_peer(listen: list[str] | None, connect: list[str] | None, *, listens: bool) -> zenoh.Session:
    """The verb's zenoh peer: where told, else listening (``record``) or connecting (``play``, ``run``)
    on the default loopback endpoint."""
    return open_peer_session(listen or [], connect or [], listens=listens)


def at_least(name: str, value: float, minimum: float) -> None:
    """Refuse an option below its minimum with a one-line error."""
    if value < minimum:
        raise EventlogError(f"{name} must be >= {minimum:g}, not {value:g}")


def stop_on_signals() -> threading.Event:
    """An event set by Ctrl-C or SIGTERM, so long-running verbs finish their files cleanly."""
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    return stop
