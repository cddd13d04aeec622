"""Golden recordings: small seeded sessions in ``recordings/`` with the results they must replay to.

``recordings/goldens.json`` lists each golden's scenario arguments. ``update`` records the
sessions again from their seeds and replays them into ``<name>.expected.mcap``; ``check`` replays
each recording afresh and diffs it against its expected results: the CI gate.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import msgspec

from eventlog.errors import EventlogError
from eventlog.files.reader import LogReader
from eventlog.runtime.consumer_specs import PROJECT_ROOT, specs_for
from eventlog.runtime.diff import TopicDiff, diff_logs
from eventlog.runtime.replay import replay_file
from eventlog.runtime.scenarios import ScenarioArgs, record_scenario

RECORDINGS = PROJECT_ROOT / "recordings"
MANIFEST = RECORDINGS / "goldens.json"


@dataclass(frozen=True)
class Golden:
    name: str
    args: ScenarioArgs

    @property
    def recording(self) -> Path:
        return RECORDINGS / f"{self.name}.mcap"

    @property
    def expected(self) -> Path:
        return RECORDINGS / f"{self.name}.expected.mcap"


def load(names: Sequence[str] = ()) -> list[Golden]:
    """The goldens of the manifest (only ``names`` when given)."""
    entries = msgspec.json.decode(MANIFEST.read_bytes(), type=dict[str, ScenarioArgs])
    goldens = [Golden(name, args) for name, args in entries.items()]
    unknown = set(names) - {g.name for g in goldens}
    if unknown:
        known = ", ".join(g.name for g in goldens)
        raise EventlogError(f"no golden named {', '.join(sorted(unknown))} (known: {known})")
    return [g for g in goldens if not names or g.name in names]


def replay_golden(golden: Golden, output: Path, settings: dict[str, dict[str, object]] | None = None) -> None:
    """Replay a golden recording through every consumer it feeds."""
    with LogReader(golden.recording) as reader:
        topics = [c.topic for c in reader.contents.channels.values()]
    replay_file(golden.recording, output, specs_for(None, settings or {}, topics), force=True)


def update(golden: Golden, *, record: bool = True) -> None:
    """Record the golden again from its seed (unless ``record`` is False), then its expected results."""
    if record:
        report = record_scenario(golden.args, golden.recording.with_suffix(".partial"))
        if report.producer_error:
            raise EventlogError(f"golden {golden.name}: a producer failed: {report.producer_error}")
        golden.recording.with_suffix(".partial").replace(golden.recording)
    replay_golden(golden, golden.expected)


def check(golden: Golden, settings: dict[str, dict[str, object]] | None = None) -> tuple[bool, list[TopicDiff]]:
    """Replay a golden afresh and compare with its expected results: (byte-identical, per-topic diff)."""
    with tempfile.TemporaryDirectory() as tmp:
        fresh = Path(tmp) / f"{golden.name}.results.mcap"
        replay_golden(golden, fresh, settings)
        identical = fresh.read_bytes() == golden.expected.read_bytes()
        return identical, diff_logs(golden.expected, fresh)
