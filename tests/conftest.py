"""Shared fixtures: zenoh peers on free loopback ports, and the ``eventlog`` command run in-process."""

from __future__ import annotations

import functools
import signal
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
import typer.main
import zenoh

from eventlog.bus.session import free_endpoint, open_session
from eventlog.cli import app, main

_command_of = functools.cache(typer.main.get_command)
"""typer rebuilds the click command tree of the whole app (~25 ms) on every call; it depends only on the
app, so the tests build it once."""


@pytest.fixture
def endpoint() -> str:
    """A TCP endpoint on a free loopback port."""
    return free_endpoint()


@pytest.fixture
def bus(endpoint: str) -> Iterator[tuple[zenoh.Session, zenoh.Session]]:
    """Two connected zenoh peers (multicast off): one listening on ``endpoint``, one connected to it."""
    listener = open_session([endpoint])
    connector = open_session([], [endpoint])
    yield listener, connector
    connector.close()
    listener.close()


@dataclass(frozen=True)
class CliResult:
    """How one ``eventlog`` command ended: exit code and what it printed."""

    code: int
    stdout: str
    stderr: str

    @property
    def flat(self) -> str:
        """stdout with every run of whitespace (rich's line wrapping) made one space."""
        return " ".join(self.stdout.split())

    def ok(self) -> CliResult:
        """Check the command succeeded without a traceback; return it."""
        assert self.code == 0 and "Traceback" not in self.stdout + self.stderr, (self.code, self.stdout, self.stderr)
        return self

    def one_line_error(self, code: int = 2) -> str:
        """Check the command failed with ``code`` and one ``eventlog: ...`` line, no traceback; return it."""
        assert self.code == code, (self.code, self.stdout, self.stderr)
        assert "Traceback" not in self.stdout + self.stderr, self.stderr
        lines = self.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("eventlog: "), self.stderr
        return lines[0]


@pytest.fixture(scope="session")
def model() -> bytes:
    """A lapel model trained on synthetic teach trials, shared by the teach tests."""
    from tests.test_teach_chain import train_model

    return train_model()


@pytest.fixture(scope="session")
def verbs() -> frozenset[str]:
    """The commands and command groups registered in ``eventlog.cli.app`` now."""
    return frozenset(_command_of(app).commands)


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> Callable[..., CliResult]:
    """Run ``eventlog ARGS...`` through its real entry point in this process (signal handlers restored)."""
    monkeypatch.setattr(typer.main, "get_command", _command_of)

    def run(*args: str | Path) -> CliResult:
        capsys.readouterr()
        monkeypatch.setattr(sys, "argv", ["eventlog", *map(str, args)])
        handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            main()
            code = 0
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else int(e.code is not None)
        finally:
            for s, handler in handlers.items():
                signal.signal(s, handler)
        captured = capsys.readouterr()
        return CliResult(code, captured.out, captured.err)

    return run
