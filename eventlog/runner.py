"""Running consumers from Python: over a recording into a results file, or live on the bus."""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from eventlog.errors import EventlogError
from eventlog.runtime.consumer_specs import ConsumerSpec, parse_settings, specs_for
from eventlog.runtime.replay import ReplayResult, check_inputs_agree, replay_file

Settings = Mapping[str, Mapping[str, object]] | Iterable[str] | str | None
"""``{"consumer": {"param": value}}`` or ``["consumer.param=value", ...]`` as ``--set`` takes them (or one such
string)."""


def _specs(consumers: Sequence[str] | str | None, settings: Settings, topics: Iterable[str] = ()) -> list[ConsumerSpec]:
    names = consumers.split(",") if isinstance(consumers, str) else consumers
    if settings is None:
        parsed: dict[str, dict[str, object]] = {}
    elif isinstance(settings, Mapping):
        parsed = {name: dict(values) for name, values in settings.items()}
    else:
        parsed = parse_settings([settings] if isinstance(settings, str) else settings)
    return specs_for(list(names) if names else None, parsed, topics)


def replay(recording: str | Path, output: str | Path, *, consumers: Sequence[str] | str | None = None,
           settings: Settings = None, force: bool = False) -> ReplayResult:
    """Replay a recording through the consumers (default: every one its topics feed) into a results file.

    Either may be an fsspec URL: the recording is fetched whole (replay reads and hashes all of it), the
    results are uploaded once written.
    """
    from eventlog.files.output import refuse_inputs
    from eventlog.files.reader import LogReader
    from eventlog.files.storage import local_input, local_output

    refuse_inputs(output, [recording])
    with local_input(recording) as path, local_output(output, force=force) as target:
        check_inputs_agree([path])
        with LogReader(path) as reader:
            topics = {c.topic for c in reader.contents.channels.values()}
        result = replay_file(path, target, _specs(consumers, settings, topics), force=force)
    return dataclasses.replace(result, input=str(recording), output=str(output))


def run(consumers: Sequence[str] | str | None = None, *, settings: Settings = None, connect: Sequence[str] = (),
        listen: Sequence[str] = (), duration: float | None = None,
        stop: threading.Event | None = None) -> dict[str, int]:
    """Run consumers live (default: all) on zenoh until ``stop`` is set or ``duration`` seconds pass.

    Returns the counts of events in, published and undecodable.
    """
    from eventlog.bus.session import open_peer_session
    from eventlog.cli.options import MAX_DURATION_S
    from eventlog.runtime.consumer_specs import all_consumers
    from eventlog.runtime.live import run_live

    if duration is not None and not 0 <= duration <= MAX_DURATION_S:
        raise EventlogError(f"duration must be a number of seconds from 0 to {MAX_DURATION_S:g}, not {duration}")
    specs = _specs(consumers or sorted(all_consumers()), settings)
    stop = stop or threading.Event()
    timer = threading.Timer(duration, stop.set) if duration is not None else None
    session = open_peer_session(listen, connect, listens=False)
    try:
        if timer is not None:
            timer.daemon = True
            timer.start()
        return run_live(session, specs, stop)
    finally:
        if timer is not None:
            timer.cancel()
        session.close()
