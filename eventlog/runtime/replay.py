"""Replay: a recording, read in (log_time, topic, seq) order, through a consumer graph into a results file.

Results files hold only derived channels and a ``provenance`` metadata record. Nothing in them
depends on the wall clock, the process or the order messages arrived in: replaying the same
recording gives the same bytes.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from threadpoolctl import threadpool_limits

from consumers import ConsumerGraph
from eventlog import __version__
from eventlog.errors import EventlogError
from eventlog.files.output import atomic_output
from eventlog.files.reader import LogReader
from eventlog.files.storage import is_url, name_of
from eventlog.files.writer import LogWriter
from eventlog.runtime.consumer_specs import ConsumerSpec, build_graph, consumer_errors
from eventlog.runtime.hashes import sha256_file
from eventlog.runtime.robots import ClosedLoop, TimeOrder, drivers_for
from schemas import Event

PROVENANCE = "provenance"


@dataclass(frozen=True)
class ReplayResult:
    input: str
    output: str
    events_in: int
    events_out: int
    span_ns: int
    """Log time covered by the input events."""


def provenance(input_path: Path, specs: Sequence[ConsumerSpec], simulated: Sequence[str] = ()) -> dict[str, str]:
    """What a results file was derived from: the input's hash, each consumer's version and parameters, and the
    simulated robots that answered the commands (``--simulate``)."""
    record = {"input_sha256": sha256_file(input_path), "input_name": input_path.name, "eventlog_version": __version__}
    if simulated:
        record["simulated_robots"] = ",".join(simulated)
    for spec in specs:
        record[f"consumer.{spec.cls.name}"] = json.dumps(spec.provenance(), sort_keys=True)
    return record


def check_recording(reader: LogReader) -> None:
    """Refuse a results file where a recording is expected."""
    if any(m.name == PROVENANCE for m in reader.contents.metadata):
        raise EventlogError(f"{reader.path}: is a results file (it has provenance), not a recording")


def replay_file(input_path: Path, output: Path, specs: Sequence[ConsumerSpec], *, force: bool = False,
                progress: Callable[[int], None] | None = None, simulate: bool = False) -> ReplayResult:
    """Replay one recording through fresh consumers built from ``specs`` into ``output``.

    With ``simulate`` the simulated robots run again on the consumers' commands (seeded from the recording's
    session) and their reports replace the recorded ones. Derived events are written in stamp order.
    BLAS runs on one thread: a multithreaded reduction may round differently with the core count,
    and results must be the same bytes on every machine and worker.
    """
    with threadpool_limits(limits=1), LogReader(input_path) as reader:
        check_recording(reader)
        graph = build_graph(specs)
        loop: ConsumerGraph | ClosedLoop = graph
        drivers = drivers_for(graph.consumers, session_seed(reader)) if simulate else []
        if drivers:
            loop = ClosedLoop(graph, drivers)
        schemas = _topic_schemas(reader)
        events_in = events_out = 0
        first = last = None
        order = TimeOrder()
        with (atomic_output(output, force=force, inputs=[input_path]) as tmp, LogWriter(tmp, overwrite=True) as writer,
              consumer_errors()):
            writer.metadata(PROVENANCE, provenance(input_path, specs, [d.name for d in drivers]))
            for topic, schema in sorted(loop.output_schemas.items()):
                writer.channel(topic, schema.__schema__)
            for topic, event in reader.events(sorted(loop.inputs & schemas.keys())):
                stamp = event.header.stamp_ns
                for out_topic, derived in order.release(stamp):
                    _write(writer, out_topic, derived, graph)
                    events_out += 1
                order.push(loop.feed(topic, event))
                events_in += 1
                first = stamp if first is None else first
                last = stamp
                if progress is not None and events_in % 256 == 0:
                    progress(256)
            order.push(loop.finish())
            for out_topic, derived in order.release():
                _write(writer, out_topic, derived, graph)
                events_out += 1
        if progress is not None:
            progress(events_in % 256)
    return ReplayResult(str(input_path), str(output), events_in, events_out,
                        0 if first is None or last is None else last - first)


def session_seed(reader: LogReader) -> int:
    """The seed in a recording's ``session`` metadata (0 when it has none)."""
    for record in reader.contents.metadata:
        if record.name == "session" and record.metadata.get("seed", "").isdigit():
            return int(record.metadata["seed"])
    return 0


def _topic_schemas(reader: LogReader) -> dict[str, str]:
    """Each topic's schema name; a topic carrying two schemas is refused."""
    contents = reader.contents
    found: dict[str, str] = {}
    for channel in contents.channels.values():
        schema = contents.schemas.get(channel.schema_id)
        name = schema.name if schema else ""
        if found.setdefault(channel.topic, name) != name:
            raise EventlogError(f"{reader.path}: topic {channel.topic} has two schemas, "
                                f"{found[channel.topic]} and {name}")
    return found


def check_inputs_agree(paths: Sequence[str | Path]) -> tuple[set[str], int]:
    """Refuse results files and inputs that carry the same topic with different schemas; return the
    topics the inputs hold and their message count (each input's summary is read once)."""
    seen: dict[str, tuple[str, str | Path]] = {}
    messages = 0
    for path in paths:
        with LogReader(path, quiet=True) as reader:  # replay_file reads it again, and warns
            check_recording(reader)
            messages += reader.contents.statistics.message_count
            for topic, schema in _topic_schemas(reader).items():
                other = seen.setdefault(topic, (schema, path))
                if other[0] != schema:
                    raise EventlogError(f"topic {topic} has schema {other[0]} in {other[1]} but {schema} in {path}")
    return set(seen), messages


def _write(writer: LogWriter, topic: str, event: Event, graph: ConsumerGraph) -> None:
    """Write a derived event; one that cannot be written (a NaN, a numpy value in a field) is its consumer's
    failure, not the recording's."""
    try:
        writer.write(topic, event)
    except EventlogError as e:
        failed = graph.output_failed(topic, f"cannot be written: {e}")
        if failed is None:  # a simulated robot's report
            raise
        raise failed from None


def output_paths(inputs: Sequence[str | Path], output: str | Path) -> list[str | Path]:
    """One input writes ``output``; several write ``<output>/<stem>.results.mcap`` each (``output`` a path or
    an fsspec URL of a folder)."""
    if not str(output).strip():
        raise EventlogError("the output is empty: give a results file, or a directory for several inputs")
    if is_url(output):
        if len(inputs) == 1 and not output.endswith("/"):
            return [output]
        folder: str | Path = output.rstrip("/")
    else:
        folder = Path(output)
        if len(inputs) == 1 and not folder.is_dir():
            return [folder]
        if not folder.is_dir():
            raise EventlogError(f"{output}: with several inputs, -o must be an existing directory")
    names = [Path(name_of(p)).stem for p in inputs]
    if len(set(names)) != len(names):
        raise EventlogError("several inputs share a file name; replay them into separate directories")
    return [f"{folder}/{name}.results.mcap" if is_url(output) else Path(folder) / f"{name}.results.mcap"
            for name in names]
