"""What the verbs share: the app, the zenoh and consumer options, and stopping on signals."""

from __future__ import annotations

import math
import signal
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from typer.core import TyperGroup

from eventlog.bus.endpoints import check_listen_address
from eventlog.bus.security import Security, exposure_warning
from eventlog.cli.console import err
from eventlog.errors import EventlogError
from eventlog.files.chunks import DEFAULT_CHUNK_LIMIT_MB, set_chunk_limit

if TYPE_CHECKING:
    from eventlog.bus.session import ZenohArgs

class CommandGroup(TyperGroup):
    """A group of verbs: bare ``eventlog`` prints its help (exit 0), a bare sub-group (``eventlog train``) one line
    naming its commands (exit 2)."""

    def parse_args(self, ctx: typer.Context, args: list[str]) -> list[str]:  # type: ignore[override]  # typer's
        # own base takes the Context of its private vendored click, which typer.Context extends
        if not args and not ctx.resilient_parsing:
            if ctx.parent is None:
                typer.echo(ctx.get_help())
                ctx.exit(0)
            raise EventlogError(f"{ctx.info_name}: missing command (one of: {', '.join(self.list_commands(ctx))}); "
                                f"see {ctx.command_path} --help")
        return super().parse_args(ctx, args)


app = typer.Typer(cls=CommandGroup, add_completion=False, pretty_exceptions_enable=False,
                  help="Record, replay, diff and view robot grasping experiments.")

Listen = Annotated[list[str] | None, typer.Option("-l", "--listen", help="zenoh endpoint to listen on (repeatable).")]
Connect = Annotated[list[str] | None, typer.Option("-e", "--connect",
                                                  help="zenoh endpoint to connect to (repeatable).")]
Mode = Annotated[str | None, typer.Option("-m", "--mode", help="zenoh mode: peer (default), client or router.")]
ConfigFile = Annotated[Path | None, typer.Option("-c", "--config", help="zenoh configuration file (JSON5); "
                                                   "--mode, --listen and --connect override it.")]
Multicast = Annotated[bool, typer.Option("--multicast-scouting/--no-multicast-scouting",
                                         help="zenoh multicast scouting (off by default).")]
ConsumersOpt = Annotated[str | None, typer.Option("--consumers", help="Comma-separated consumer names "
                                                    "(default: all that the input feeds).")]
SetOpt = Annotated[list[str] | None, typer.Option("--set", help="consumer.param=value (repeatable).")]


CONNECT_TIMEOUT_S = 3.0
"""How long a watching verb (``view --live``, ``bridge``) waits for its ``--connect`` endpoint to answer."""


_security = Security()
"""The links' security, from the options before the verb (``eventlog --tls-ca ... record``)."""
MAX_CHUNK_LIMIT_MB = 1 << 16


@app.callback()
def security_options(
    tls_ca: Annotated[Path | None, typer.Option("--tls-ca", help="CA certificate (PEM) peers must chain to.")] = None,
    tls_cert: Annotated[Path | None, typer.Option("--tls-cert", help="This process's certificate (PEM) for "
                                                  "tls/ endpoints.")] = None,
    tls_key: Annotated[Path | None, typer.Option("--tls-key", help="The private key (PEM) of --tls-cert.")] = None,
    mtls: Annotated[bool, typer.Option("--mtls", help="Mutual TLS: both sides present certificates.")] = False,
    user: Annotated[str | None, typer.Option("--user", help="zenoh user name to authenticate with.")] = None,
    password: Annotated[str | None, typer.Option("--password", envvar="EVENTLOG_PASSWORD",
                                                 help="Its password (or EVENTLOG_PASSWORD).")] = None,
    credentials: Annotated[Path | None, typer.Option("--credentials", help="user:password lines a listening "
                                                     "process accepts.")] = None,
    max_chunk_mb: Annotated[float, typer.Option("--max-chunk-mb", help="Refuse to read an MCAP chunk declaring "
                                                "more than this many MB uncompressed (a resource limit).")]
    = DEFAULT_CHUNK_LIMIT_MB,
) -> None:
    """Record, replay, diff and view robot grasping experiments."""
    if not (math.isfinite(max_chunk_mb) and 0 < max_chunk_mb <= MAX_CHUNK_LIMIT_MB):
        raise EventlogError(f"--max-chunk-mb (a memory limit) must be above 0 and at most {MAX_CHUNK_LIMIT_MB}, "
                            f"not {max_chunk_mb:g}")
    set_chunk_limit(max_chunk_mb)
    global _security
    _security = Security(tls_ca, tls_cert, tls_key, mtls, user, password, credentials)
    _security.check()


def session_args(listen: list[str] | None, connect: list[str] | None, mode: str | None = None,
               config: Path | None = None, multicast_scouting: bool = False) -> ZenohArgs:
    """A verb's zenoh options with the links' security; warns when it would listen beyond loopback unsecured."""
    from eventlog.bus.session import ZenohArgs, zenoh_config

    args = ZenohArgs(listen or [], connect or [], mode, config, multicast_scouting, _security)
    zenoh_config(args.listen, args.connect, **args.options())  # a bad endpoint or file: its error, not a warning
    for endpoint in args.listen:
        check_listen_address(endpoint)
    warning = exposure_warning(args.listen, _security)
    if warning:
        err.print(f"eventlog: warning: {warning}")
    return args


def at_least(name: str, value: float, minimum: float) -> None:
    """Refuse an option below its minimum with a one-line error."""
    if value < minimum:
        raise EventlogError(f"{name} must be >= {minimum:g}, not {value:g}")


def stop_on_signals() -> threading.Event:
    """An event set by Ctrl-C, SIGTERM or SIGHUP (the terminal or SSH session closed), so long-running verbs
    finish their files cleanly."""
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, lambda *_: stop.set())
    return stop


def stop_after(duration: float | None) -> threading.Event:
    """``stop_on_signals``, also set after ``duration`` seconds when one is given (> 0, at most MAX_DURATION_S)."""
    stop = stop_on_signals()
    if duration is not None:
        within("--duration", duration, 0.0, MAX_DURATION_S, low_open=True, unit=" s")
        timer = threading.Timer(duration, stop.set)
        timer.daemon = True
        timer.start()
    return stop


MAX_DURATION_S = 1e9
"""The longest --duration (some 31 years): a timer beyond this overflows the clock."""


def within(name: str, value: float, low: float, high: float, *, low_open: bool = False, unit: str = "",
           limit: str = "") -> float:
    """The one range check of numeric options: refuse NaN, infinities and values outside [low, high] (``low``
    excluded with ``low_open``) with a one-line error; ``limit`` says why ``high`` is where it is. The value."""
    finite(name, value)
    if value < low or (low_open and value == low):
        raise EventlogError(f"{name} must be {'>' if low_open else '>='} {low:g}{unit}, not {value:g}{unit}")
    if value > high:
        why = f" ({limit})" if limit else ""
        raise EventlogError(f"{name} must be at most {high:g}{unit}{why}, not {value:g}{unit}")
    return value


def consumer_names(text: str | None) -> list[str] | None:
    """The names of ``--consumers a,b``; None (all) when the option is not given, an error when it names none."""
    if text is None:
        return None
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise EventlogError(f"--consumers {text!r} has an empty consumer name (leave the option out for all)")
    twice = next((n for i, n in enumerate(names) if n in names[:i]), None)
    if twice is not None:
        raise EventlogError(f"--consumers {text!r} names {twice} twice")
    return names


def finite(name: str, value: float) -> float:
    """Refuse NaN and infinite values with a one-line error; return the value."""
    if not math.isfinite(value):
        raise EventlogError(f"{name} must be a finite number, not {value}")
    return value


def port_number(name: str, port: int) -> None:
    """Refuse a port outside 1..65535 with a one-line error."""
    if not 0 < port < 65536:
        raise EventlogError(f"{name} must be a port number in 1..65535, not {port}")
