"""Batch replay and sweeps on a real Dask cluster (two worker processes) and on the local pool."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest
from distributed import LocalCluster

from eventlog.files.reader import LogReader
from eventlog.runtime import batch
from eventlog.runtime.batch import ReplayTask, executor, run_tasks
from eventlog.runtime.consumer_specs import parse_settings, specs_for
from eventlog.runtime.replay import ReplayResult, replay_file
from eventlog.runtime.scenarios import ScenarioArgs, record_scenario
from eventlog.runtime.sweep import grid_points, parse_grid, point_name

GOLDEN = Path(__file__).resolve().parents[1] / "recordings" / "teach-2b.mcap"
GRID = "teach.var.seed=0,3"
GOLDEN_START_NS = 1_797_638_400 * 10**9


@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1", scheduler_port=0, worker_dashboard_address=None) as c:
        yield c.scheduler_address


@pytest.fixture(scope="module")
def local_results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    """The golden replayed in this process at each grid point: the reference bytes."""
    out = tmp_path_factory.mktemp("local")
    with LogReader(GOLDEN) as reader:
        topics = [c.topic for c in reader.contents.channels.values()]
    found = {}
    for setting in ("teach.var.seed=0", "teach.var.seed=3"):
        path = out / f"{point_name([setting])}.mcap"
        replay_file(GOLDEN, path, specs_for(None, parse_settings([setting]), topics))
        found[point_name([setting])] = path.read_bytes()
    return found


def test_a_sweep_on_a_dask_cluster_gives_the_bytes_of_local_replays(cli, cluster: str, tmp_path: Path,
                                                                   local_results: dict[str, bytes]) -> None:
    result = cli("sweep", GOLDEN, "--grid", GRID, "-o", tmp_path, "--cluster", cluster).ok()
    assert "2 tasks, 0 failed" in result.flat
    for point, expected in local_results.items():
        assert (tmp_path / point / "teach-2b.results.mcap").read_bytes() == expected
    report = json.loads((tmp_path / "sweep.json").read_text())
    assert [r["point"] for r in report["points"]] == sorted(local_results)
    for row in report["points"]:
        assert row["failed"] == {}
        assert row["metrics"]["var_mean_error_cm"] > 0 and row["metrics"]["baseline_mean_error_cm"] > 0
    assert (tmp_path / "sweep.png").stat().st_size > 10_000


def test_replay_on_the_cluster_and_with_local_jobs_match(cli, cluster: str, tmp_path: Path,
                                                         local_results: dict[str, bytes]) -> None:
    expected = local_results[point_name(["teach.var.seed=0"])]
    cli("replay", GOLDEN, "-o", tmp_path / "cluster.mcap", "--cluster", cluster).ok()
    assert (tmp_path / "cluster.mcap").read_bytes() == expected


def test_a_failed_task_is_tried_again_and_a_lasting_failure_is_reported(monkeypatch: pytest.MonkeyPatch,
                                                                         tmp_path: Path) -> None:
    """Faults injected into the task runner (a worker losing its disk): the retry logic is the executor's
    caller, the same for the pool and the cluster."""
    failures = {"flaky": 1, "broken": 99}
    real = batch.run_task

    def faulty(task: ReplayTask) -> ReplayResult:
        if failures.get(task.label, 0) > 0:
            failures[task.label] -= 1
            raise OSError(f"{task.label}: no space left on device")
        return real(task)

    monkeypatch.setattr(batch, "run_task", faulty)
    specs = tuple(specs_for(["teach.features"], {}, []))
    tasks = [ReplayTask(GOLDEN, tmp_path / f"{label}.mcap", specs, label) for label in ("flaky", "broken", "fine")]
    seen: list[str] = []
    with executor(1, None) as pool:
        outcomes = run_tasks(tasks, pool, retries=2, done=lambda o: seen.append(o.task.label))
    assert sorted(seen) == ["broken", "fine", "flaky"]
    flaky, broken, fine = outcomes
    assert flaky.result is not None and flaky.tries == 2 and (tmp_path / "flaky.mcap").exists()
    assert broken.result is None and broken.tries == 3 and "no space left" in broken.error
    assert fine.result is not None and fine.tries == 1


def test_bad_input_in_a_task_is_a_one_line_error_not_a_retry(cli, cluster: str, tmp_path: Path) -> None:
    (tmp_path / "fake.mcap").write_bytes(GOLDEN.read_bytes()[:-100])  # cut: its summary is gone
    message = cli("replay", tmp_path / "fake.mcap", "-o", tmp_path / "out.mcap", "--cluster", cluster).one_line_error()
    assert "fake.mcap" in message


@pytest.mark.parametrize("args, message", [
    (["--grid", "nodot=1"], "expected consumer.param=value1,value2"),
    (["--grid", "teach.var.seed=1,,2"], "an empty value"),
    (["--grid", "teach.var.seed=1,1"], "given twice"),
    (["--grid", "teach.var.seed=[1"], "not a JSON list"),
    (["--grid", "teach.var.seed=1", "--grid", "teach.var.seed=2"], "twice"),
    (["--grid", "teach.var.seed=-1"], "teach.var"),
    (["--grid", "teach.var.seed=1", "--cluster", "not an address"], "expected a scheduler address"),
    (["--grid", "teach.var.seed=1", "--cluster", "tcp://127.0.0.1:x"], "expected a scheduler address"),
    (["--grid", "teach.var.seed=1,2", "--set", "teach.var.seed=3"], "the grid would override the setting"),
    (["--grid", "teach.var.seed=1", "--consumers", "teach.var,teach.var"], "names teach.var twice"),
    (["--grid", "teach.var.seed=1", "--cluster", "tcp://127.0.0.1:99999"], "a port from 1 to 65535"),
    (["--grid", "teach.var.seed=1", "--cluster", "tcp://127.0.0.1:1"], "cannot reach the Dask scheduler"),
    (["--grid", "teach.var.seed=1", "-j", "0"], "--jobs must be >= 1"),
])
def test_bad_sweeps_are_one_line_errors(cli, tmp_path: Path, args: list[str], message: str) -> None:
    assert message in cli("sweep", GOLDEN, "-o", tmp_path, *args).one_line_error()


def test_the_grid_is_the_product_of_its_lines_and_bounded() -> None:
    lines = [parse_grid("a.b=1,2"), parse_grid('c.d=["x", "y", "z"]')]
    assert grid_points(lines) == [("a.b=1", 'c.d="x"'), ("a.b=1", 'c.d="y"'), ("a.b=1", 'c.d="z"'),
                                  ("a.b=2", 'c.d="x"'), ("a.b=2", 'c.d="y"'), ("a.b=2", 'c.d="z"')]
    with pytest.raises(Exception, match="resource limit"):
        grid_points([parse_grid("a.b=" + ",".join(map(str, range(101)))) for _ in range(1)] +
                    [parse_grid("c.d=" + ",".join(map(str, range(101))))])


def test_a_laser_sweep_with_simulate_runs_the_robots_on_each_settings_commands(cli, tmp_path: Path) -> None:
    """The simulated robots answer each grid point's commands: a grasp region too strict to fit fails."""
    laser = tmp_path / "laser.mcap"
    report = record_scenario(ScenarioArgs("laser", seed=21, objects="BC", start_ns=GOLDEN_START_NS), laser)
    assert not report.producer_error
    cli("sweep", laser, "--grid", "laser.grasp.min_points=20,230", "--simulate", "-o", tmp_path).ok()
    report = json.loads((tmp_path / "sweep.json").read_text())
    lenient, strict = (row["metrics"]["developer_success_rate"] for row in report["points"])
    assert lenient > strict
    for row in report["points"]:
        with LogReader(tmp_path / row["point"] / "laser.results.mcap") as reader:
            provenance = next(m for m in reader.contents.metadata if m.name == "provenance")
            assert provenance.metadata["simulated_robots"]
