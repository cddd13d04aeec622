"""``eventlog view`` on the command line: headless by default, one-line errors with exit code 2."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from eventlog.cli import main
from tests.view_logs import write_session


def eventlog(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the CLI in a fresh process with no display, as CI does."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return subprocess.run([sys.executable, "-c", "from eventlog.cli import main; main()", *args],
                          capture_output=True, text=True, env=env, timeout=120)


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_session(tmp_path_factory.mktemp("cli") / "session.mcap")


def test_headless_view_writes_the_recording_beside_the_input(session: Path) -> None:
    done = eventlog("view", str(session))
    assert done.returncode == 0, done.stderr
    output = session.with_suffix(".rrd")
    assert f"wrote {output}" in done.stdout and RrdReader(output).recordings()


@pytest.mark.parametrize("args, message", [
    (["view", "{missing}"], "no such file"),
    (["view", "{session}", "--topics", "none/*", "-o", "{out}"], "matches --topics none/*"),
    (["view", "{session}", "-o", "{tmp}/no/dir/x.rrd"], "no such directory"),
    (["view", "{session}", "-o", "{out}", "--spawn"], "--spawn: "),
])
def test_bad_input_is_one_line_and_exit_2(session: Path, tmp_path: Path, args: list[str], message: str,
                                          monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    values = {"missing": str(tmp_path / "missing.mcap"), "session": str(session), "out": str(tmp_path / "out.rrd"),
              "tmp": str(tmp_path)}
    monkeypatch.setattr(sys, "argv", ["eventlog", *(a.format(**values) for a in args)])
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(SystemExit) as exit_:
        main()
    stderr = capsys.readouterr().err
    assert exit_.value.code == 2
    assert stderr.startswith("eventlog: ") and message in stderr and stderr.count("\n") == 1
