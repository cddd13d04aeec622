"""Bad input never raises: each unusable trial gets a skip report naming trial and topic."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import msgspec
import numpy as np
import pytest

from consumers import ConsumerGraph
from consumers.teach import BaselineGrasp, GraspFeatureExtractor, LapelScorer, TeachEvaluator, Teleoperation, VarGrasp
from consumers.teach.camera import InputError, depth_metres
from consumers.teach.lapel_model import ModelError, decode_lapel_model
from eventlog.files.reader import LogReader
from eventlog.files.writer import LogWriter
from schemas import Header, RawImage, TrialStart, topics
from schemas.teach import BASELINE_GRASP, LAPEL_SCORES, TEACH_EVALUATION, TeachSkip, skipped_topic
from tests.conftest import CliResult
from tests.test_teach_chain import Events, of, run, session, setup_events, trial_events


def skips(derived: Events, consumer: str) -> list[TeachSkip]:
    return [e for e in of(derived, skipped_topic(consumer)) if isinstance(e, TeachSkip)]


def graph(model_bytes: bytes) -> ConsumerGraph:
    return ConsumerGraph([LapelScorer(files={"model": model_bytes}), BaselineGrasp(), GraspFeatureExtractor(),
                          Teleoperation(), VarGrasp(), TeachEvaluator()])


def three_trials(middle: Events) -> Events:
    rng = np.random.default_rng(21)
    return (setup_events() + trial_events(0, rng, 10_000_000_000) + middle
            + trial_events(2, rng, 30_000_000_000))


def middle_trial(**kwargs: object) -> Events:
    return trial_events(1, np.random.default_rng(22), 20_000_000_000, **kwargs)  # type: ignore[arg-type]


def assert_other_trials_go_through(derived: Events) -> None:
    assert sorted(e.trial for e in of(derived, BASELINE_GRASP)) == [0, 2]


def test_a_trial_without_depth_is_reported_and_the_others_go_through(model: bytes) -> None:
    derived = run(graph(model), three_trials(middle_trial(depth=False)))
    assert_other_trials_go_through(derived)
    (skip,) = skips(derived, "teach.lapel")
    assert skip.trial == 1 and skip.topic == topics.KINECT_DEPTH and "no depth image" in skip.reason
    assert skip.reason.startswith("trial 1, eventlog/kinect/depth:")
    (teleop,) = skips(derived, "teach.teleop")
    assert teleop.trial == 1 and "no robot proposal" in teleop.reason


def test_a_collar_box_outside_the_image_is_reported(model: bytes) -> None:
    derived = run(graph(model), three_trials(middle_trial(box_shift=2000)))
    assert_other_trials_go_through(derived)
    (skip,) = skips(derived, "teach.lapel")
    assert skip.trial == 1 and skip.topic == topics.COLLAR_BOX and "outside the 640x480 image" in skip.reason


def test_all_hole_frames_are_reported(model: bytes) -> None:
    middle = [(t, msgspec.structs.replace(e, data=bytes(len(e.data))) if isinstance(e, RawImage) else e)
              for t, e in middle_trial()]
    derived = run(graph(model), three_trials(middle))
    assert_other_trials_go_through(derived)
    reports = skips(derived, "teach.lapel")
    assert [r.trial for r in reports] == [1, 1, 1, 1]
    assert sum("all holes" in r.reason for r in reports) == 3
    assert "every depth frame was unusable" in reports[-1].reason


def test_a_depth_image_of_the_wrong_encoding_is_reported(model: bytes) -> None:
    middle = [(t, msgspec.structs.replace(e, encoding="32FC1") if isinstance(e, RawImage) else e)
              for t, e in middle_trial()]
    derived = run(graph(model), three_trials(middle))
    assert_other_trials_go_through(derived)
    assert sum("encoding is '32FC1'" in r.reason for r in skips(derived, "teach.lapel")) == 3


@pytest.mark.parametrize("width, height, step, size, why", [
    (1, 2, 3, 6, "step 3 is invalid: a 16UC1 row of 1 pixels needs an even step of at least 2 bytes"),
    (4, 2, 7, 14, "step 7 is invalid"),
    (4, 2, 6, 16, "step 6 is invalid: a 16UC1 row of 4 pixels needs an even step of at least 8 bytes"),
    (4, 2, 10, 19, "has 19 bytes, expected 20"),
    (0, 2, 2, 4, "size 0x2 is empty"),
])
def test_a_depth_image_whose_layout_does_not_add_up_is_an_input_error(width: int, height: int, step: int,
                                                                       size: int, why: str) -> None:
    image = RawImage(header=Header(seq=0, stamp_ns=1), width=width, height=height, encoding="16UC1", step=step,
                     data=bytes(size))
    with pytest.raises(InputError, match=why):
        depth_metres(image)


def test_a_padded_depth_row_is_read_without_its_padding() -> None:
    rows = np.array([[1000, 2000, 7, 7], [3000, 0, 7, 7]], "<u2")
    image = RawImage(header=Header(seq=0, stamp_ns=1), width=2, height=2, encoding="16UC1", step=8,
                     data=rows.tobytes())
    assert np.allclose(depth_metres(image), [[1.0, 2.0], [3.0, 0.0]], rtol=1e-6, atol=0)


def test_a_depth_image_with_an_odd_step_is_reported(model: bytes) -> None:
    middle = [(t, msgspec.structs.replace(e, step=e.step + 1, data=e.data + bytes(e.height))
               if isinstance(e, RawImage) else e) for t, e in middle_trial()]
    derived = run(graph(model), three_trials(middle))
    assert_other_trials_go_through(derived)
    reports = skips(derived, "teach.lapel")
    assert sum("even step of at least 1280 bytes" in r.reason for r in reports) == 3
    assert [r.trial for r in reports] == [1, 1, 1, 1]


@pytest.mark.parametrize("bad, why", [
    (b"", "empty"),
    (b"{not json", "not a lapel model file"),
    (b'{"kind": "something else"}', "not a lapel model file"),
])
def test_a_missing_or_foreign_model_file_is_reported_per_trial(bad: bytes, why: str) -> None:
    derived = run(graph(bad), session(2, seed=5))
    reports = skips(derived, "teach.lapel")
    assert [r.trial for r in reports] == [0, 1]
    assert all(r.topic == "files/model" and why in r.reason for r in reports)
    assert not of(derived, LAPEL_SCORES)


def test_a_model_of_another_descriptor_size_is_reported(model: bytes) -> None:
    m = decode_lapel_model(model)
    bad = msgspec.json.encode(msgspec.structs.replace(m, weights=m.weights[:-3]))
    derived = run(graph(bad), session(1, seed=6))
    (skip,) = skips(derived, "teach.lapel")
    assert f"has {len(m.weights) - 3} weights" in skip.reason


@pytest.mark.parametrize("change, why", [
    ({"cell": 0}, "cell 0 must be at least 1"),
    ({"step": 0}, "step 0 must be at least 1"),
    ({"grid": 0}, "grid 0 must be at least 1"),
    ({"smooth": -1}, "smooth -1 must be at least 0"),
    ({"cell": 1000}, "a descriptor would depend on pixels 1505 px away"),
    ({"rings": (2, 6, 9)}, "rings (2, 6, 9) must start with the single pole bin"),
    ({"rings": (1, 0, 16)}, "rings (1, 0, 16)"),
])
def test_a_model_with_unusable_finddd_parameters_is_reported(model: bytes, change: dict[str, object],
                                                             why: str) -> None:
    m = decode_lapel_model(model)
    bad = msgspec.json.encode(msgspec.structs.replace(m, finddd=msgspec.structs.replace(m.finddd, **change)))
    with pytest.raises(ModelError, match="lapel model FINDDD parameters are unusable: "):
        decode_lapel_model(bad)
    derived = run(graph(bad), session(1, seed=6))
    (skip,) = skips(derived, "teach.lapel")
    assert skip.topic == "files/model" and why in skip.reason
    assert not of(derived, LAPEL_SCORES)


def test_too_few_trials_for_the_split_are_reported_and_counted(model: bytes) -> None:
    events = three_trials(middle_trial(depth=False))
    derived = run(graph(model), events)
    (skip,) = skips(derived, "teach.var")
    assert "only 2 trials have both features and a user grasp; the split needs at least 20" in skip.reason
    (evaluation,) = of(derived, TEACH_EVALUATION)
    assert evaluation.skipped == {"teach.lapel": 1, "teach.teleop": 1, "teach.var": 1}
    assert "no VAR model" in evaluation.reason
    assert [s.source for s in evaluation.summaries] == ["baseline"] and evaluation.summaries[0].trials == 2


def test_trials_of_another_scenario_are_left_alone(model: bytes) -> None:
    events = [(t, msgspec.structs.replace(e, scenario="laser") if isinstance(e, TrialStart) else e)
              for t, e in session(2, seed=13)]
    assert run(graph(model), events) == []


TEACH_RECORDING = Path(__file__).resolve().parent.parent / "recordings" / "teach-2b.mcap"


@pytest.mark.parametrize("setting, why", [
    ("teach.var.test_fraction=1", "Expected `float` < 1.0 - at `$.test_fraction`"),
    ("teach.var.test_fraction=0", "Expected `float` > 0.0 - at `$.test_fraction`"),
    ("teach.var.seed=-1", "Expected `int` >= 0 - at `$.seed`"),
    ("teach.features.radius=-1", "Expected `int` >= 0 - at `$.radius`"),
    ("teach.features.count=0", "Expected `int` >= 1 - at `$.count`"),
    ("teach.teleop.cutoff=1", "Expected `float` < 1.0 - at `$.cutoff`"),
    ("teach.teleop.order=0", "Expected `int` >= 1 - at `$.order`"),
    ("teach.baseline.theta=4", "Expected `float` <= 3.141592653589793 - at `$.theta`"),
    ("teach.evaluation.splits=-1", "Expected `int` >= 0 - at `$.splits`"),
])
def test_a_parameter_out_of_range_is_refused_in_one_line(cli: Callable[..., CliResult], tmp_path: Path,
                                                         setting: str, why: str) -> None:
    result = cli("replay", TEACH_RECORDING, "-o", tmp_path / "out.mcap", "--set", setting)
    consumer = setting.rpartition(".")[0]
    assert result.one_line_error() == f"eventlog: consumer {consumer}: bad parameter: {why}"
    assert not (tmp_path / "out.mcap").exists()


def test_an_unstable_teleoperation_filter_is_refused_in_one_line(cli: Callable[..., CliResult],
                                                                 tmp_path: Path) -> None:
    result = cli("replay", TEACH_RECORDING, "-o", tmp_path / "out.mcap", "--set", "teach.teleop.order=8",
                 "--set", "teach.teleop.cutoff=0.001")
    assert result.one_line_error().startswith("eventlog: consumer teach.teleop: bad parameter: a Butterworth "
                                              "low-pass of order 8 with cut-off 0.001 is numerically unstable")


def test_a_negative_trial_number_is_reported_and_the_replay_goes_on(cli: Callable[..., CliResult],
                                                                    tmp_path: Path) -> None:
    rng = np.random.default_rng(40)
    recording = tmp_path / "negative.mcap"
    events = setup_events() + trial_events(-3, rng, 10_000_000_000) + trial_events(0, rng, 20_000_000_000)
    with LogWriter(recording) as writer:
        for topic, event in events:
            writer.write(topic, event)
    cli("replay", recording, "-o", tmp_path / "out.mcap").ok()
    with LogReader(tmp_path / "out.mcap") as reader:
        derived = list(reader.events())
    (skip,) = skips(derived, "teach.teleop")
    assert skip.trial == -3 and skip.topic == topics.TRIAL
    assert skip.reason == "trial -3, eventlog/trial: the trial number is negative, the teach consumers leave the " \
                          "trial's events out"
    assert [e.trial for e in of(derived, BASELINE_GRASP)] == [0]
    (evaluation,) = of(derived, TEACH_EVALUATION)
    assert evaluation.skipped["teach.teleop"] == 1 and evaluation.buttons == [2]
