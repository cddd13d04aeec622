"""The shell starts light: the log reader and ``eventlog info`` import neither pybullet nor zenoh (nor the
simulation, the consumers or the viewer); verbs import their implementations lazily, and pybullet still
loads without its banner whichever verb imports it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.log_support import stream, write_log

HEAVY = ["consumers", "cv2", "producers", "pybullet", "rerun", "scipy", "zenoh"]
REPORT = f"import json, sys; print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))))"


def _loaded(code: str, tmp_path: Path) -> list[str]:
    run = subprocess.run([sys.executable, "-c", f"{code}\n{REPORT}"], capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_the_log_reader_imports_no_simulation_and_no_bus(tmp_path: Path) -> None:
    assert _loaded("import eventlog.files.reader, eventlog.files.info", tmp_path) == []


def test_the_cli_imports_no_verb_implementation(tmp_path: Path) -> None:
    assert _loaded("import eventlog.cli", tmp_path) == []


@pytest.mark.parametrize("args", [["info"], ["info", "--json"]])
def test_info_runs_without_the_simulation_or_the_bus(tmp_path: Path, args: list[str]) -> None:
    log = tmp_path / "log.mcap"
    write_log(log, stream(20, 10_000_000))
    code = (f"import sys\nfrom eventlog.cli import main\nsys.argv = ['eventlog', *{args!r}, {str(log)!r}]\n"
            "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n")
    assert _loaded(code, tmp_path) == []


def test_pybullet_loads_quietly_under_the_cli(tmp_path: Path) -> None:
    code = "import eventlog.cli\nimport pybullet\nassert pybullet.connect\n"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert (run.returncode, run.stdout, run.stderr) == (0, "", "")
