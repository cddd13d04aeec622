"""``eventlog experiment laser``: the laser one-drag experiment, per-object grasp success beside the paper.

Records a laser session over zenoh (every object, or those ``objects`` names, dragged by the ideal user, trial and
error over the strategies the paper's developer tried, then once by each of ``users`` simulated users), replays it
through the consumers, and prints per object the developer's result (Shintani et al. 2021, Sec. 4.2: 11 of 12, L
failed) and the simulated users' success rate beside the test subjects' (Sec. 4.3.2: 78.1% over C, A, F, G, K, J),
with the kinds of failure, the paper's figures taken over the objects run. The same numbers go to
``laser-experiment.json`` and the table to ``laser-experiment.png``.
``run_seeds`` runs it for several scenario seeds and prints the per-object rates pooled over them with their
intervals (``eventlog.experiments.laser_spread``).
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import msgspec  # noqa: E402
from rich.table import Table  # noqa: E402

from consumers.laser.evaluation import PAPER_DEVELOPER, PAPER_SUBJECTS, PAPER_SUBJECTS_RATE  # noqa: E402
from eventlog.cli.console import out  # noqa: E402
from eventlog.errors import EventlogError  # noqa: E402
from eventlog.experiments import laser_spread  # noqa: E402
from eventlog.experiments.run import record_and_replay, seed_directories  # noqa: E402
from eventlog.runtime.scenarios import ALL_OBJECTS, ScenarioArgs  # noqa: E402
from producers.scenes.objects import OBJECTS  # noqa: E402
from schemas import topics  # noqa: E402
from schemas.laser import LaserEvaluation, ObjectSuccess  # noqa: E402

FAILURE_WRAP = 80
"""Characters per line of the failures column in the PNG."""
COLUMNS = ("object", "developer", "paper", "users", "paper users", "failures")


def run(seed: int, users: int, directory: Path, objects: str = ALL_OBJECTS) -> dict[str, Any]:
    """Run the experiment on ``objects`` into ``directory``; print the table; return what went into the JSON."""
    args = ScenarioArgs("laser", seed=seed, users=users, objects=objects)
    run_ = record_and_replay(args, directory, "laser")
    evaluations: dict[str, LaserEvaluation] = {e.population: e for e in run_.results_of(topics.LASER_EVALUATION)
                                               if isinstance(e, LaserEvaluation)}
    if "developer" not in evaluations:
        raise EventlogError(f"{run_.results}: the laser evaluation consumer wrote no evaluation")
    rows = table_rows(evaluations)
    print_table(evaluations, rows)
    plot = directory / "laser-experiment.png"
    plot_table(rows, plot, seed, users)
    subjects = evaluations.get("subjects")
    report = {
        "scenario": msgspec.to_builtins(args), "recording": str(run_.recording), "results": str(run_.results),
        "plot": str(plot), "evaluations": {k: msgspec.to_builtins(v) for k, v in evaluations.items()},
        "paper": {"developer": PAPER_DEVELOPER, "subjects": PAPER_SUBJECTS, "subjects_rate": PAPER_SUBJECTS_RATE},
        "users_rate_on_paper_objects": None if subjects is None else paper_objects_rate(subjects),
        "wall_s": run_.report.wall_s,
    }
    (directory / "laser-experiment.json").write_text(json.dumps(report, indent=2))
    return report


def run_seeds(seed: int, seeds: int, users: int, directory: Path, objects: str = ALL_OBJECTS) -> dict[str, Any]:
    """``run`` for scenario seeds ``seed`` .. ``seed + seeds - 1`` (each in its own subdirectory when there
    are several), then the pooled per-object rates with intervals, into ``laser-seeds.json``."""
    pairs = seed_directories(seed, seeds, directory)
    reports = [run(s, users, d, objects) for s, d in pairs]
    runs = [{k: msgspec.convert(v, LaserEvaluation) for k, v in r["evaluations"].items()} for r in reports]
    summary = laser_spread.spread(runs)
    laser_spread.print_spread(summary, [s for s, _ in pairs])
    report = {"seeds": [s for s, _ in pairs], "users": users, "objects": objects, "spread": summary,
              "runs": [r["recording"] for r in reports]}
    (directory / "laser-seeds.json").write_text(json.dumps(report, indent=2))
    return report


def paper_objects_rate(evaluation: LaserEvaluation) -> float | None:
    """The success rate over the objects the paper's test subjects dragged (C, A, F, G, K, J)."""
    chosen = [o for o in evaluation.objects if o.object_id in PAPER_SUBJECTS]
    trials = sum(o.trials for o in chosen)
    return sum(o.successes for o in chosen) / trials if trials else None


def table_rows(evaluations: dict[str, LaserEvaluation]) -> list[tuple[str, ...]]:
    """One row of COLUMNS per object, in the developer's order."""
    developer = {o.object_id: o for o in evaluations["developer"].objects}
    subjects = {o.object_id: o for o in evaluations["subjects"].objects} if "subjects" in evaluations else {}
    rows: list[tuple[str, ...]] = []
    for object_id, dev in developer.items():
        user = subjects.get(object_id)
        paper_user = PAPER_SUBJECTS.get(object_id)
        rows.append((
            f"{object_id} {OBJECTS[object_id].name}" if object_id in OBJECTS else object_id,
            ("grasped" if dev.successes == dev.trials else "failed") + _attempts(dev),
            "-" if dev.paper_rate is None else ("grasped" if dev.paper_rate == 1.0 else "failed"),
            "-" if user is None else f"{user.successes}/{user.trials} ({user.rate:.0%})",
            "-" if paper_user is None else f"{paper_user:.1%}",
            _failures(dev, user),
        ))
    return rows


def _attempts(dev: ObjectSuccess) -> str:
    """`` (n attempts)`` when the developer tried the object more than once."""
    return f" ({dev.attempts} attempts)" if dev.attempts > dev.trials else ""


def _failures(dev: ObjectSuccess, user: ObjectSuccess | None) -> str:
    parts = [f"developer: {k}" + (f" x{n}" if n > 1 else "") for k, n in dev.failures.items()]
    if user is not None:
        parts += [f"{k} x{n}" for k, n in user.failures.items()]
    return "; ".join(parts)


def print_table(evaluations: dict[str, LaserEvaluation], rows: list[tuple[str, ...]]) -> None:
    """The per-object table and the overall rates beside the paper's."""
    table = Table(title="Laser one-drag grasps: simulation beside Shintani et al. 2021 (Sec. 4.2, 4.3)")
    for column in COLUMNS:
        table.add_column(column, justify="left" if column in ("object", "failures") else "right")
    for row in rows:
        table.add_row(*row)
    out.print(table)
    dev = evaluations["developer"]
    objects = [o.object_id for o in dev.objects]
    paper_dev, paper_users = laser_spread.paper_developer(objects), laser_spread.paper_subjects_rate(objects)
    out.print(f"developer (ideal user): {dev.successes} of {dev.trials} grasped ({dev.rate:.1%}); paper: "
              + ("-" if paper_dev is None else f"{paper_dev['k']} of {paper_dev['n']} ({paper_dev['rate']:.1%})"))
    subjects = evaluations.get("subjects")
    if subjects is not None:
        on_paper = paper_objects_rate(subjects)
        out.print(f"simulated users: {subjects.successes} of {subjects.trials} grasped ({subjects.rate:.1%}); "
                  + ("" if on_paper is None else f"{laser_spread.paper_objects_label(objects)} {on_paper:.1%}; ")
                  + "paper's subjects: " + ("-" if paper_users is None else f"{paper_users:.1%}"))


def plot_table(rows: list[tuple[str, ...]], path: Path, seed: int, users: int) -> None:
    """The table as a PNG."""
    text = [[*r[:-1], "\n".join(textwrap.wrap(r[-1], FAILURE_WRAP))] for r in rows]
    lines = [max(1, cell.count("\n") + 1) for *_, cell in text]
    fig, ax = plt.subplots(figsize=(13, 0.3 * sum(lines) + 0.2 * len(rows) + 1.2), dpi=100)
    ax.axis("off")
    cells = ax.table(cellText=text, colLabels=list(COLUMNS), loc="center", cellLoc="left",
                     colWidths=[0.17, 0.13, 0.07, 0.1, 0.08, 0.45])
    cells.auto_set_font_size(False)
    cells.set_fontsize(8)
    row_height = 1.0 / (sum(lines) + len(rows) + 2)
    for (row, _), cell in cells.get_celld().items():
        cell.set_height(row_height * (1.5 if row == 0 else lines[row - 1] + 0.6))
    ax.set_title(f"Laser one-drag grasps (seed {seed}, {users} simulated users) beside the paper")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
