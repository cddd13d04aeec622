"""Plugins that go wrong: a schema name clash, an entry point that fails to import, a consumer writing an
undeclared topic. Each is a one-line error naming the plugin; the built-in consumers still run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from schemas import Event, Header, LaserSample
from tests.log_support import START_NS, stream, write_log

REPO = Path(__file__).resolve().parents[1]

CLASH = '''
from schemas import Event


class Fine(Event, kw_only=True):
    __schema__ = "badlab.Fine"
    value: float


class Clash(Event, kw_only=True):
    __schema__ = "eventlog.LeapFrame"
    value: float
'''
ROGUE = '''
from consumers import Consumer
from schemas import LaserSample


class Rogue(Consumer):
    name = "badlab.rogue"
    inputs = ("badlab/in",)
    outputs = {"badlab/out": LaserSample}

    def on_event(self, topic, event):
        return [("badlab/elsewhere", event)]


class Crash(Consumer):
    name = "badlab.crash"
    inputs = ("badlab/crash_in",)
    outputs = {"badlab/crash_out": LaserSample}

    def on_event(self, topic, event):
        return [("badlab/crash_out", event)] if event.header.seq < 1 else [("badlab/crash_out", 1 / 0)]


class Numpy(Consumer):
    name = "badlab.numpy"
    inputs = ("badlab/crash_in",)
    outputs = {"badlab/numpy_out": LaserSample}

    def on_event(self, topic, event):
        import numpy as np
        return [("badlab/numpy_out", LaserSample(header=event.header, pan_rad=0, tilt_rad=0,
                                                 range_m=np.float64(1.0)))]
'''
ENTRY_POINTS = '''[eventlog.schemas]
clash = badlab.clash
missing = badlab.missing

[eventlog.consumers]
rogue = badlab.rogue
'''


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An installed distribution ``badlab 0.2`` (its package and dist-info) in a folder put on the path."""
    root = tmp_path_factory.mktemp("site")
    (root / "badlab").mkdir()
    (root / "badlab" / "__init__.py").write_text("")
    (root / "badlab" / "clash.py").write_text(CLASH)
    (root / "badlab" / "rogue.py").write_text(ROGUE)
    info = root / "badlab-0.2.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: badlab\nVersion: 0.2\n")
    (info / "entry_points.txt").write_text(ENTRY_POINTS)
    return root


def _eventlog(site: Path, cwd: Path, *args: object) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": f"{REPO}{os.pathsep}{site}", "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "eventlog", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=120)


def test_broken_plugins_are_named_and_skipped_and_builtins_still_run(site: Path, tmp_path: Path, cli) -> None:
    recording = write_log(tmp_path / "a.mcap", stream(40, 10_000_000))
    result = _eventlog(site, tmp_path, "replay", recording, "-o", "with.mcap", "--consumers", "laser.drag")
    assert result.returncode == 0, result.stderr
    lines = result.stderr.strip().splitlines()
    assert ("eventlog: plugin badlab 0.2 (eventlog.schemas clash = badlab.clash) skipped: TypeError: schema name "
            "eventlog.LeapFrame is registered twice") in lines
    assert any(line.startswith("eventlog: plugin badlab 0.2 (eventlog.schemas missing = badlab.missing) skipped: "
                               "ModuleNotFoundError") for line in lines)
    cli("replay", recording, "-o", tmp_path / "without.mcap", "--consumers", "laser.drag").ok()
    assert (tmp_path / "with.mcap").read_bytes() == (tmp_path / "without.mcap").read_bytes()


def test_a_clashing_plugin_leaves_no_schema_behind(site: Path, tmp_path: Path) -> None:
    code = ("import eventlog.plugins as p, schemas\np.load_schemas()\n"
            "print(schemas.lookup('badlab.Fine'), schemas.lookup('eventlog.LeapFrame').__module__)")
    env = {**os.environ, "PYTHONPATH": f"{REPO}{os.pathsep}{site}"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    assert result.stdout.split() == ["None", "schemas.sensors"], result.stderr


def test_a_consumer_writing_an_undeclared_topic_is_a_one_line_error_naming_its_plugin(site: Path,
                                                                                    tmp_path: Path) -> None:
    sample = LaserSample(header=Header(seq=0, stamp_ns=5), pan_rad=0, tilt_rad=0, range_m=1)
    recording = write_log(tmp_path / "in.mcap", [("badlab/in", sample)])
    result = _eventlog(site, tmp_path, "replay", recording, "-o", "out.mcap")
    assert result.returncode != 0 and "Traceback" not in result.stderr  # replay reports its failed tasks
    assert ("consumer badlab.rogue wrote LaserSample on undeclared topic badlab/elsewhere (plugin badlab 0.2)"
            in " ".join(result.stderr.split()))
    assert not (tmp_path / "out.mcap").exists()


def test_a_consumer_that_raises_fails_its_task_once_naming_the_consumer_event_and_plugin(site: Path,
                                                                                        tmp_path: Path) -> None:
    """The same events fail a consumer the same way: its task is reported at once, not tried again."""
    samples = [LaserSample(header=Header(seq=i, stamp_ns=5 + i), pan_rad=0, tilt_rad=0, range_m=1) for i in range(3)]
    recording = write_log(tmp_path / "in.mcap", [("badlab/crash_in", s) for s in samples])
    result = _eventlog(site, tmp_path, "replay", recording, "-o", "out.mcap", "--consumers", "badlab.crash")
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert (f"eventlog: {recording} (replay) failed: consumer badlab.crash failed on badlab/crash_in seq 1: "
            "ZeroDivisionError: division by zero (plugin badlab 0.2)") in " ".join(result.stderr.split())
    assert not (tmp_path / "out.mcap").exists()
    result = _eventlog(site, tmp_path, "replay", recording, "-o", "out.mcap", "--consumers", "badlab.numpy")
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert (f"eventlog: {recording} (replay) failed: consumer badlab.numpy wrote an event that cannot be written: "
            "badlab/numpy_out: eventlog.LaserSample does not fit its schema: Encoding objects of type numpy.float64 "
            "is unsupported") in " ".join(result.stderr.split())


class ViewProbe(Event, kw_only=True):
    """An event only a (test) plugin's view hook knows how to draw."""

    __schema__ = "tests.ViewProbe"
    value: float


def test_a_view_hook_draws_its_schema_and_a_failing_one_falls_back_to_text(tmp_path: Path,
                                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    import rerun as rr

    from eventlog import plugins
    from eventlog.view.convert import convert
    from eventlog.view.plugin_views import plugin_handler

    def hook(topic: str, event: ViewProbe) -> list[tuple[str, object]]:
        if event.value < 0:
            raise RuntimeError("negative")
        if event.value == 0:  # not an archetype: rerun would only warn and drop it
            return [("plots/probe/value", event.value)]
        return [("plots/probe/value", rr.Scalars(event.value))]

    monkeypatch.setitem(plugins.VIEWS, ViewProbe.__schema__, hook)
    monkeypatch.setitem(plugins.SCHEMA_ORIGIN, ViewProbe.__schema__, plugins.Plugin("probe", "9"))
    plugin_handler.cache_clear()
    try:
        events = [("lab/probe", ViewProbe(header=Header(seq=i, stamp_ns=i * 1000), value=1.0 - i)) for i in range(4)]
        stats = convert([write_log(tmp_path / "p.mcap", events)], tmp_path / "p.rrd")
    finally:
        plugin_handler.cache_clear()
    assert stats.drawn[ViewProbe.__schema__] == 1 and stats.as_text[ViewProbe.__schema__] == 3
    assert stats.rows.get("plots/probe/value")


def test_run_picks_up_a_plugin_consumer(site: Path, tmp_path: Path) -> None:
    from eventlog.bus.session import free_endpoint

    result = _eventlog(site, tmp_path, "run", "--consumers", "badlab.rogue", "--duration", "0.2",
                       "--listen", free_endpoint())
    assert result.returncode == 0, result.stderr
    assert "running badlab.rogue" in result.stderr and "0 events in" in result.stderr


class LabWrench(Event, kw_only=True):
    """A lab's own sensor event, known to this process only (no plugin installs it)."""

    __schema__ = "tests.LabWrench"
    force_n: float


def test_a_recorder_without_the_plugin_keeps_its_events_with_the_schema_the_publisher_serves(tmp_path: Path) -> None:
    """A lab's sensor recorded on a machine without the lab's package: its events are kept as they came (their
    header checked), with the JSON schema the Publisher announced, and read back typed where the package is."""
    import eventlog
    from eventlog.bus.session import free_endpoint
    from eventlog.files.reader import LogReader

    endpoint, output = free_endpoint(), tmp_path / "lab.mcap"
    recorder = subprocess.Popen([sys.executable, "-m", "eventlog", "record", "-o", str(output), "--listen", endpoint],
                                cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(REPO)}, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    try:
        recorder.stderr.readline()  # listening
        with eventlog.Publisher("eventlog/lab/wrench", LabWrench, connect=[endpoint]) as publisher:
            publisher.wait_for_subscriber()
            for i in range(20):
                publisher.publish(LabWrench(header=publisher.header(START_NS + i * 2_000_000), force_n=i / 4))
            time.sleep(1.5)  # flushed within a second
    finally:
        recorder.send_signal(signal.SIGINT)
        out, err = recorder.communicate(timeout=60)
    assert recorder.returncode == 0, err
    with LogReader(output) as reader:
        (channel,) = [c for c in reader.contents.channels.values() if c.topic == "eventlog/lab/wrench"]
        schema = reader.contents.schemas[channel.schema_id]
        assert (schema.name, schema.encoding) == ("tests.LabWrench", "jsonschema") and b"force_n" in schema.data
    with eventlog.open(output) as log:
        assert [e.force_n for _, e in log.events("eventlog/lab/wrench")] == [i / 4 for i in range(20)]
        assert log.topics["eventlog/lab/wrench"].messages == 20 and "eventlog/_invalid" not in log.topics


def test_an_event_or_consumer_defined_again_where_it_was_replaces_it() -> None:
    """A notebook cell or script run again defines its classes again: they replace the first ones; the same name
    from elsewhere is still refused."""
    from consumers import CONSUMERS
    from schemas import lookup

    source = ('import eventlog\n'
              'class Probe(eventlog.Event, kw_only=True):\n    __schema__ = "tests.Rerun"\n    x: float\n'
              'class Lp(eventlog.Consumer):\n    name = "tests.rerun"\n    inputs = ("a",)\n'
              '    outputs = {"b": Probe}\n    def on_event(self, topic, event):\n        return []\n')
    first: dict = {"__name__": "notebook_cell"}
    again: dict = {"__name__": "notebook_cell"}
    exec(source, first)
    exec(source, again)
    try:
        assert lookup("tests.Rerun") is again["Probe"] and CONSUMERS["tests.rerun"] is again["Lp"]
        with pytest.raises(TypeError, match="schema name tests.Rerun is registered twice"):
            exec(source, {"__name__": "another_module"})
    finally:
        CONSUMERS.pop("tests.rerun", None)
        from schemas._base import SCHEMAS
        SCHEMAS.pop("tests.Rerun", None)
