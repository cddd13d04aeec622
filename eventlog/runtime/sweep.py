"""Parameter sweeps: every recording replayed at every point of a grid of consumer settings.

``--grid laser.grasp.min_points=20,40,80 --grid laser.grasp.inlier_m=0.004,0.008`` is the
cartesian product of its lines; each point writes ``DIR/<point>/<recording>.results.mcap`` and
the summary reads each results file's evaluation back into one table (JSON and a plot).
"""

from __future__ import annotations

import itertools
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from eventlog.errors import EventlogError
from eventlog.files.reader import LogReader
from eventlog.files.storage import name_of
from eventlog.runtime.batch import TaskOutcome
from schemas import topics
from schemas.laser import LaserEvaluation
from schemas.teach import TEACH_EVALUATION, TeachEvaluation

MAX_POINTS = 10_000
"""Bound on the grid's size: a resource limit, so a typo cannot queue millions of replays."""


@dataclass(frozen=True)
class GridLine:
    """One ``--grid NAME.PARAM=V1,V2,...`` option: a setting and the values it takes."""

    key: str
    values: tuple[str, ...]


def parse_grid(text: str) -> GridLine:
    """``laser.grasp.min_points=20,40,80`` (or a JSON list after ``=``) -> its key and value texts."""
    key, eq, values = text.partition("=")
    key = key.strip()
    if not eq or "." not in key or key.startswith(".") or key.endswith("."):
        raise EventlogError(f"--grid {text!r}: expected consumer.param=value1,value2,...")
    if values.lstrip().startswith("["):
        try:
            items = msgspec.json.decode(values.encode())
        except msgspec.DecodeError:
            raise EventlogError(f"--grid {text!r}: the values are not a JSON list") from None
        if not isinstance(items, list):
            raise EventlogError(f"--grid {text!r}: the values are not a JSON list")
        parts = [msgspec.json.encode(v).decode() for v in items]
    else:
        parts = [v.strip() for v in values.split(",")]
    if not parts or any(not p for p in parts):
        raise EventlogError(f"--grid {text!r}: an empty value")
    if len(set(parts)) != len(parts):
        raise EventlogError(f"--grid {text!r}: a value is given twice")
    return GridLine(key, tuple(parts))


def grid_points(lines: Sequence[GridLine]) -> list[tuple[str, ...]]:
    """Every combination of the lines' values, as ``--set`` strings; one line per key."""
    keys = [line.key for line in lines]
    if len(set(keys)) != len(keys):
        raise EventlogError(f"--grid names {_first_repeat(keys)} twice; give its values on one line")
    size = 1
    for line in lines:
        size *= len(line.values)
        if size > MAX_POINTS:
            raise EventlogError(f"the grid has more than {MAX_POINTS} points (a resource limit); sweep in parts")
    return [tuple(f"{line.key}={v}" for line, v in zip(lines, combo))
            for combo in itertools.product(*(line.values for line in lines))]


def point_name(settings: Sequence[str]) -> str:
    """A directory name for one grid point: ``laser.grasp.min_points-20``, safe on every filesystem."""
    return "_".join(re.sub(r"[^A-Za-z0-9._+-]+", "-", s.replace("=", "-")).strip("-") for s in settings) or "default"


def evaluation_metrics(results: str | Path) -> dict[str, float]:
    """The headline figures of a results file's evaluations: success rates, mean errors per grasp source."""
    metrics: dict[str, float] = {}
    with LogReader(results) as reader:
        for _, event in reader.events([topics.LASER_EVALUATION, TEACH_EVALUATION]):
            if isinstance(event, LaserEvaluation):
                metrics[f"{event.population}_success_rate"] = event.rate
            elif isinstance(event, TeachEvaluation):
                for summary in event.summaries:
                    if summary.mean_error_cm is not None:
                        metrics[f"{summary.source}_mean_error_cm"] = summary.mean_error_cm
    return metrics


def summary(points: Sequence[tuple[str, ...]], outcomes: Sequence[TaskOutcome]) -> dict[str, Any]:
    """One row per grid point: its settings, the recordings done and failed, each metric's mean over recordings."""
    rows = []
    for point in points:
        label = point_name(point)
        mine = [o for o in outcomes if o.task.label == label]
        per_recording = {name_of(o.task.input): evaluation_metrics(o.task.output) for o in mine if o.result}
        names = sorted({k for m in per_recording.values() for k in m})
        means = {k: sum(m[k] for m in per_recording.values() if k in m) /
                 sum(1 for m in per_recording.values() if k in m) for k in names}
        failed = {name_of(o.task.input): {"error": o.error, "tries": o.tries} for o in mine if not o.result}
        rows.append({"point": label, "settings": list(point), "metrics": means, "recordings": per_recording,
                     "failed": failed})
    return {"points": rows, "tasks": len(outcomes), "failed": sum(1 for o in outcomes if not o.result)}


def write_summary(report: dict[str, Any], directory: Path) -> tuple[Path, Path]:
    """``sweep.json`` and ``sweep.png`` (each metric across the grid points) in ``directory``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    json_path, png_path = directory / "sweep.json", directory / "sweep.png"
    json_path.write_text(json.dumps(report, indent=2, sort_keys=True) + "\n")
    rows = report["points"]
    metrics = sorted({k for r in rows for k in r["metrics"]})
    fig, axes = plt.subplots(max(1, len(metrics)), 1, figsize=(8, 2.2 * max(1, len(metrics))), squeeze=False)
    for ax, metric in zip(axes[:, 0], metrics or [""]):
        ax.plot(range(len(rows)), [r["metrics"].get(metric, float("nan")) for r in rows], "o-")
        ax.set_ylabel(metric.replace("_", " "), fontsize=8)
        ax.set_xticks(range(len(rows)), [r["point"] for r in rows], rotation=20, ha="right", fontsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle("eventlog sweep: each grid point's evaluation, mean over recordings")
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)
    plt.close(fig)
    return json_path, png_path


def _first_repeat(keys: Sequence[str]) -> str:
    return next(k for i, k in enumerate(keys) if k in keys[:i])
