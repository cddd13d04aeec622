"""``python -m eventlog.bench.peak_memory REPORT eventlog ARGS...``: run one ``eventlog`` command in this process and
write its peak resident memory (kB, the kernel's VmHWM of this process image) to REPORT when it exits.

A child's ``ru_maxrss`` is no use here: Linux carries the parent's peak over the child's ``exec``, so a bench that
has recorded a large session would see its own memory as the replay's.
"""

from __future__ import annotations

import atexit
import sys
from pathlib import Path


def peak_kb() -> int:
    """VmHWM of this process (kB): the peak resident set since this image started."""
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmHWM:"))


def run(report: Path, args: list[str]) -> None:
    """Run ``eventlog args`` here, writing the peak to ``report`` at exit, whatever its outcome."""
    atexit.register(lambda: report.write_text(f"{peak_kb()}\n"))
    sys.argv = ["eventlog", *args]
    from eventlog.cli import main

    main()


if __name__ == "__main__":
    run(Path(sys.argv[1]), sys.argv[3:] if sys.argv[2:3] == ["eventlog"] else sys.argv[2:])
