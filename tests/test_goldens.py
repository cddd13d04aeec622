"""The golden gate: every golden recording replays to its expected results, byte for byte, and a
changed consumer parameter fails the gate with a readable diff."""

from __future__ import annotations

import pytest

from eventlog.files.reader import LogReader
from eventlog.runtime import goldens
from schemas.teach import TEACH_EVALUATION, VAR_GRASP, VAR_MODEL

GOLDENS = goldens.load()
MB = 1024 * 1024


@pytest.mark.parametrize("golden", GOLDENS, ids=[g.name for g in GOLDENS])
def test_golden_replays_to_its_expected_results(golden: goldens.Golden) -> None:
    identical, diffs = goldens.check(golden)
    changed = [d.topic for d in diffs if not d.same]
    assert not changed, f"{golden.name}: results changed on {changed}; see `eventlog golden check {golden.name}`"
    assert identical
    assert any(d.count_a for d in diffs), "the expected results hold no derived event"


def test_teach_goldens_gate_the_var_model_and_the_evaluation() -> None:
    for golden in GOLDENS:
        if golden.args.scenario == "teach":
            with LogReader(golden.expected) as reader:
                counts = {c.topic: 0 for c in reader.contents.channels.values()}
                for m in reader.messages(raw=True):
                    counts[m.topic] += 1
            assert counts[VAR_MODEL] == 1 and counts[VAR_GRASP] > 0 and counts[TEACH_EVALUATION] == 1, golden.name


def test_goldens_are_small() -> None:
    sizes = {path.name: path.stat().st_size for g in GOLDENS for path in (g.recording, g.expected)}
    assert all(size < 10 * MB for size in sizes.values()), sizes
    assert sum(sizes.values()) < 50 * MB, sizes


def test_a_changed_parameter_fails_the_gate_with_a_readable_diff(cli) -> None:
    result = cli("golden", "check", "laser", "--set", "laser.grasp.min_points=100000")
    assert result.code == 1
    assert "laser: changed" in result.stdout
    assert "eventlog/laser/grasp" in result.stdout and "differ" in result.stdout
    assert "golden(s) changed: laser" in result.stdout
