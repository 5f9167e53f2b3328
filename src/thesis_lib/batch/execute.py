"""Execute one task: papermill in a child process and a private staging folder, then an
atomic swap.

:func:`execute` runs in an executor thread (the local pool or a Dask worker). It starts a
fresh Python process for the notebook with its own environment: the staging folder
(``THESIS_OUTPUT_DIR``), one torch thread, progress bars off. So tasks that run side by
side in one worker share nothing, and the kernel's chatter goes to a log file, not the
console. Only after the notebook has run to its end is the staging folder renamed to
``<budget>/<artefact>/``. A run killed at any moment, or a failed run, therefore never
replaces good results with partial ones. A failed run's executed notebook and log are kept
under ``<budget>/failed/``.

A notebook process dies with the process that started it (``PR_SET_PDEATHSIG``; its Jupyter
kernel follows its parent), and a task that runs under a :class:`~thesis_lib.batch.lease.Lease`
stops and keeps nothing once the batch that sent it is gone: a runner killed with ``kill -9``,
or stopped while its notebooks run on Dask workers, leaves no notebook running and no late
result in its output folder.

The kernel talks to its notebook process over Unix sockets (ZeroMQ's ``ipc`` transport), not
TCP: with TCP, kernels started side by side race for the free ports each one picked and a
loser dies before it answers ("Address already in use"). The sockets lie in a short-named
folder of the task's own, which the parent makes and removes (a child stopped by a signal
leaves nothing behind).
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any

from thesis_lib.batch.lease import Lease
from thesis_lib.batch.manifest import digest
from thesis_lib.batch.tasks import Task
from thesis_lib.foundation.cache import TRAINED_ONLY_ENV
from thesis_lib.foundation.outputs import write_json
from thesis_lib.foundation.paths import (
    CHECKPOINT_DIR_ENV,
    OUTPUT_DIR_ENV,
    REPO_ROOT,
    TORCH_THREADS_ENV,
    TRAINING_STORE_ENV,
    training_store,
)
from thesis_lib.workbook.notebook import BATCH_ENV, package_versions

if TYPE_CHECKING:
    from jupyter_client.manager import AsyncKernelManager

STAGING, FAILED = ".staging", "failed"
#: Where the parent tells the notebook process to put its kernel's sockets.
SOCKETS_ENV = "THESIS_KERNEL_SOCKETS"
#: A Unix socket's path may hold 107 bytes; the kernel's are ``<folder>/kernel-N``.
SOCKET_FOLDER_MAX = 90
RESULT, LOG = "result.json", "kernel.log"
#: Seconds between two checks of a task's lease while its child runs.
LEASE_POLL_S = 2.0

_children: set[subprocess.Popen] = set()
_children_lock = threading.Lock()
#: Set once the runner stops: no child starts after it and no result is swapped in, so a
#: task whose thread was between two steps when the signal came cannot finish unseen.
_stopping = threading.Event()


class Stopped(RuntimeError):
    """The runner is stopping: the task was not started, or its result is not kept."""


def terminate_children(sig: int = signal.SIGTERM) -> None:
    """Stop every notebook process this process started, and start none from now on (the
    runner calls it on exit)."""
    with _children_lock:
        _stopping.set()
        for proc in list(_children):
            if proc.poll() is None:
                proc.send_signal(sig)


def stopping() -> bool:
    """Whether the runner is stopping (:func:`terminate_children` was called)."""
    return _stopping.is_set()


def allow_children() -> None:
    """Let children start again (a new batch in the same process, after a stopped one)."""
    _stopping.clear()


def die_with_parent() -> None:  # in the child, before exec
    """Ask the kernel to kill this process when the thread that started it dies."""
    # not Linux: no PR_SET_PDEATHSIG, and the runner's own cleanup still stops its children
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)


def gone(lease: Lease | None) -> bool:
    """Whether ``lease`` names a batch that has ended (``None``: no batch to outlive)."""
    return lease is not None and not lease.alive()


def run_child(cmd: list[str], env: dict[str, str], log: Any, lease: Lease | None = None,
              **popen: Any) -> int:
    """Run ``cmd`` from the repository root with its output in ``log``, counted among the
    children :func:`terminate_children` stops, dying with this process; its exit code.
    Raises :class:`Stopped` once the runner is stopping, or once ``lease`` has ended (the
    child is stopped then)."""
    with _children_lock:  # a stop cannot fall between the check and the registration
        if _stopping.is_set() or gone(lease):
            raise Stopped("the runner is stopping; not started")
        proc = subprocess.Popen(cmd, cwd=REPO_ROOT, env=env, stdout=log, stderr=log,
                                stdin=subprocess.DEVNULL, preexec_fn=die_with_parent, **popen)
        _children.add(proc)
    try:
        while True:
            try:
                return proc.wait(timeout=LEASE_POLL_S if lease is not None else None)
            except subprocess.TimeoutExpired:
                if gone(lease):
                    proc.terminate()
                    proc.wait()
                    raise Stopped("the batch that sent this task is gone; stopped it") from None
    finally:
        with _children_lock:
            _children.discard(proc)


def _swap_in(stage: Path, final: Path) -> None:
    """Replace ``final`` by ``stage``: two renames, never a partly written folder."""
    if final.exists():
        old = final.parent / STAGING / f"{final.name}-old-{uuid.uuid4().hex[:8]}"
        os.replace(final, old)
        os.replace(stage, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(stage, final)


def _child_env(task: Task, stage: Path) -> dict[str, str]:
    threads = str(task.torch_threads)
    checkpoints = task.budget_dir / ".checkpoints"
    store = training_store(task.budget_dir.parent)
    # the training stage has trained every declared run: a notebook only loads from the store
    return {**os.environ, OUTPUT_DIR_ENV: str(stage), TORCH_THREADS_ENV: threads,
            CHECKPOINT_DIR_ENV: str(checkpoints), TRAINING_STORE_ENV: str(store),
            TRAINED_ONLY_ENV: str(store),
            BATCH_ENV: "1", "OMP_NUM_THREADS": threads, "MKL_NUM_THREADS": threads,
            # as in Jupyter: figures inline in the executed notebook
            "MPLBACKEND": "module://matplotlib_inline.backend_inline",
            "PYDEVD_DISABLE_FILE_VALIDATION": "1"}


def execute(task: Task, lease: Lease | None = None) -> dict[str, Any]:
    """Run ``task``'s notebook in a child process; return its record for the manifest.
    Under a ``lease`` that has ended, raises :class:`Stopped` having written nothing (or
    having removed what it wrote)."""
    if gone(lease):
        raise Stopped(f"the batch that sent {task.artefact} is gone; not started")
    stage = task.budget_dir / STAGING / f"{task.artefact}-{uuid.uuid4().hex[:8]}"
    stage.mkdir(parents=True)
    write_json(stage / "task.json", task.as_dict())
    record: dict[str, Any] = {
        "artefact": task.artefact, "cache_key": task.cache_key, "params": task.params,
        "budget": task.budget, "host": socket.gethostname(), "started": time.time(),
        "status": "failed", "error": None,
    }
    sockets = socket_folder()
    try:
        with open(stage / LOG, "w") as log:
            rc = run_child([sys.executable, "-m", "thesis_lib.batch.execute",
                            str(stage / "task.json")],
                           {**_child_env(task, stage), SOCKETS_ENV: str(sockets)}, log, lease)
    except Stopped:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    finally:
        shutil.rmtree(sockets, ignore_errors=True)
    record["ended"] = time.time()
    record["seconds"] = round(record["ended"] - record["started"], 2)
    result = stage / RESULT
    if result.exists():
        record.update(json.loads(result.read_text()))
    else:
        record["error"] = {"cell": None, "ename": "NotebookProcessDied",
                           "evalue": f"the notebook process exited with code {rc}; see the log"}
    run_json = stage / "run.json"
    if record["status"] == "ok":
        info = json.loads(run_json.read_text()) if run_json.exists() else {}
        if info.get("artefact") != task.artefact:
            record["status"] = "failed"
            record["error"] = {"cell": None, "ename": "IncompleteRun",
                               "evalue": f"the notebook wrote no run.json for {task.artefact} "
                                         "(does it end with run.finish()?)"}
        else:
            record.update({k: info[k] for k in ("seeds", "seeds_note", "device", "versions",
                                                "claims") if k in info})
    if record["status"] == "ok":
        (stage / LOG).unlink(missing_ok=True)
        for f in ("task.json", RESULT):
            (stage / f).unlink(missing_ok=True)
        record["outputs"] = sorted(p.name for p in stage.iterdir())
        record["digests"] = {name: digest(stage / name) for name in record["outputs"]}
        with _children_lock:  # never after a stop: the manifest would not record it
            if _stopping.is_set() or gone(lease):
                shutil.rmtree(stage, ignore_errors=True)
                raise Stopped(f"the runner stopped; {task.artefact}'s result is not kept")
            _swap_in(stage, task.final_dir)
        record["executed_notebook"] = f"{task.artefact}/{task.artefact}.ipynb"
        return record
    record.setdefault("versions", package_versions())  # the same environment as the notebook's
    failed = task.budget_dir / FAILED
    failed.mkdir(parents=True, exist_ok=True)
    for name, kept in ((f"{task.artefact}.ipynb", f"{task.artefact}.ipynb"),
                       (LOG, f"{task.artefact}.log")):
        if (stage / name).exists():
            os.replace(stage / name, failed / kept)
    if (failed / f"{task.artefact}.ipynb").exists():
        record["executed_notebook"] = f"{FAILED}/{task.artefact}.ipynb"
    record["log"] = f"{FAILED}/{task.artefact}.log"
    shutil.rmtree(stage, ignore_errors=True)
    return record


def _describe_cell(executed: Path, index: int | None) -> dict[str, Any]:
    """Which cell failed, as a reader of the *source* notebook would count it."""
    import nbformat

    if index is None or not executed.exists():
        return {}
    cells = [c for c in nbformat.read(executed, as_version=4).cells  # without the error banners
             if "papermill-error-cell-tag" not in c.metadata.get("tags", [])]
    if not 0 <= index < len(cells):
        return {}
    code = [i for i, c in enumerate(cells) if c.cell_type == "code"
            and "injected-parameters" not in c.metadata.get("tags", [])]
    source = cells[index].source.strip().splitlines()
    return {"code_cell": code.index(index) + 1 if index in code else None,
            "cell_source": source[0][:80] if source else ""}


def socket_folder() -> Path:
    """A new folder for one kernel's sockets, under ``/tmp`` where there is one (a short
    path: ``$TMPDIR`` may be too long for a socket's), else under ``$TMPDIR``; RuntimeError
    when even that path is too long for a Unix socket."""
    base = "/tmp" if os.access("/tmp", os.W_OK) else None
    folder = Path(tempfile.mkdtemp(prefix="tw-kernel-", dir=base))
    if len(str(folder)) > SOCKET_FOLDER_MAX:
        folder.rmdir()
        raise RuntimeError(f"{folder} is too long for a kernel's Unix socket (at most "
                           f"{SOCKET_FOLDER_MAX} characters): set TMPDIR to a shorter path")
    return folder


def ipc_kernel_manager(folder: Path) -> type[AsyncKernelManager]:
    """jupyter_client's kernel manager with the ``ipc`` transport, its sockets in ``folder``
    (a path of its own: jupyter_client's default, ``kernel-ipc-N`` in the working directory,
    would be shared by every kernel started there)."""
    from jupyter_client.manager import AsyncKernelManager
    from traitlets import default

    class IPCKernelManager(AsyncKernelManager):
        @default("transport")
        def _transport_default(self) -> str:
            return "ipc"

        @default("ip")
        def _ip_default(self) -> str:
            return str(folder / "kernel")

    return IPCKernelManager


def relative_paths(executed: Path, task: Task) -> None:
    """papermill writes the absolute paths of its run into the executed notebook's metadata
    (``papermill.input_path``, ``output_path``): make them the source notebook's path in
    the repository and the executed one's in the budget folder, so that a published
    notebook carries no path of the machine that made it."""
    import nbformat

    if not executed.is_file():
        return
    nb = nbformat.read(executed, as_version=4)
    meta = nb.metadata.get("papermill")
    if not isinstance(meta, dict):
        return
    source = Path(task.notebook)
    with contextlib.suppress(ValueError):
        source = source.resolve().relative_to(REPO_ROOT.resolve())
    meta["input_path"] = str(source if not source.is_absolute() else source.name)
    meta["output_path"] = f"{task.artefact}/{task.artefact}.ipynb"
    nbformat.write(nb, executed)


def _main(task_file: str) -> int:
    """The child process: execute the notebook, write ``result.json`` beside it."""
    import papermill as pm
    from papermill.exceptions import PapermillExecutionError

    task = Task(**json.loads(Path(task_file).read_text()))
    stage = Path(task_file).parent
    executed = stage / f"{task.artefact}.ipynb"
    result: dict[str, Any] = {"status": "failed"}
    sockets = Path(os.environ[SOCKETS_ENV])  # the parent's folder: it removes it
    try:
        pm.execute_notebook(task.notebook, str(executed), parameters=task.params,
                            kernel_name="python3", cwd=str(REPO_ROOT), progress_bar=False,
                            log_output=False, kernel_manager_class=ipc_kernel_manager(sockets))
    except PapermillExecutionError as e:
        result["error"] = {"cell": e.cell_index, "ename": e.ename, "evalue": e.evalue,
                           **_describe_cell(executed, e.cell_index)}
    except Exception as e:  # kernel died, notebook unreadable, ...
        result["error"] = {"cell": None, "ename": type(e).__name__, "evalue": str(e)}
    else:
        result = {"status": "ok", "error": None}
    with contextlib.suppress(OSError, ValueError):  # an unreadable one keeps papermill's
        relative_paths(executed, task)
    write_json(stage / RESULT, result)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1]))
