"""The training stage: every declared run a batch needs, trained as a task of its own.

:func:`train` runs in an executor thread (the local pool) or on a Dask worker. It starts a
fresh Python process for the run (one torch thread, its progress in the run's
``<stem>_progress.json``), waits for it and returns the run's record for the manifest: status,
seconds of wall time and of the child's CPU (user + system: what a run costs on one core,
whatever else shared the machine), the worker and host, the step a resumed run started
from, and the error of a failed one. The child dies with its parent (``PR_SET_PDEATHSIG``),
so a killed worker never leaves a run training unseen; its lock goes with it, and the run's
latest part is there for whichever worker takes the task next.
"""

from __future__ import annotations

import json
import os
import pickle
import resource
import socket
import sys
import threading
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from thesis_lib.batch.execute import Stopped, gone, run_child
from thesis_lib.batch.lease import Lease
from thesis_lib.foundation.outputs import atomic_write, write_json
from thesis_lib.foundation.paths import TORCH_THREADS_ENV
from thesis_lib.foundation.progress import PROGRESS_ENV
from thesis_lib.foundation.training_runs import TrainingRun

#: What the child leaves beside the run: its task, its result and (while running) its log.
TASK, RESULT, LOG = "_task.pkl", "_result.json", "_train.log"


@dataclass(frozen=True)
class RunTask:
    """One training run to train on ``device``, with ``torch_threads`` threads."""

    run: TrainingRun
    device: str = "cpu"
    torch_threads: int = 1

    @property
    def name(self) -> str:
        return self.run.name

    def path(self, suffix: str) -> Path:
        stem = self.run.stem
        return stem.with_name(stem.name + suffix)


def worker_name() -> str:
    """The Dask worker running this task (its name or address), else this process."""
    try:
        from distributed import get_worker

        w = get_worker()
        return str(w.name if w.name is not None else w.address)
    except (ImportError, ValueError):
        return f"local:{socket.gethostname()}:{os.getpid()}:{threading.current_thread().name}"


def train(task: RunTask, lease: Lease | None = None) -> dict[str, Any]:
    """Train ``task``'s run in a child process; return its record for the manifest. Under a
    ``lease`` that has ended, raises :class:`~thesis_lib.batch.execute.Stopped` (a stopped
    run keeps its latest part for the next batch)."""
    if gone(lease):
        raise Stopped(f"the batch that sent {task.name} is gone; not started")
    run = task.run
    run.stem.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(task.path(TASK), lambda p: p.write_bytes(pickle.dumps(task)))
    task.path(RESULT).unlink(missing_ok=True)
    threads = str(task.torch_threads)
    env = {**os.environ, PROGRESS_ENV: str(run.progress_file), TORCH_THREADS_ENV: threads,
           "OMP_NUM_THREADS": threads, "MKL_NUM_THREADS": threads, "MPLBACKEND": "Agg"}
    record: dict[str, Any] = {"run": run.name, "checkpoint": run.checkpoint.name,
                              "steps": run.steps, "family": run.family,
                              "worker": worker_name(), "host": socket.gethostname(),
                              "worker_pid": os.getpid(),
                              "started": time.time(), "status": "failed", "error": None}
    with open(task.path(LOG), "w") as log:
        rc = run_child([sys.executable, "-m", "thesis_lib.batch.training",
                        str(task.path(TASK))], env, log, lease)
    record["ended"] = time.time()
    record["seconds"] = round(record["ended"] - record["started"], 2)
    result = task.path(RESULT)
    if result.exists():
        record.update(json.loads(result.read_text()))
    else:
        record["error"] = {"ename": "TrainingProcessDied",
                           "evalue": f"the training process exited with code {rc}; see "
                                     f"{task.path(LOG).name}"}
    if record["status"] == "ok":
        task.path(LOG).unlink(missing_ok=True)
    else:
        record["log"] = str(task.path(LOG))
    task.path(TASK).unlink(missing_ok=True)
    result.unlink(missing_ok=True)
    return record


def lost(task: RunTask, error: BaseException) -> dict[str, Any]:
    """The record of a run whose task never came back from the cluster (the scheduler gave
    up on it, or a worker could not unpickle it)."""
    now = time.time()
    return {"run": task.name, "checkpoint": task.run.checkpoint.name, "steps": task.run.steps,
            "family": task.run.family, "worker": None, "status": "failed", "started": now,
            "ended": now, "seconds": 0.0, "resumed_at": None,
            "error": {"ename": type(error).__name__, "evalue": str(error)}}


def _main(task_file: str) -> int:
    """The child process: train the run, write ``<stem>_result.json``."""
    import torch

    import thesis_lib.envs  # noqa: F401  (registers the library's envs, e.g. LiteSocNavGym-v0)

    task: RunTask = pickle.loads(Path(task_file).read_bytes())

    torch.set_num_threads(task.torch_threads)
    device = task.device
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    before = task.run.status()
    out: dict[str, Any] = {"status": "failed", "resumed_at": before.steps or None,
                           "state_before": before.state}
    try:
        if device.startswith("cuda") and not torch.cuda.is_available():
            raise RuntimeError(f"device={device!r} but torch sees no CUDA device on "
                               f"{socket.gethostname()}; use --device cpu or auto")
        task.run.train(device=device)
    except Exception as e:
        out["error"] = {"ename": type(e).__name__, "evalue": str(e),
                        "traceback": traceback.format_exc(limit=20)}
    else:
        meta = task.run.status().meta
        out.update(status="ok", error=None, train_seconds=meta.get("train_seconds"),
                   device=meta.get("device"))
    usage = resource.getrusage(resource.RUSAGE_SELF)
    out["cpu_seconds"] = round(usage.ru_utime + usage.ru_stime, 2)
    write_json(task.path(RESULT), out)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1]))
