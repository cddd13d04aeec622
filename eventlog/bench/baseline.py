"""``eventlog bench X --baseline FILE.json``: the previous landing's figures beside today's (issue 18.5).

Every number of the baseline report that today's report also has (at the same place, outside the machine and
versions) is listed with today's value and their ratio, so a regression shows in one run.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from eventlog.errors import EventlogError

SKIPPED = ("machine", "versions", "baseline")
"""Top-level sections that are not figures."""


def read_baseline(path: Path | None, bench: str) -> dict[str, Any] | None:
    """The report of ``bench`` in ``path`` (a previous ``eventlog bench`` output), or None without a path."""
    if path is None:
        return None
    try:
        report = json.loads(Path(path).read_text())
    except OSError as e:
        raise EventlogError(f"--baseline {path}: {e.strerror or e}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise EventlogError(f"--baseline {path}: not JSON ({e})") from None
    if not isinstance(report, dict) or "bench" not in report:
        raise EventlogError(f"--baseline {path}: not an eventlog bench report")
    if report["bench"] != bench:
        raise EventlogError(f"--baseline {path}: a report of bench {report['bench']!r}, not {bench!r}")
    return report


def figures(report: dict[str, Any], prefix: str = "") -> dict[str, float]:
    """Every finite number of a report (booleans aside) by its dotted path."""
    found: dict[str, float] = {}
    for key, value in report.items():
        if not prefix and key in SKIPPED:
            continue
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            found |= figures(value, f"{path}.")
        elif isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
            found[path] = value
    return found


def beside(now: dict[str, Any], before: dict[str, Any]) -> dict[str, dict[str, float | None]]:
    """Each figure both reports have: the baseline's, today's, and today's over the baseline's (None at 0)."""
    old, new = figures(before), figures(now)
    return {path: {"baseline": old[path], "now": new[path],
                   "ratio": round(new[path] / old[path], 3) if old[path] else None}
            for path in new if path in old}
