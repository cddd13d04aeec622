"""``eventlog bench sweep``: batch replay on Dask and on the local process pool, from 1 to N workers.

Tasks per second and the speed-up from one worker to N (N = the cores) on a Dask LocalCluster
and on ``-j N``'s process pool, running the same replay tasks, and each executor's scheduling
overhead: the round-trip time of a task that does nothing.
"""

from __future__ import annotations

import logging
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import Any

from eventlog.files.reader import LogReader
from eventlog.runtime.batch import ReplayTask, run_tasks
from eventlog.runtime.consumer_specs import parse_settings, specs_for
from eventlog.runtime.recording import record_session
from eventlog.runtime.scenarios import ScenarioArgs, scenario_events

RECORDING = ScenarioArgs("teach", seed=1, trials=10)
NOOP_TASKS = 200


def _noop() -> None:
    return None


@contextmanager
def _dask(workers: int) -> Iterator[Executor]:
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1", worker_dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client.get_executor(pure=False)


@contextmanager
def _pool(workers: int) -> Iterator[Executor]:
    with ProcessPoolExecutor(max_workers=workers) as pool:
        yield pool


def _measure(make: Callable[[int], AbstractContextManager[Executor]], workers: int,
             tasks: list[ReplayTask]) -> dict[str, float]:
    with make(workers) as pool:
        for future in [pool.submit(_noop) for _ in range(workers)]:
            future.result()  # workers started and warm before the clock runs
        start = time.perf_counter()
        for _ in range(NOOP_TASKS):
            pool.submit(_noop).result()
        overhead = (time.perf_counter() - start) / NOOP_TASKS
        start = time.perf_counter()
        outcomes = run_tasks(tasks, pool, retries=0)
        seconds = time.perf_counter() - start
    if any(o.result is None for o in outcomes):
        raise RuntimeError(f"bench tasks failed: {[o.error for o in outcomes if o.result is None]}")
    return {"seconds": round(seconds, 3), "tasks_per_s": round(len(tasks) / seconds, 3),
            "overhead_ms_per_task": round(overhead * 1e3, 3)}


def run(tasks_per_worker: int = 2) -> dict[str, Any]:
    """Record one teach session, then time its replay as a sweep on both executors at 1 and N workers."""
    cores = os.cpu_count() or 1
    results: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        recording = Path(tmp) / "teach.mcap"
        record_session(scenario_events(RECORDING), recording, scenario="teach", seed=RECORDING.seed,
                       extra=RECORDING.metadata())
        count = tasks_per_worker * cores
        with LogReader(recording) as reader:
            topics = [c.topic for c in reader.contents.channels.values()]
        tasks = [ReplayTask(recording, Path(tmp) / f"r{i}.mcap",
                            tuple(specs_for(None, parse_settings([f"teach.var.seed={i}"]), topics)), str(i), True)
                 for i in range(count)]
        for name, make in (("dask", _dask), ("pool", _pool)):
            one, many = _measure(make, 1, tasks), _measure(make, cores, tasks)
            results[name] = {"workers_1": one, f"workers_{cores}": many,
                             "speed_up": round(one["seconds"] / many["seconds"], 3)}
    results["dask_vs_pool_at_n"] = round(results["pool"][f"workers_{cores}"]["seconds"] /
                                         results["dask"][f"workers_{cores}"]["seconds"], 3)
    return {"tasks": count, "recording": {"scenario": "teach", "trials": RECORDING.trials}, "cores": cores,
            **results}
