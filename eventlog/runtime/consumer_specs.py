"""Choosing consumers and their parameters from names and ``--set consumer.param=value`` strings."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import msgspec

from eventlog.quiet_import import import_silently

import_silently("pybullet")  # the robot consumers load it; its build banner would garble output

from consumers import CONSUMERS, Consumer, ConsumerGraph, GraphError  # noqa: E402
from consumers import ConsumerFailed as ConsumerFailed  # noqa: E402  (for the batch runner, after the quiet import)
from eventlog import plugins  # noqa: E402
from eventlog.errors import EventlogError  # noqa: E402
from eventlog.runtime.hashes import code_sha256, sha256_file  # noqa: E402
from schemas import topics  # noqa: E402

PROJECT_ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class ConsumerSpec:
    """One consumer to build: its class, parameters, and the files its parameters name."""

    cls: type[Consumer]
    params: msgspec.Struct
    files: dict[str, bytes]

    @property
    def params_hash(self) -> str:
        return hashlib.sha256(msgspec.json.encode(self.params)).hexdigest()

    def file_hashes(self) -> dict[str, str]:
        return {name: hashlib.sha256(data).hexdigest() for name, data in sorted(self.files.items())}

    def provenance(self) -> dict[str, object]:
        """The consumer's version, the hashes of its parameters, of the files it reads and of its code (its module
        and the project modules it imports, ``hashes.code_sha256``), and the plugin package it comes from, if any."""
        record: dict[str, object] = {"version": self.cls.version, "params_sha256": self.params_hash,
                                     "files_sha256": self.file_hashes(),
                                     "code_sha256": code_sha256(self.cls.__module__),
                                     "model_files_sha256": {Path(f).name: sha256_file(f) for f in self.cls.model_files}}
        plugin = plugins.CONSUMER_ORIGIN.get(self.cls.name)
        if plugin is not None:
            record["plugin"] = {"package": plugin.package, "version": plugin.version}
        return record

    def build(self) -> Consumer:
        return self.cls(self.params, self.files)


def parse_settings(settings: Iterable[str]) -> dict[str, dict[str, object]]:
    """``["teach.lapel.max_frames=4", ...]`` -> ``{"teach.lapel": {"max_frames": 4}}``.

    The parameter is the part after the last dot (consumer names may hold dots); values are
    JSON where they parse as JSON, else strings.
    """
    parsed: dict[str, dict[str, object]] = {}
    for setting in settings:
        key, eq, text = setting.partition("=")
        name, dot, param = key.strip().rpartition(".")
        if not eq or not dot or not name or not param:
            raise EventlogError(f"--set {setting!r}: expected consumer.param=value")
        try:
            value: object = msgspec.json.decode(text.encode())
        except msgspec.DecodeError:
            value = text
        parsed.setdefault(name, {})[param] = value
    return parsed


def all_consumers() -> dict[str, type[Consumer]]:
    """Every consumer, built-in or from a plugin, by name."""
    plugins.load_consumers()
    return CONSUMERS


def specs_for(names: Sequence[str] | None, settings: dict[str, dict[str, object]],
              available_topics: Iterable[str] = ()) -> list[ConsumerSpec]:
    """The consumers named (all that can run on ``available_topics`` when None), with parameters set."""
    all_consumers()
    for name in settings:
        if name not in CONSUMERS:
            raise EventlogError(f"--set {name}.…: no consumer named {name} ({known()})")
    chosen = list(names) if names else default_consumers(set(available_topics))
    for name in chosen:
        if name not in CONSUMERS:
            raise EventlogError(f"no consumer named {name} ({known()})")
    for name in settings:
        if name not in chosen:
            raise EventlogError(f"--set {name}.…: consumer {name} is not among those run ({', '.join(chosen)})")
    available = set(available_topics)
    if names and available:
        _check_fed(chosen, available)
    return [_spec(CONSUMERS[name], settings.get(name, {})) for name in chosen]


def _check_fed(chosen: Sequence[str], available: set[str]) -> None:
    """Refuse a chain cut short: a chosen consumer reads a topic that another consumer writes, and neither the
    recording has it nor a chosen consumer writes it (it would silently derive nothing from it)."""
    have = available | {t for name in chosen for t in CONSUMERS[name].outputs}
    written = {t: n for n, cls in CONSUMERS.items() for t in cls.outputs}
    for name in chosen:
        missing = sorted(t for t in set(CONSUMERS[name].inputs) - have if t in written)
        if missing:
            upstream = sorted({written[t] for t in missing})
            raise EventlogError(f"consumer {name} reads {', '.join(missing)}, which the recording does not have and "
                                f"{', '.join(upstream)} {'writes' if len(upstream) == 1 else 'write'}: add "
                                f"{'it' if len(upstream) == 1 else 'them'} to --consumers")


def known() -> str:
    return "known: " + ", ".join(sorted(CONSUMERS)) if CONSUMERS else "none are registered"


def default_consumers(available: set[str]) -> list[str]:
    """Every consumer fed, directly or through others, by at least one of the ``available`` topics.

    Trial markers, which every scenario carries, do not on their own pull a consumer in.
    """
    all_consumers()
    chosen: list[str] = []
    reachable = set(available) - {topics.TRIAL}
    grew = True
    while grew:
        grew = False
        for name, cls in sorted(CONSUMERS.items()):
            if name not in chosen and reachable.intersection(cls.inputs):
                chosen.append(name)
                reachable.update(cls.outputs)
                grew = True
    return sorted(chosen)


def _spec(cls: type[Consumer], overrides: dict[str, object]) -> ConsumerSpec:
    fields = {f.name: f for f in msgspec.structs.fields(cls.Params)}
    for param in overrides:
        if param not in fields:
            raise EventlogError(f"consumer {cls.name} has no parameter {param} "
                                f"(parameters: {', '.join(fields) or 'none'})")
    values = msgspec.to_builtins(cls.Params())
    values.update(overrides)
    try:
        params = msgspec.convert(values, cls.Params)
        msgspec.json.decode(msgspec.json.encode(params), type=cls.Params)  # a NaN or an infinity would hash as null
    except msgspec.ValidationError as e:
        raise EventlogError(f"consumer {cls.name}: bad parameter: {e}") from None
    files = {name: _read_param_file(cls.name, name, getattr(params, name)) for name in cls.file_params}
    for name, data in files.items():
        try:
            cls.check_file(name, data)
        except ValueError as e:
            raise EventlogError(f"consumer {cls.name}: {name} file {getattr(params, name)}: {e}") from None
    return ConsumerSpec(cls, params, files)


def _read_param_file(consumer: str, param: str, value: object) -> bytes:
    path = Path(str(value))
    candidates = [path] if path.is_absolute() else [Path.cwd() / path, PROJECT_ROOT / path]
    for candidate in candidates:
        if candidate.is_file():
            try:
                return candidate.read_bytes()
            except OSError as e:
                raise EventlogError(f"consumer {consumer}: {param} file {value}: cannot read: {e.strerror or e}") \
                    from None
    raise EventlogError(f"consumer {consumer}: {param} file {value} not found")


def build_graph(specs: Sequence[ConsumerSpec]) -> ConsumerGraph:
    """The wired graph of freshly built consumers."""
    try:
        return ConsumerGraph([spec.build() for spec in specs])
    except GraphError as e:
        raise EventlogError(f"{e}{plugins.origin_note(e.consumer)}") from None
    except ValueError as e:
        raise EventlogError(str(e)) from None


@contextmanager
def consumer_errors() -> Iterator[None]:
    """A consumer that writes what it did not declare, as a one-line error naming its plugin."""
    try:
        yield
    except GraphError as e:
        raise EventlogError(f"{e}{plugins.origin_note(e.consumer)}") from None

