"""Where a batch's tasks run: threads over the local cores, or a Dask cluster's workers.

:class:`Executor` maps a task function (``training.train``, ``execute.execute``) over tasks
and yields each one's record as it finishes, every task under the batch's
:class:`~thesis_lib.batch.lease.Lease`. Stopping (a signal, Ctrl-C, an error) starts nothing
more; what already runs stops itself once its lease ends.

On a cluster, each task's key carries the batch's own id: two batches sharing a scheduler
(and a store) never share a task, so neither depends on the other's lease or gets the other's
result. The cluster is watched while tasks are out: when no worker has been there for
``patience`` seconds (the runner's ``--connect-timeout``), the tasks not yet finished are
failed with :class:`WorkersLost`, which names the cause and the command that resumes the
batch; a worker that joins before then takes them up (Dask reschedules them), and a training
run goes on from its latest part.
"""

from __future__ import annotations

import contextlib
import functools
import os
import shlex
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import as_completed as futures_completed
from dataclasses import dataclass
from typing import Any

from thesis_lib.batch import lease
from thesis_lib.batch.cluster import CONNECT_TIMEOUT_S, worker_count
from thesis_lib.batch.execute import execute, terminate_children

#: Seconds between two looks at the cluster while its tasks run.
WATCH_S = 1.0


class WorkersLost(RuntimeError):
    """No Dask worker was there for the batch's patience: its unfinished tasks fail."""


def resume_command() -> str:
    """The command that runs this batch again, for a message that says how to resume: the
    ``python -m thesis_lib.run ...`` line it was started with, in backticks, when it was."""
    argv0 = sys.argv[0] if sys.argv else ""
    if argv0.endswith(os.path.join("thesis_lib", "run.py")):
        return f"`{shlex.join(['python', '-m', 'thesis_lib.run', *sys.argv[1:]])}`"
    return "the same `python -m thesis_lib.run` command"


def pooled(fn: Any, tasks: list[Any], jobs: int, prefix: str = "") -> Iterator[dict[str, Any]]:
    """``fn`` of each task over ``jobs`` threads (each task runs a process of its own),
    results as they finish; a signal, Ctrl-C or a failure stops the rest and starts nothing."""
    pool = ThreadPoolExecutor(max_workers=jobs, thread_name_prefix=prefix)
    futures = [pool.submit(fn, t) for t in tasks]
    try:
        for f in futures_completed(futures):
            yield f.result()
    except BaseException:
        for f in futures:
            f.cancel()
        terminate_children()
        raise
    finally:
        pool.shutdown(wait=True)


def on_cluster(tasks: list[Any], client: Any, held: lease.Lease, fn: Any = execute,
               keys: list[str] | None = None, on_error: Callable[..., Any] | None = None,
               patience: float = CONNECT_TIMEOUT_S) -> Iterator[dict[str, Any]]:
    """``fn`` of each task on the cluster, results as they finish (module docstring: keys,
    lost workers). A task that never ran (lost, not importable there, or no worker for
    ``patience`` seconds) yields ``on_error(task, error)``, or raises without it. Stopping
    cancels what has not finished."""
    keys = [f"{k}-{held.token[:8]}" for k in
            (keys or [f"nb-{t.artefact}-{t.cache_key}" for t in tasks])]
    futures = client.map(fn, tasks, pure=False, key=keys, lease=held)
    pending = {f.key: (f, t) for f, t in zip(futures, tasks, strict=True)}
    ready = threading.Event()
    for f in futures:
        f.add_done_callback(lambda _: ready.set())
    alone_since: float | None = None
    try:
        while pending:
            ready.wait(WATCH_S)
            ready.clear()
            for key in [k for k, (f, _) in pending.items() if f.done()]:
                f, task = pending.pop(key)
                try:
                    yield f.result()
                except Exception as e:  # the task never ran: lost, or not importable there
                    if on_error is None:
                        raise
                    yield on_error(task, e)
            if not pending:
                break
            if worker_count(client) > 0:
                alone_since = None
                continue
            alone_since = alone_since or time.monotonic()
            if time.monotonic() - alone_since < patience:
                continue
            address = getattr(client.scheduler, "address", "the scheduler")
            error = WorkersLost(
                f"no Dask worker at {address} for {patience:g} s (--connect-timeout): every "
                f"worker was lost (stopped, killed, or its machine gone) before this task "
                f"finished. Start workers (`dask worker {address}`) and run "
                f"{resume_command()} again to resume: what finished is kept, and an "
                f"unfinished training run goes on from its latest part")
            if on_error is None:
                raise error
            for key in list(pending):
                yield on_error(pending.pop(key)[1], error)
    finally:
        with contextlib.suppress(Exception):
            client.cancel([f for f in futures if not f.done()])


@dataclass
class Executor:
    """Where the batch's tasks run: ``jobs`` local processes, or a Dask cluster's workers
    (``client``), each task under the batch's lease; ``patience``: seconds a cluster may have
    no worker before its unfinished tasks fail."""

    jobs: int
    held: lease.Lease
    scheduler: str | None = None
    client: Any = None
    patience: float = CONNECT_TIMEOUT_S

    def map(self, fn: Any, tasks: list[Any], keys: list[str] | None = None,
            on_error: Any = None, prefix: str = "") -> Iterator[dict[str, Any]]:
        if self.client is not None:
            return on_cluster(tasks, self.client, self.held, fn, keys, on_error,
                              self.patience)
        return pooled(functools.partial(fn, lease=self.held), tasks, self.jobs, prefix)

    @property
    def name(self) -> str:
        return self.scheduler or f"local x{self.jobs}"
