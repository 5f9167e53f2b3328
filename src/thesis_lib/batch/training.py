"""The training stage: every declared run a batch needs, trained as a task of its own.

:func:`train` runs in an executor thread (the local pool) or on a Dask worker. It starts a
fresh Python process for the run (one torch thread, its progress in the run's
``<stem>_progress.json``), waits for it and returns the run's record for the manifest: status,
seconds of wall time and of the child's CPU (user + system: what a run costs on one core,
whatever else shared the machine), the worker and host, the step a resumed run started
from, and the error of a failed one. The child dies with its parent (``PR_SET_PDEATHSIG``),
so a killed worker never leaves a run training unseen; its lock goes with it, and the run's
latest part is there for whichever worker takes the task next.

Batches may share a store (two output roots whose ``.checkpoints/runs`` is one folder, or a
store on a cluster's shared disk). Each call's hand-off files (the task, the child's result
and its log) carry an id of their own (:func:`handoff_id`), so no batch reads or deletes
another's. A run that another batch is training (its lock held) is waited for, never
reported failed: once that batch finishes it, the record says so (``trained_elsewhere``, who
trained it, no resume step of ours); once that batch is gone (its lease ended, its child
killed with it) the lock is free and this batch trains the run on from its latest part.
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
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from thesis_lib.batch.execute import Stopped, gone, run_child, stopping
from thesis_lib.batch.lease import Lease
from thesis_lib.foundation.outputs import atomic_write, write_json
from thesis_lib.foundation.paths import TORCH_THREADS_ENV
from thesis_lib.foundation.progress import PROGRESS_ENV
from thesis_lib.foundation.training_runs import RunStatus, TrainingRun

#: What the child leaves beside the run: its task, its result and (while running) its log,
#: each ``<stem>_task-<id>.pkl`` etc. with the id of one call (:func:`handoff_id`).
TASK, RESULT, LOG = "_task.pkl", "_result.json", "_train.log"
#: Seconds between two looks at a run that another batch is training.
WAIT_POLL_S = 2.0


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

    def handoff(self, tag: str) -> dict[str, Path]:
        """This call's task, result and log files: ``<stem>_task-<tag>.pkl``, ..."""
        return {s: self.path(f"{s[:s.index('.')]}-{tag}{s[s.index('.'):]}")
                for s in (TASK, RESULT, LOG)}


def handoff_id(lease: Lease | None) -> str:
    """An id for one call's hand-off files: the batch's (its lease token's start) and the
    call's own, so that neither two batches nor two tries of one batch share a file."""
    return f"{lease.token[:8] if lease else 'local'}-{uuid.uuid4().hex[:6]}"


def me() -> dict[str, Any]:
    """This process as :meth:`~thesis_lib.foundation.cache.CachedRun.finish` records who
    finished a run (``finished_by``)."""
    return {"pid": os.getpid(), "host": socket.gethostname()}


def worker_name() -> str:
    """The Dask worker running this task (its name or address), else this process."""
    try:
        from distributed import get_worker

        w = get_worker()
        return str(w.name if w.name is not None else w.address)
    except (ImportError, ValueError):
        return f"local:{socket.gethostname()}:{os.getpid()}:{threading.current_thread().name}"


def wait_for_others(task: RunTask, lease: Lease | None = None,
                    poll_s: float | None = None) -> tuple[float, RunStatus]:
    """Wait while another process holds the lock of ``task``'s run (another batch training
    it on a shared store), looking every ``poll_s`` seconds (default :data:`WAIT_POLL_S`);
    the seconds waited and the run's status then. Raises
    :class:`~thesis_lib.batch.execute.Stopped` once this batch stops or its lease ends."""
    t0 = time.time()
    while (now := task.run.status()).state == "training":
        if stopping() or gone(lease):
            raise Stopped(f"the batch that sent {task.name} is gone; stopped waiting for it")
        time.sleep(WAIT_POLL_S if poll_s is None else poll_s)
    return round(time.time() - t0, 2), now


def train(task: RunTask, lease: Lease | None = None) -> dict[str, Any]:
    """Train ``task``'s run in a child process; return its record for the manifest. Under a
    ``lease`` that has ended, raises :class:`~thesis_lib.batch.execute.Stopped` (a stopped
    run keeps its latest part for the next batch). A run another batch is training is
    waited for (:func:`wait_for_others`): finished there, it is not trained again."""
    if gone(lease):
        raise Stopped(f"the batch that sent {task.name} is gone; not started")
    run = task.run
    run.stem.parent.mkdir(parents=True, exist_ok=True)
    record: dict[str, Any] = {"run": run.name, "checkpoint": run.checkpoint.name,
                              "steps": run.steps, "family": run.family,
                              "worker": worker_name(), "host": socket.gethostname(),
                              "worker_pid": os.getpid(),
                              "started": time.time(), "status": "failed", "error": None}
    waited, now = wait_for_others(task, lease)
    if now.state == "done":  # finished by another batch since this one planned
        record.update(_elsewhere(now.meta), waited_seconds=waited, cpu_seconds=None)
        record["ended"] = time.time()
        record["seconds"] = round(record["ended"] - record["started"], 2)
        return record
    files = task.handoff(handoff_id(lease))
    atomic_write(files[TASK], lambda p: p.write_bytes(pickle.dumps(task)))
    threads = str(task.torch_threads)
    env = {**os.environ, PROGRESS_ENV: str(run.progress_file), TORCH_THREADS_ENV: threads,
           "OMP_NUM_THREADS": threads, "MKL_NUM_THREADS": threads, "MPLBACKEND": "Agg"}
    try:
        with open(files[LOG], "w") as log:
            rc = run_child([sys.executable, "-m", "thesis_lib.batch.training",
                            str(files[TASK]), str(files[RESULT])], env, log, lease)
    finally:
        files[TASK].unlink(missing_ok=True)
    record["ended"] = time.time()
    record["seconds"] = round(record["ended"] - record["started"], 2)
    if waited:
        record["waited_seconds"] = waited
    if files[RESULT].exists():
        record.update(json.loads(files[RESULT].read_text()))
    else:
        record["error"] = {"ename": "TrainingProcessDied",
                           "evalue": f"the training process exited with code {rc}; see "
                                     f"{out_relative(files[LOG])} in the batch's --out folder"}
    if record["status"] == "ok":
        files[LOG].unlink(missing_ok=True)
    else:
        record["log"] = out_relative(files[LOG])
    files[RESULT].unlink(missing_ok=True)
    return record


def out_relative(path: Path) -> str:
    """A file of the training store (``<out>/.checkpoints/runs/...``) as the manifest records
    it: relative to the batch's ``--out`` folder, so that a published manifest names no path
    of the machine that made it."""
    return path.relative_to(path.parent.parent.parent).as_posix()


def _elsewhere(meta: Any) -> dict[str, Any]:
    """The record's fields for a run that another process finished while this one waited:
    ok, trained there (by ``finished_by``), resumed at no step of this batch's."""
    return {"status": "ok", "error": None, "trained_elsewhere": True,
            "trained_by": meta.get("finished_by"), "resumed_at": None}


def lost(task: RunTask, error: BaseException) -> dict[str, Any]:
    """The record of a run whose task never came back from the cluster (the scheduler gave
    up on it, or a worker could not unpickle it)."""
    now = time.time()
    return {"run": task.name, "checkpoint": task.run.checkpoint.name, "steps": task.run.steps,
            "family": task.run.family, "worker": None, "status": "failed", "started": now,
            "ended": now, "seconds": 0.0, "resumed_at": None,
            "error": {"ename": type(error).__name__, "evalue": str(error)}}


def _main(task_file: str, result_file: str) -> int:
    """The child process: train the run, write ``result_file``. A run that another process
    finished while this one waited for its lock is reported as trained there."""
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
        by = meta.get("finished_by")
        if by is not None and by != me():
            out.update(_elsewhere(meta))
        else:
            out.update(status="ok", error=None, train_seconds=meta.get("train_seconds"),
                       device=meta.get("device"),
                       resumed_at=meta.get("resumed_at", out["resumed_at"]))
    usage = resource.getrusage(resource.RUSAGE_SELF)
    out["cpu_seconds"] = round(usage.ru_utime + usage.ru_stime, 2)
    write_json(Path(result_file), out)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1], sys.argv[2]))
