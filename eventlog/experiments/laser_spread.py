"""The laser experiment over several seeds: per-object success pooled with Wilson intervals, beside the paper.

The developer (ideal user) has one trial per object a seed, of one or more attempts (trial and error; the
failures count the failed attempts); the simulated users one attempt each a seed.
Every rate is shown as successes/trials with its 95% Wilson interval, and so are the paper's (its
developer once per object, its eight test subjects per object, Sec. 4.2 and 4.3.2).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

from rich.table import Table

from consumers.laser.evaluation import PAPER_DEVELOPER, PAPER_SUBJECTS, PAPER_SUBJECTS_RATE
from eventlog.cli.console import out
from eventlog.experiments.intervals import wilson
from schemas.laser import LaserEvaluation

PAPER_SUBJECT_COUNT = 8
"""Test subjects in the paper (Sec. 4.3.1), each dragging every object of ``PAPER_SUBJECTS`` once."""


def rate(k: int, n: int) -> dict[str, Any] | None:
    """k of n with the rate and its Wilson interval (None without trials)."""
    interval = wilson(k, n)
    return None if interval is None else {"k": k, "n": n, "rate": interval.value, "low": interval.low,
                                          "high": interval.high}


def paper_developer(objects: Sequence[str]) -> dict[str, Any] | None:
    """The paper's developer over those of ``objects`` it reports (Sec. 4.2: every one but L), as ``rate``."""
    chosen = [o for o in objects if o in PAPER_DEVELOPER]
    return rate(sum(round(PAPER_DEVELOPER[o]) for o in chosen), len(chosen))


def paper_subjects(objects: Sequence[str]) -> dict[str, Any] | None:
    """The paper's subjects over those of ``objects`` they dragged, as ``rate``: the reported 78.1% of 48 for all
    six (Sec. 4.3.2), else their per-object eighths summed; None when they dragged none of them."""
    chosen = [o for o in objects if o in PAPER_SUBJECTS]
    if set(chosen) == set(PAPER_SUBJECTS):
        return rate(round(PAPER_SUBJECTS_RATE * PAPER_SUBJECT_COUNT * len(chosen)), PAPER_SUBJECT_COUNT * len(chosen))
    return rate(sum(round(PAPER_SUBJECTS[o] * PAPER_SUBJECT_COUNT) for o in chosen),
                PAPER_SUBJECT_COUNT * len(chosen))


def paper_subjects_rate(objects: Sequence[str]) -> float | None:
    """The paper's subjects' rate over those of ``objects`` they dragged: the 78.1% it reports for all six (its
    k of 48, ``paper_subjects``, rounds to 77.1%), else their per-object eighths'; None when none is here."""
    figure = paper_subjects(objects)
    if figure is None:
        return None
    return PAPER_SUBJECTS_RATE if set(PAPER_SUBJECTS) <= set(objects) else figure["rate"]


def paper_objects_label(objects: Sequence[str]) -> str:
    """How a summary names the paper's subjects' objects among ``objects``."""
    count = sum(o in PAPER_SUBJECTS for o in objects)
    return "on the paper's six objects" if count == len(PAPER_SUBJECTS) else \
        f"on the paper's objects here ({count} of {len(PAPER_SUBJECTS)})"


def _pooled(evaluations: Sequence[LaserEvaluation]) -> dict[str, dict[str, Any]]:
    """Per object: successes, trials and failure kinds summed over the runs."""
    pooled: dict[str, dict[str, Any]] = {}
    for evaluation in evaluations:
        for o in evaluation.objects:
            entry = pooled.setdefault(o.object_id, {"k": 0, "n": 0, "attempts": 0, "failures": Counter()})
            entry["k"] += o.successes
            entry["n"] += o.trials
            entry["attempts"] += o.attempts or o.trials
            entry["failures"].update(o.failures)
    return pooled


def spread(runs: Sequence[dict[str, LaserEvaluation]]) -> dict[str, Any]:
    """Per object and overall, for the developer and the simulated users, beside the paper's."""
    result: dict[str, Any] = {"objects": {}}
    populations = {p: _pooled([r[p] for r in runs if p in r]) for p in ("developer", "subjects")}
    for object_id in populations["developer"]:
        dev, users = populations["developer"][object_id], populations["subjects"].get(object_id)
        paper_users = PAPER_SUBJECTS.get(object_id)
        result["objects"][object_id] = {
            "developer": rate(dev["k"], dev["n"]), "developer_attempts": dev["attempts"],
            "developer_failures": dict(dev["failures"]),
            "users": None if users is None else rate(users["k"], users["n"]),
            "users_failures": {} if users is None else dict(users["failures"]),
            "paper_developer": PAPER_DEVELOPER.get(object_id),
            "paper_users": None if paper_users is None else rate(round(paper_users * PAPER_SUBJECT_COUNT),
                                                                 PAPER_SUBJECT_COUNT),
        }
    for population, pooled in populations.items():
        result[population] = rate(sum(e["k"] for e in pooled.values()), sum(e["n"] for e in pooled.values()))
    on_paper = [e for o, e in populations["subjects"].items() if o in PAPER_SUBJECTS]
    result["subjects_on_paper_objects"] = rate(sum(e["k"] for e in on_paper), sum(e["n"] for e in on_paper))
    objects = list(populations["developer"])
    result["paper_developer"] = paper_developer(objects)
    result["paper_subjects"] = paper_subjects(objects)
    return result


def rate_text(stats: dict[str, Any] | None) -> str:
    """``k/n rate [low, high]``, or "-"."""
    if stats is None:
        return "-"
    return f"{stats['k']}/{stats['n']} {stats['rate']:.0%} [{stats['low']:.0%}, {stats['high']:.0%}]"


def print_spread(summary: dict[str, Any], seeds: Sequence[int]) -> None:
    """The per-object table with intervals, and the overall rates."""
    table = Table(title=f"Laser one-drag over seeds {', '.join(map(str, seeds))}: successes/trials with 95% "
                        f"Wilson intervals, beside Shintani et al. 2021 (Sec. 4.2, 4.3.2)")
    for column in ("object", "developer", "paper developer", "users", "paper users", "failures"):
        table.add_column(column, justify="left" if column in ("object", "failures") else "right")
    for object_id, o in summary["objects"].items():
        failures = [f"dev {k} x{n}" for k, n in o["developer_failures"].items()]
        failures += [f"{k} x{n}" for k, n in o["users_failures"].items()]
        paper_dev = o["paper_developer"]
        attempts = f" in {o['developer_attempts']} attempts" if o["developer_attempts"] > o["developer"]["n"] else ""
        table.add_row(object_id, rate_text(o["developer"]) + attempts,
                      "-" if paper_dev is None else ("grasped" if paper_dev == 1.0 else "failed"),
                      rate_text(o["users"]), rate_text(o["paper_users"]), "; ".join(failures))
    out.print(table)
    out.print(f"developer: {rate_text(summary['developer'])} (paper {rate_text(summary['paper_developer'])}); "
              f"simulated users: {rate_text(summary['subjects'])}, {paper_objects_label(list(summary['objects']))} "
              f"{rate_text(summary['subjects_on_paper_objects'])} (paper {rate_text(summary['paper_subjects'])})")
