"""The papers' experiments end to end, the demo, and training the models they use."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from eventlog.cli.console import err, out
from eventlog.cli.options import CommandGroup, app, within
from schemas.conventions.rng import MAX_SEED

train_app = typer.Typer(cls=CommandGroup, help="Train the models the consumers take as files.")
app.add_typer(train_app, name="train")
experiment_app = typer.Typer(cls=CommandGroup, help="The papers' experiments, end to end.")
app.add_typer(experiment_app, name="experiment")


@experiment_app.command("teach")
def experiment_teach(
    trials: Annotated[int, typer.Option(help="Trials (the paper has 50).")] = 50,
    seed: Annotated[int, typer.Option(help="Scenario seed (the first one with --seeds).")] = 0,
    seeds: Annotated[int, typer.Option(help="Run the seeds seed .. seed + N - 1 and report the spread over them.")] = 1,
    buttons: Annotated[int, typer.Option(help="Shirt buttons closed, 1 or 2.")] = 2,
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Output directory.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Write over the files of an earlier run.")] = False,
) -> None:
    """Teaching grasps: record, replay, and print baseline vs VAR beside the paper's tables, with intervals."""
    from eventlog.experiments.run import check_seeds, output_directory
    from eventlog.experiments.teach import run_seeds

    check_seeds(seeds, seed)
    _check_scenario("teach", seed, {"trials": trials, "buttons": buttons})
    directory = output_directory(output, _default_directory("teach", seed, seeds, f"b{buttons}"), force=force)
    run_seeds(trials, seed, seeds, buttons, directory)
    out.print(f"written to {directory}/: teach.mcap, teach.results.mcap, teach-experiment.json, teach-errors.png"
              + (" per seed-S/ directory" if seeds > 1 else "") + ", teach-seeds.json")


@experiment_app.command("laser")
def experiment_laser(
    seed: Annotated[int, typer.Option(help="Scenario seed (the first one with --seeds).")] = 0,
    seeds: Annotated[int, typer.Option(help="Run the seeds seed .. seed + N - 1 and report the spread over them.")] = 1,
    users: Annotated[int, typer.Option(help="Simulated users after the ideal one (the paper has 8).")] = 8,
    objects: Annotated[str, typer.Option(help="The objects to drag, as letters of A-L (the paper's twelve); each "
                                              "is placed by its place in this list, so a subset is a session of "
                                              "its own, not a slice of the full one.")] = "ABCDEFGHIJKL",
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Output directory.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Write over the files of an earlier run.")] = False,
) -> None:
    """Laser one-drag: record, replay, and print per-object grasp success beside the paper's, with intervals."""
    from eventlog.experiments.laser import run_seeds
    from eventlog.experiments.run import check_seeds, output_directory
    from eventlog.runtime.scenarios import ALL_OBJECTS

    check_seeds(seeds, seed)
    _check_scenario("laser", seed, {"users": users, "objects": objects})
    tail = f"u{users}" + ("" if objects == ALL_OBJECTS else f"-{objects}")
    directory = output_directory(output, _default_directory("laser", seed, seeds, tail), force=force)
    run_seeds(seed, seeds, users, directory, objects)
    out.print(f"written to {directory}/: laser.mcap, laser.results.mcap, laser-experiment.json, laser-experiment.png"
              + (" per seed-S/ directory" if seeds > 1 else "") + ", laser-seeds.json")


def _check_scenario(scenario: str, seed: int, given: dict[str, int | bool | str | None]) -> None:
    """Refuse the scenario's options before any output is made."""
    from eventlog.runtime.scenarios import ScenarioArgs

    ScenarioArgs.from_options(scenario, seed, given).check()


def _default_directory(name: str, seed: int, seeds: int, tail: str) -> str:
    """``NAME-experiment-seedS-TAIL``, with ``-nN`` for several seeds."""
    return f"{name}-experiment-seed{seed}" + (f"-n{seeds}" if seeds > 1 else "") + f"-{tail}"


@app.command()
def demo(
    output: Annotated[Path, typer.Option("-o", "--output", help="Output directory.")] = Path("eventlog-demo"),
    seed: Annotated[int, typer.Option(help="Scenario seed.")] = 1,
) -> None:
    """A short teach and a short laser experiment end to end: record over zenoh, replay, results, .rrd.

    Each run writes its directory afresh (default ./eventlog-demo).
    """
    from eventlog.experiments.demo import run as run_demo
    from eventlog.experiments.run import output_directory

    run_demo(output_directory(output, str(output), force=True), seed)


MAX_TRAIN_PIXELS = 1_000_000
MAX_LABEL_MM = 1000.0
"""Label heights and offsets beyond a metre lie outside any shirt's collar box."""


@train_app.command("finddd")
def train_finddd_command(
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
    from eventlog.experiments.train import train_finddd
    from eventlog.files.output import refuse_repeats

    refuse_repeats(recordings, "training on it twice would count its trials twice")
    within("--pixels", pixels, 2, MAX_TRAIN_PIXELS, limit="a memory limit: pixels per trial")
    within("--raise-mm", raise_mm, 0.0, MAX_LABEL_MM, unit=" mm")
    within("--front-mm", front_mm, -MAX_LABEL_MM, MAX_LABEL_MM, unit=" mm")
    within("--seed", seed, 0, MAX_SEED)
    report = train_finddd(recordings, output, pixels=pixels, raise_mm=raise_mm, front_mm=front_mm, seed=seed,
                          force=force)
    for line in report.skipped:
        err.print(f"skipped {line}")
    out.print(f"{report.output}: {report.trials} trials, {report.pixels} pixels ({report.positives} lapel), "
              f"{len(report.skipped)} trials skipped, sha256 {report.sha256}")
