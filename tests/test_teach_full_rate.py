"""``--full-rate`` teach sessions: the Kinect at 30 Hz for the whole trial, everything else as in a default session."""

from __future__ import annotations

import numpy as np

from eventlog.files.codec import encode
from eventlog.runtime.scenarios import ScenarioArgs, scenario_events
from schemas import topics


def test_the_kinect_publishes_at_30_hz_from_the_first_frame_to_the_last_hand_frame() -> None:
    default = list(scenario_events(ScenarioArgs("teach", seed=4, trials=1, start_ns=0)))
    full = list(scenario_events(ScenarioArgs("teach", seed=4, trials=1, start_ns=0, full_rate=True)))
    stamps = [e.header.stamp_ns for _, e in full]
    assert stamps == sorted(stamps)
    depth = [e for t, e in full if t == topics.KINECT_DEPTH]
    period = np.diff([e.header.stamp_ns for e in depth])
    assert np.all(np.abs(period - 1e9 / 30) <= 1)
    assert [e.header.seq for e in depth] == list(range(len(depth)))
    hands = [e.header.stamp_ns for t, e in full if t == topics.LEAP_HAND]
    assert depth[-1].header.stamp_ns <= hands[-1] < depth[-1].header.stamp_ns + 1e9 / 30
    box = next(e for t, e in full if t == topics.COLLAR_BOX)
    before_box = [e for e in depth if e.header.stamp_ns <= box.header.stamp_ns]
    assert full.index((topics.COLLAR_BOX, box)) > full.index((topics.KINECT_DEPTH, before_box[-1]))
    # the default session's frames open the full-rate one; every other event is the same
    default_depth = [encode(e) for t, e in default if t == topics.KINECT_DEPTH]
    assert [encode(e) for e in depth[:len(default_depth)]] == default_depth
    others = [(t, encode(e)) for t, e in full if t != topics.KINECT_DEPTH]
    assert others == [(t, encode(e)) for t, e in default if t != topics.KINECT_DEPTH]
    assert len(depth) > 30 * 4  # detection, the arm's move and the correction take seconds


def test_full_rate_is_recorded_in_the_session_metadata_only_when_set() -> None:
    assert ScenarioArgs("teach", seed=1, start_ns=0, full_rate=True).metadata()["full_rate"] is True
    assert "full_rate" not in ScenarioArgs("teach", seed=1, start_ns=0).metadata()


def test_the_laser_scenario_refuses_full_rate(cli, tmp_path) -> None:
    assert cli("record", "--scenario", "laser", "--full-rate", "-o", tmp_path / "x.mcap").one_line_error() == \
        "eventlog: the laser scenario does not take --full-rate"
