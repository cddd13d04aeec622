"""``eventlog train finddd``: fit the lapel model on labelled teach recordings."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated

import msgspec
import typer

from eventlog.cli.console import err, out
from eventlog.errors import EventlogError

train_app = typer.Typer(no_args_is_help=True, help="Train the models the consumers take as files.")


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


@train_app.command("finddd")
def finddd_command(
    recordings: Annotated[list[Path], typer.Argument(help="Teach recordings with ShirtTruth.", exists=True,
                                                     dir_okay=False)],
    output: Annotated[Path, typer.Option("-o", "--output", help="Model file to write (JSON).")],
    pixels: Annotated[int, typer.Option(help="Training pixels drawn per trial.")] = 1500,
    raise_mm: Annotated[float, typer.Option(help="Height above the shirt surface that labels a lapel pixel.")] = 4.0,
    front_mm: Annotated[float, typer.Option(help="Lapel pixels lie below this shirt-frame x (0 = neck centre).")] = 0.0,
    seed: Annotated[int, typer.Option(help="Seed of the pixel draw.")] = 0,
    force: Annotated[bool, typer.Option("--force", help="Overwrite the output.")] = False,
) -> None:
    """Fit the FINDDD lapel model (logistic regression) on labelled recordings."""
    report = train_finddd(recordings, output, pixels=pixels, raise_mm=raise_mm, front_mm=front_mm, seed=seed,
                          force=force)
    for line in report.skipped:
        err.print(f"skipped {line}")
    out.print(f"{report.output}: {report.trials} trials, {report.pixels} pixels ({report.positives} lapel), "
              f"{len(report.skipped)} trials skipped, sha256 {report.sha256}")
