"""The teach experiment over several seeds: pooled test trials with intervals, beside the paper's trials.

Means come with a bootstrap interval over the pooled test trials, rates with a Wilson interval
(``eventlog.experiments.intervals``); each is shown with its per-trial spread and the per-seed
means, and beside the same statistics of the paper's own ten test trials (Tables 1-4).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from rich.table import Table

from eventlog.cli.console import out
from eventlog.experiments.intervals import bootstrap_mean, wilson
from schemas.teach import GraspError, TeachEvaluation

PAPER_TRIALS: dict[int, dict[str, list[float | None]]] = {
    # Teaching grasping points with natural movements, Tables 1-4 (None: "Not found").
    2: {"baseline_cm": [5.58, 8.91, 7.67, 8.02, 10.0, 6.06, 4.59, 7.74, 7.44, 8.46],
        "var_cm": [3.39, 1.85, 3.73, 1.06, 1.53, 0.06, 1.93, 0.00, 5.50, 3.75],
        "var_z_mm": [8.91, -5.60, 1.91, 0.39, -5.30, 4.11, 0.29, 1.34, 4.06, -2.49],
        "var_theta_rad": [-0.11, -0.07, 0.10, 0.20, 0.05, 0.31, 0.09, 0.20, 0.22, 0.24]},
    1: {"baseline_cm": [5.21, 7.31, 9.10, 9.23, 8.93, 8.53, 8.38, 7.93, 11.55, 8.09],
        "var_cm": [6.53, 4.45, 1.21, 1.90, 13.5, 5.18, None, 3.68, 0.67, 3.68],
        "var_z_mm": [2.79, 18.7, 5.47, 13.1, 10.1, 4.71, -5.63, 2.67, -2.83, -2.67],
        "var_theta_rad": [0.01, 0.30, -0.16, -0.21, -0.34, 0.36, 0.14, -0.07, 0.02, -0.08]},
}
PAPER = {
    # The paper's averages as it states them (Sec. 3.4).
    2: {"baseline_cm": 7.44, "var_cm": 2.28, "var_z_mm": 3.44, "var_theta_rad": 0.159, "var_not_found": 0},
    1: {"baseline_cm": 8.42, "var_cm": 4.53, "var_z_mm": 6.86, "var_theta_rad": 0.169, "var_not_found": 1},
}
MEANS = (("baseline_cm", "baseline 3D error (cm)"), ("var_cm", "VAR 3D error (cm)"),
         ("var_z_mm", "VAR |z| error (mm)"), ("var_theta_rad", "VAR |theta| error (rad)"))
ABSOLUTE = {"var_z_mm", "var_theta_rad"}
"""Signed per-trial errors averaged as magnitudes, as the paper's averages are."""
RATES = (("var_worse", "VAR worse than baseline"), ("var_not_found", "VAR not found"))


def _trials(evaluation: TeachEvaluation) -> list[tuple[GraspError | None, GraspError | None]]:
    """(baseline, VAR) rows of each test trial."""
    by_trial: dict[int, dict[str, GraspError]] = {}
    for row in evaluation.rows:
        by_trial.setdefault(row.trial, {})[row.source] = row
    return [(r.get("baseline"), r.get("var")) for _, r in sorted(by_trial.items())]


def _values(pairs: Sequence[tuple[GraspError | None, GraspError | None]]) -> dict[str, list[float | None]]:
    """Per test trial: the paper's four columns (None where the grasp was not found)."""
    def pick(row: GraspError | None, value: float) -> float | None:
        return value if row is not None and row.found else None

    return {"baseline_cm": [pick(b, b.error_cm if b else 0.0) for b, _ in pairs],
            "var_cm": [pick(v, v.error_cm if v else 0.0) for _, v in pairs],
            "var_z_mm": [pick(v, v.z_error_mm if v else 0.0) for _, v in pairs],
            "var_theta_rad": [pick(v, v.theta_error_rad if v else 0.0) for _, v in pairs]}


def _mean_stats(values: Sequence[float | None], absolute: bool) -> dict[str, Any] | None:
    x = [abs(v) if absolute else v for v in values if v is not None]
    interval = bootstrap_mean(x)
    if interval is None:
        return None
    return {"mean": interval.value, "low": interval.low, "high": interval.high, "std": float(np.std(x)),
            "min": min(x), "max": max(x), "n": len(x)}


def _rate(k: int, n: int) -> dict[str, Any] | None:
    interval = wilson(k, n)
    return None if interval is None else {"k": k, "n": n, "rate": interval.value, "low": interval.low,
                                          "high": interval.high}


def _rates(values: dict[str, list[float | None]]) -> dict[str, dict[str, Any] | None]:
    pairs = list(zip(values["baseline_cm"], values["var_cm"], strict=True))
    both = [(b, v) for b, v in pairs if b is not None and v is not None]
    return {"var_worse": _rate(sum(v > b for b, v in both), len(both)),
            "var_not_found": _rate(sum(v is None for _, v in pairs), len(pairs))}


def statistics(values: dict[str, list[float | None]]) -> dict[str, Any]:
    """Means with bootstrap intervals and per-trial spread, and rates with Wilson intervals."""
    stats: dict[str, Any] = {key: _mean_stats(values[key], key in ABSOLUTE) for key, _ in MEANS}
    return stats | _rates(values)


def spread(evaluations: Sequence[TeachEvaluation], buttons: int) -> dict[str, Any]:
    """The pooled statistics of the runs' test trials, the per-seed means, and the paper's."""
    per_seed = [_values(_trials(e)) for e in evaluations]
    pooled = {key: [v for seed in per_seed for v in seed[key]] for key, _ in MEANS}
    seed_stats = [{key: _mean_stats(seed[key], key in ABSOLUTE) for key, _ in MEANS} for seed in per_seed]
    seed_means = {key: [stats["mean"] if (stats := s[key]) else None for s in seed_stats] for key, _ in MEANS}
    return {"simulation": statistics(pooled), "seed_means": seed_means,
            "paper": statistics(PAPER_TRIALS[buttons]), "paper_stated": PAPER[buttons]}


def _mean_cell(stats: dict[str, Any] | None, fmt: str) -> tuple[str, str]:
    if stats is None:
        return "-", "-"
    return (f"{stats['mean']:{fmt}} [{stats['low']:{fmt}}, {stats['high']:{fmt}}]",
            f"{stats['std']:{fmt}} ({stats['min']:{fmt}}-{stats['max']:{fmt}})")


def _rate_cell(stats: dict[str, Any] | None) -> str:
    if stats is None:
        return "-"
    return f"{stats['k']}/{stats['n']} {stats['rate']:.0%} [{stats['low']:.0%}, {stats['high']:.0%}]"


def print_spread(summary: dict[str, Any], seeds: Sequence[int], buttons: int) -> None:
    """The pooled table: simulation mean [95% CI], per-trial std (range), per-seed means, the paper's."""
    sim, paper = summary["simulation"], summary["paper"]
    table = Table(title=f"Teach, {buttons} button(s), seeds {', '.join(map(str, seeds))}: test trials pooled, "
                        f"95% intervals (bootstrap for means, Wilson for rates), the paper's 10 test trials beside")
    for column in ("", "simulation", "per-trial std (range)", "per-seed means", "paper", "paper std (range)"):
        table.add_column(column, justify="left" if not column else "right")
    for key, label in MEANS:
        fmt = ".3f" if key == "var_theta_rad" else ".2f"
        means = ", ".join("-" if m is None else format(m, fmt) for m in summary["seed_means"][key])
        table.add_row(label, *_mean_cell(sim[key], fmt), means, *_mean_cell(paper[key], fmt))
    for key, label in RATES:
        table.add_row(label, _rate_cell(sim[key]), "", "", _rate_cell(paper[key]), "")
    out.print(table)
