"""Docs that run: every command and Python example of the pages below is executed, its shown output checked.

Console blocks: ``$ command`` lines and the output they print (``...`` stands for lines left out); a shown
line must be among the printed lines, whitespace runs made one and numbers masked (the simulation may
change counts and sizes; the Python examples assert the numbers that matter). Pages run in a fresh folder that holds a
link to the goldens (``recordings/``). ``py``/``toml`` blocks are excerpts of the example package and
must still stand in its files.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import typer.main
import yaml

from eventlog.apidoc import render
from eventlog.bus.session import free_endpoint
from eventlog.cli import app

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
EXAMPLE = DOCS / "examples" / "labthermo"
IN_PROCESS = ["quickstart.md", "notebook.md"]
"""Pages whose commands are all ``eventlog`` verbs, run in this process."""
WITH_PLUGIN = "log-your-own-sensor.md"
"""The page run in shells, with the example plugin package installed."""
SHELL_SYNTAX = re.compile(r"[&|;<>`$]")
_FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
_NUMBER = re.compile(r"\d+(\.\d+)?")


def blocks(page: str, *languages: str) -> list[str]:
    """The text of a page's fenced blocks in these languages, in order."""
    return [text for lang, text in _FENCE.findall((DOCS / page).read_text()) if lang in languages]


def commands(block: str) -> list[tuple[str, list[str]]]:
    """(command, lines shown after it) for each ``$ `` line of a console block."""
    steps: list[tuple[str, list[str]]] = []
    for line in block.splitlines():
        if line.startswith("$ "):
            steps.append((line[2:], []))
        elif steps and line.strip():
            steps[-1][1].append(line)
    return steps


def _flat(text: str) -> str:
    """Whitespace runs made one, every number made ``N``: counts and sizes follow the simulation, the shape stays."""
    return _NUMBER.sub("N", " ".join(text.split()))


def check_shown(shown: list[str], printed: str, where: str) -> None:
    printed_lines = {_flat(line) for line in printed.splitlines()}
    for line in shown:
        if line.strip() != "...":
            assert _flat(line) in printed_lines, f"{where}: shown line not printed: {line!r}\n--- printed:\n{printed}"


@pytest.mark.parametrize("page", IN_PROCESS)
def test_page_runs(page: str, cli, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "recordings").symlink_to(REPO / "recordings")
    namespace: dict[str, object] = {}
    for lang, text in _FENCE.findall((DOCS / page).read_text()):
        if lang == "console":
            for command, shown in commands(text):
                args = shlex.split(command)
                assert args[0] == "eventlog" and not SHELL_SYNTAX.search(command), command
                result = cli(*args[1:])
                assert result.code == 0, (command, result.stdout, result.stderr)
                check_shown(shown, result.stdout + result.stderr, f"{page}: {command}")
        elif lang == "python":
            exec(compile(text, f"{page} (python block)", "exec"), namespace)  # noqa: S102  (the docs' own code)


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The example package pip-installed (from a copy, so the source stays clean) into a folder on the path."""
    root = tmp_path_factory.mktemp("labthermo")
    shutil.copytree(EXAMPLE, root / "src")
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                    "--disable-pip-version-check", "--target", str(root / "site"), str(root / "src")],
                   check=True, capture_output=True, timeout=300)
    return {**os.environ, "PYTHONPATH": f"{REPO}{os.pathsep}{root / 'site'}",
            "PATH": f"{root / 'site' / 'bin'}{os.pathsep}{os.environ['PATH']}"}


def test_the_own_sensor_page_runs_with_the_example_plugin_installed(plugin_env: dict[str, str],
                                                                     tmp_path: Path) -> None:
    """Record the plugin's sensor over zenoh, replay through its consumer, diff, view, export, read back."""
    endpoint = free_endpoint()
    for lang, text in _FENCE.findall((DOCS / WITH_PLUGIN).read_text()):
        if lang == "console":
            steps = commands(text.replace("tcp/127.0.0.1:7447", endpoint))
            script = "set -e\n" + "\n".join(command for command, _ in steps) + "\n"
            result = subprocess.run(["bash", "-c", script], capture_output=True, text=True, cwd=tmp_path,
                                    env=plugin_env, timeout=300)
            assert result.returncode == 0, (script, result.stdout, result.stderr)
            check_shown([line for _, shown in steps for line in shown], result.stdout + result.stderr, script)
        elif lang == "python":
            result = subprocess.run([sys.executable, "-c", text], capture_output=True, text=True, cwd=tmp_path,
                                    env=plugin_env, timeout=120)
            assert result.returncode == 0, (text, result.stderr)


def _in_order(excerpt: str, source: str) -> bool:
    """Whether the excerpt's lines (``...`` skipping any) stand in the source in this order."""
    lines = [line.rstrip() for line in source.splitlines()]
    at = 0
    for line in (x.rstrip() for x in excerpt.splitlines()):
        if line == "...":
            continue
        try:
            at = lines.index(line, at) + 1 if line else at
        except ValueError:
            return False
    return True


def test_excerpts_stand_in_the_example_package() -> None:
    sources = [p.read_text() for p in sorted((EXAMPLE / "labthermo").glob("*.py"))]
    excerpts = blocks(WITH_PLUGIN, "py")
    assert excerpts
    for excerpt in excerpts:
        assert any(_in_order(excerpt, source) for source in sources), excerpt
    for excerpt in blocks(WITH_PLUGIN, "toml"):
        assert _in_order(excerpt, (EXAMPLE / "pyproject.toml").read_text()), excerpt


def test_the_ci_workflow_is_valid_and_its_commands_parse() -> None:
    (workflow,) = blocks("ci.md", "yaml")
    jobs = yaml.safe_load(workflow)["jobs"]
    runs = [step["run"] for job in jobs.values() for step in job["steps"] if "run" in step]
    lines = [line.strip().split(" || ")[0] for run in runs for line in run.splitlines()
             if line.strip().startswith("eventlog ")]
    assert {shlex.split(line)[1] for line in lines} == {"replay", "diff"}
    group = typer.main.get_command(app)
    for line in lines:
        args = shlex.split(line)[1:]
        with group.make_context("eventlog", list(args), resilient_parsing=False) as ctx:
            verb = group.get_command(ctx, args[0])
            assert verb is not None, line
            verb.make_context(args[0], args[1:], parent=ctx)  # raises on an unknown option or a bad value


def test_the_api_reference_is_generated_from_the_current_docstrings() -> None:
    assert (DOCS / "api.md").read_text() == render(), "run: python -m eventlog.apidoc > docs/api.md"


def test_the_readme_links_every_page() -> None:
    readme = (REPO / "README.md").read_text()
    for page in [*IN_PROCESS, WITH_PLUGIN, "api.md", "ci.md"]:
        assert f"docs/{page}" in readme, page
