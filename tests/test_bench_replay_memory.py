"""``eventlog bench replay``'s peak memory: the resident peak (VmHWM) of a real ``eventlog replay`` process."""

from __future__ import annotations

from pathlib import Path

import pytest

from eventlog.bench.replay import replay_peak_rss_mb
from eventlog.errors import EventlogError
from eventlog.files.reader import LogReader
from eventlog.runtime.recording import record_session
from eventlog.runtime.scenarios import ScenarioArgs, scenario_events


def test_peak_memory_is_that_of_a_replay_that_wrote_its_results(tmp_path: Path) -> None:
    args = ScenarioArgs("laser", seed=1)
    recording = tmp_path / "laser.mcap"
    record_session(scenario_events(args), recording, scenario="laser", seed=1, extra=args.metadata())
    peak = replay_peak_rss_mb(recording, tmp_path / "results.mcap")
    assert 20 < peak < 4096  # an interpreter with numpy loaded, not the bench process's own peak
    with LogReader(tmp_path / "results.mcap") as results:
        assert results.contents.statistics.message_count > 0


def test_a_failed_replay_is_a_one_line_error(tmp_path: Path) -> None:
    with pytest.raises(EventlogError, match=r"^eventlog replay .*missing\.mcap failed: eventlog: .*no such file$"):
        replay_peak_rss_mb(tmp_path / "missing.mcap", tmp_path / "results.mcap")
