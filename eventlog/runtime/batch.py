"""Batch replay: one task per (recording, setting), on a local process pool or a Dask cluster.

The same code runs both: a task is a picklable ``ReplayTask`` and the runner is a
``concurrent.futures.Executor``, either a ``ProcessPoolExecutor`` (``-j N``) or a Dask client's
executor (``--cluster tcp://scheduler:8786``). Dask was chosen over Ray because its distributed
scheduler is a plain Python package that starts a cluster from the command line
(``dask scheduler``/``dask worker``) on any host with SSH or a job queue, with no object store or
extra daemons, and its client exposes the standard Executor interface, so local and cluster runs
share every line past the choice of executor.

Each task writes one results file with the same bytes a local ``eventlog replay`` writes (replay
runs BLAS on one thread, so a worker's core count cannot change a float). A failed task is
tried again up to ``retries`` times and, if it still fails, reported; none is silently missing. Bad
input (an ``EventlogError``, such as a payload that does not match its schema) is not retried: it
ends the run with its one-line error. Nor is a consumer that raised (``ConsumerFailed``): the same
events fail it the same way, so its task is reported failed at once, naming the consumer and event.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import ParamSpec, TypeVar

from eventlog import plugins
from eventlog.errors import EventlogError
from eventlog.files.output import refuse_inputs
from eventlog.files.storage import local_input, local_output
from eventlog.runtime.consumer_specs import ConsumerFailed, ConsumerSpec
from eventlog.runtime.replay import ReplayResult, replay_file

P = ParamSpec("P")
T = TypeVar("T")

RETRIES = 2
"""Further tries of a failed task before it is reported as failed."""

CONNECT_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ws|wss)://(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+)(?::(?P<port>\d{1,5}))?"
                      r"|inproc://\S+|[A-Za-z0-9_.-]+:(?P<bare>\d{1,5}))$")


@dataclass(frozen=True)
class ReplayTask:
    """Replay ``input`` through ``specs`` into ``output``; ``label`` names its setting in reports."""

    input: str | Path
    """A path, or an fsspec URL fetched by the worker."""
    output: str | Path
    """A path, or an fsspec URL the worker uploads the results to once written."""
    specs: tuple[ConsumerSpec, ...]
    label: str = ""
    force: bool = False
    simulate: bool = False
    """Run the simulated robots on the new commands (``replay --simulate``)."""


@dataclass(frozen=True)
class TaskOutcome:
    """A task's result, or the error of its last try; ``tries`` counts every attempt."""

    task: ReplayTask
    result: ReplayResult | None
    error: str
    tries: int


def run_task(task: ReplayTask) -> ReplayResult:
    """Run one task, in whichever process the executor chose (URLs fetched and uploaded there)."""
    refuse_inputs(task.output, [task.input])  # a remote input is copied first: compare the URLs themselves
    with local_input(task.input) as source, local_output(task.output, force=task.force) as target:
        result = replay_file(source, target, task.specs, force=task.force, simulate=task.simulate)
    return dataclasses.replace(result, input=str(task.input), output=str(task.output))


def check_address(address: str) -> str:
    """A Dask scheduler address (``tcp://host:8786``, ``host:8786``), or a one-line error."""
    match = _ADDRESS.match(address)
    port = match and (match["port"] or match["bare"])
    if not match or (port and not 0 < int(port) < 65536):
        raise EventlogError(f"--cluster {address!r}: expected a scheduler address such as tcp://host:8786 "
                            "(a port from 1 to 65535)")
    return address


class InlineExecutor(Executor):
    """Runs each task at once in this process: ``-j 1`` with no pool to start."""

    def submit(self, fn: Callable[P, T], /, *args: P.args, **kwargs: P.kwargs) -> Future[T]:
        future: Future[T] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as e:
            future.set_exception(e)
        return future


@contextmanager
def executor(jobs: int, cluster: str | None) -> Iterator[Executor]:
    """This process (one job), a pool of ``jobs`` processes, or the executor of the Dask cluster at ``cluster``."""
    if cluster is None and jobs <= 1:
        yield InlineExecutor()
        return
    if cluster is None:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            yield pool
        return
    from distributed import Client

    try:
        client = Client(check_address(cluster), timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as e:
        raise EventlogError(f"--cluster {cluster}: cannot reach the Dask scheduler ({e})") from None
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()


def run_tasks(tasks: Sequence[ReplayTask], pool: Executor, *, retries: int = RETRIES,
              done: Callable[[TaskOutcome], None] | None = None) -> list[TaskOutcome]:
    """Run every task on ``pool``, trying a failed one again up to ``retries`` times; outcomes in task order."""
    tries = [1] * len(tasks)
    outcomes: list[TaskOutcome | None] = [None] * len(tasks)
    pending: dict[Future[ReplayResult], int] = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
    while pending:
        finished, _ = wait(list(pending), return_when=FIRST_COMPLETED)
        for future in finished:
            i = pending.pop(future)
            try:
                outcome = TaskOutcome(tasks[i], future.result(), "", tries[i])
            except EventlogError:
                raise  # bad input fails the same way every time: a one-line error, not a retry
            except ConsumerFailed as e:  # so does a consumer on the same events: reported, not tried again
                outcome = TaskOutcome(tasks[i], None, f"{e}{plugins.origin_note(e.consumer)}", tries[i])
            except Exception as e:  # any other failure (a lost worker, a full disk) is tried again, then reported
                if tries[i] <= retries:
                    tries[i] += 1
                    pending[pool.submit(run_task, tasks[i])] = i
                    continue
                outcome = TaskOutcome(tasks[i], None, _one_line(e), tries[i])
            outcomes[i] = outcome
            if done is not None:
                done(outcome)
    return [o for o in outcomes if o is not None]


def _one_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__
