"""``eventlog train finddd`` on a small synthetic recording: same recording, same model bytes."""

from __future__ import annotations

from pathlib import Path

import msgspec
import pytest

from consumers.teach.lapel_model import decode_lapel_model, model_sha256
from eventlog.errors import EventlogError
from eventlog.experiments.train import train_finddd
from eventlog.files.writer import LogWriter
from schemas import ShirtTruth, TrialStart
from tests.test_teach_chain import session


def record(path: Path, trials: int, seed: int, first_trial: int = 0, **kwargs: object) -> Path:
    with LogWriter(path) as writer:
        for topic, event in session(trials, seed, **kwargs):
            if isinstance(event, (TrialStart, ShirtTruth)):
                event = msgspec.structs.replace(event, trial=event.trial + first_trial)
            writer.write(topic, event)
    return path


def test_training_from_recordings_is_reproducible(tmp_path: Path) -> None:
    recording = record(tmp_path / "train.mcap", 2, seed=3)
    first = train_finddd([recording], tmp_path / "a.json", pixels=400)
    second = train_finddd([recording], tmp_path / "b.json", pixels=400)
    data = (tmp_path / "a.json").read_bytes()
    assert data == (tmp_path / "b.json").read_bytes()
    assert first.sha256 == second.sha256 == model_sha256(data)
    assert first.trials == 2 and first.skipped == []
    assert decode_lapel_model(data).pixels == first.pixels == 800


def test_training_skips_trials_without_depth_and_refuses_no_data(tmp_path: Path) -> None:
    recording = record(tmp_path / "nodepth.mcap", 2, seed=4, depth=False)
    with pytest.raises(EventlogError, match="no training samples"):
        train_finddd([recording], tmp_path / "m.json")
    assert not (tmp_path / "m.json").exists()


def test_negative_trial_numbers_train_like_any_others(tmp_path: Path) -> None:
    recording = record(tmp_path / "negative.mcap", 2, seed=3, first_trial=-2)
    report = train_finddd([recording], tmp_path / "m.json", pixels=400)
    assert report.trials == 2 and report.skipped == [] and report.pixels == 800
