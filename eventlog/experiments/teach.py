"""``eventlog experiment teach``: the teaching-grasps experiment, its tables beside the paper's.

Records a teach session over zenoh, replays it through the consumers, and prints the paper's
Tables 1-4 condensed (mean 3D error, z and theta errors, predictions not found, good-result
shares) for the baseline and the VAR model, with repeated random splits beyond the paper. The
same numbers go to ``teach-experiment.json``, and per-trial errors to ``teach-errors.png``.
``run_seeds`` runs it for several scenario seeds and prints the spread over them beside the paper's
(``eventlog.experiments.teach_spread``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import msgspec  # noqa: E402
from rich.table import Table  # noqa: E402

from eventlog.cli.console import out  # noqa: E402
from eventlog.errors import EventlogError  # noqa: E402
from eventlog.experiments.run import ExperimentRun, record_and_replay, seed_directories  # noqa: E402
from eventlog.experiments.teach_spread import PAPER, print_spread, spread  # noqa: E402
from eventlog.runtime.scenarios import ScenarioArgs  # noqa: E402
from schemas.teach import TEACH_EVALUATION, TeachEvaluation  # noqa: E402

PAPER_GOOD_SHARE = 0.65
"""Share of the 20 test results (both cases) on the shirt near the collar's upper centre."""


def run(trials: int, seed: int, buttons: int, directory: Path, frames_per_trial: int = 3) -> dict[str, Any]:
    """Run the experiment into ``directory``; print its tables; return what went into the JSON."""
    args = ScenarioArgs("teach", seed=seed, trials=trials, buttons=buttons, frames_per_trial=frames_per_trial)
    run_ = record_and_replay(args, directory, "teach")
    evaluation = _evaluation(run_)
    summaries = {s.source: s for s in evaluation.summaries}
    print_tables(evaluation, buttons)
    plot = directory / "teach-errors.png"
    plot_errors(evaluation, plot)
    report = {"scenario": msgspec.to_builtins(args), "recording": str(run_.recording), "results": str(run_.results),
              "plot": str(plot), "paper": PAPER[buttons] | {"good_share": PAPER_GOOD_SHARE},
              "evaluation": msgspec.to_builtins(evaluation),
              "var_beats_half_baseline": _beats_half(summaries)}
    (directory / "teach-experiment.json").write_text(json.dumps(report, indent=2))
    return report


def run_seeds(trials: int, seed: int, seeds: int, buttons: int, directory: Path,
              frames_per_trial: int = 3) -> dict[str, Any]:
    """``run`` for scenario seeds ``seed`` .. ``seed + seeds - 1`` (each in its own subdirectory when there
    are several), then the spread over them beside the paper's, into ``teach-seeds.json``."""
    reports = [run(trials, s, buttons, d, frames_per_trial) for s, d in seed_directories(seed, seeds, directory)]
    evaluations = [msgspec.convert(r["evaluation"], TeachEvaluation) for r in reports]
    summary = spread(evaluations, buttons)
    print_spread(summary, [s for s, _ in seed_directories(seed, seeds, directory)], buttons)
    report = {"seeds": [r["scenario"]["seed"] for r in reports], "buttons": buttons, "spread": summary,
              "runs": [r["recording"] for r in reports]}
    (directory / "teach-seeds.json").write_text(json.dumps(report, indent=2))
    return report


def _evaluation(run_: ExperimentRun) -> TeachEvaluation:
    found = [e for e in run_.results_of(TEACH_EVALUATION) if isinstance(e, TeachEvaluation)]
    if not found:
        raise EventlogError(f"{run_.results}: the evaluation consumer wrote no evaluation")
    return found[-1]


def _beats_half(summaries: dict[str, Any]) -> bool | None:
    """Whether VAR's mean error is under half the baseline's (None when either has no grasp)."""
    var, base = (summaries[s].mean_error_cm if s in summaries else None for s in ("var", "baseline"))
    return None if var is None or base is None else var < 0.5 * base


def print_tables(evaluation: TeachEvaluation, buttons: int) -> None:
    """The summary beside the paper, the per-trial errors, and the repeated splits."""
    paper = PAPER[buttons]
    s = {x.source: x for x in evaluation.summaries}
    out.print(f"[bold]Teach experiment[/]: {evaluation.trials} trials, {buttons} button(s) closed, "
              f"split seed {evaluation.seed}, test trials {evaluation.test_trials}")
    if evaluation.reason:
        out.print(f"[yellow]{evaluation.reason}[/]")
    table = Table(title="Baseline vs VAR on the test split (paper beside)")
    for column in ("", "baseline", "VAR", "paper baseline", "paper VAR"):
        table.add_column(column, justify="left" if not column else "right")

    def cell(source: str, attr: str, fmt: str) -> str:
        value = getattr(s[source], attr) if source in s else None
        return "-" if value is None else format(value, fmt)

    table.add_row("mean 3D error (cm)", cell("baseline", "mean_error_cm", ".2f"), cell("var", "mean_error_cm", ".2f"),
                  f"{paper['baseline_cm']:.2f}", f"{paper['var_cm']:.2f}")
    table.add_row("mean |z| error (mm)", cell("baseline", "mean_abs_z_error_mm", ".2f"),
                  cell("var", "mean_abs_z_error_mm", ".2f"), "-", f"{paper['var_z_mm']:.2f}")
    table.add_row("mean |theta| error (rad)", cell("baseline", "mean_abs_theta_error_rad", ".3f"),
                  cell("var", "mean_abs_theta_error_rad", ".3f"), "-", f"{paper['var_theta_rad']:.3f}")
    table.add_row("not found", cell("baseline", "not_found", "d"), cell("var", "not_found", "d"), "0",
                  str(paper["var_not_found"]))
    table.add_row("on the shirt", cell("baseline", "on_shirt_share", ".0%"), cell("var", "on_shirt_share", ".0%"),
                  "-", "-")
    table.add_row("good (upper centre)", cell("baseline", "good_share", ".0%"), cell("var", "good_share", ".0%"),
                  "-", f"{PAPER_GOOD_SHARE:.0%}")
    table.add_row("error to the true grasp (cm)", cell("baseline", "mean_truth_error_cm", ".2f"),
                  cell("var", "mean_truth_error_cm", ".2f"), "-", "-")
    out.print(table)

    rows = Table(title="Per test trial")
    for column in ("trial", "baseline (cm)", "VAR (cm)", "VAR z (mm)", "VAR theta (rad)"):
        rows.add_column(column, justify="right")
    by_trial: dict[int, dict[str, Any]] = {}
    for row in evaluation.rows:
        by_trial.setdefault(row.trial, {})[row.source] = row
    for trial, sources in sorted(by_trial.items()):
        base, var = sources.get("baseline"), sources.get("var")
        rows.add_row(str(trial), _error(base), _error(var),
                     f"{var.z_error_mm:.2f}" if var is not None and var.found else "-",
                     f"{var.theta_error_rad:.3f}" if var is not None and var.found else "-")
    out.print(rows)
    if evaluation.repeated is not None:
        r = evaluation.repeated
        out.print(f"repeated over {r.splits} random 80/20 splits: baseline {r.baseline_mean_cm:.2f} ± "
                  f"{r.baseline_std_cm:.2f} cm, VAR {r.var_mean_cm:.2f} ± {r.var_std_cm:.2f} cm, "
                  f"VAR/baseline {r.ratio_mean:.2f} ± {r.ratio_std:.2f}, VAR better in {r.var_wins}/{r.splits}")
    if evaluation.skipped:
        out.print("skipped inputs: " + ", ".join(f"{k} {v}" for k, v in sorted(evaluation.skipped.items())))


def _error(row: Any) -> str:
    if row is None:
        return "-"
    return f"{row.error_cm:.2f}" if row.found else "not found"


def plot_errors(evaluation: TeachEvaluation, path: Path) -> None:
    """Bars of baseline and VAR 3D error per test trial."""
    trials = sorted({r.trial for r in evaluation.rows})
    error = {(r.trial, r.source): r.error_cm if r.found else float("nan") for r in evaluation.rows}
    fig, ax = plt.subplots(figsize=(8, 4), dpi=100)
    x = range(len(trials))
    ax.bar([i - 0.2 for i in x], [error.get((t, "baseline"), float("nan")) for t in trials], 0.4, label="baseline")
    ax.bar([i + 0.2 for i in x], [error.get((t, "var"), float("nan")) for t in trials], 0.4, label="VAR")
    ax.set_xticks(list(x), [str(t) for t in trials])
    ax.set_xlabel("test trial")
    ax.set_ylabel("3D error to the user's grasp (cm)")
    ax.set_title(f"Teach: baseline vs VAR ({', '.join(map(str, evaluation.buttons))} button case)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
