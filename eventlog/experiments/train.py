"""Training the lapel model (``eventlog train finddd``) on labelled teach recordings."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import msgspec

from eventlog.errors import EventlogError


@dataclass
class TrainReport:
    """What a training run used and left out."""

    output: Path
    sha256: str
    trials: int
    pixels: int
    positives: int
    skipped: list[str] = field(default_factory=list)


def train_finddd(recordings: list[Path], output: Path, *, pixels: int = 1500, raise_mm: float = 4.0,
                 front_mm: float = 0.0, seed: int = 0, force: bool = False) -> TrainReport:
    """Train the lapel model on every trial of the recordings and write it to ``output``."""
    from consumers.teach.finddd import FindddParams
    from consumers.teach.lapel_model import LapelSample, ModelError, decode_lapel_model, model_sha256, train_lapel_model
    from consumers.teach.training import TRAINING_TOPICS, LabelParams, training_samples
    from eventlog.files.output import atomic_output, check_output
    from eventlog.files.reader import LogReader

    check_output(output, force=force, inputs=recordings)  # before the training, not after it
    try:
        labels = msgspec.convert({"raise_m": raise_mm / 1000.0, "front_m": front_mm / 1000.0, "pixels": pixels,
                                  "seed": seed}, LabelParams)
    except msgspec.ValidationError as e:
        raise EventlogError(f"train finddd: bad option: {e}") from None
    finddd = FindddParams()
    samples: list[LapelSample] = []
    skipped: list[str] = []
    for path in recordings:
        with LogReader(path) as reader:
            for item in training_samples(reader.events(TRAINING_TOPICS), finddd, labels):
                if isinstance(item, str):
                    skipped.append(f"{path.name}: {item}")
                else:
                    samples.append(LapelSample(trial=len(samples), descriptors=item.descriptors, labels=item.labels))
    try:
        data = train_lapel_model(samples, finddd, labels.describe())
    except ModelError as e:
        raise EventlogError(f"cannot train the lapel model: {e}") from None
    with atomic_output(output, force=force, inputs=recordings) as tmp:
        tmp.write_bytes(data)
    model = decode_lapel_model(data)
    return TrainReport(output=output, sha256=model_sha256(data), trials=model.trials, pixels=model.pixels,
                       positives=model.positives, skipped=skipped)
