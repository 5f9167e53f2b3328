"""Execute one task: papermill in a private staging folder, then an atomic swap.

The notebook writes into ``<budget>/.staging/<artefact>-<random>/`` (it finds the folder
through ``THESIS_OUTPUT_DIR``). Only after it has run to the end is the folder renamed to
``<budget>/<artefact>/``, so a run killed at any moment, or a failed run, never replaces
good results with partial ones. A failed run's executed notebook is kept under
``<budget>/failed/`` for inspection.

:func:`execute` runs in a worker process (local pool or a Dask worker) and returns a plain
dict, so it travels back over any executor.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import time
import uuid
from pathlib import Path
from typing import Any

from thesis_lib.batch.tasks import Task
from thesis_lib.paths import OUTPUT_DIR_ENV, REPO_ROOT, TORCH_THREADS_ENV
from thesis_lib.workbook import BATCH_ENV

STAGING, FAILED = ".staging", "failed"


def _swap_in(stage: Path, final: Path) -> None:
    """Replace ``final`` by ``stage``: two renames, never a partly written folder."""
    if final.exists():
        old = final.parent / STAGING / f"{final.name}-old-{uuid.uuid4().hex[:8]}"
        os.replace(final, old)
        os.replace(stage, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(stage, final)


def execute(task: Task) -> dict[str, Any]:
    """Run ``task``'s notebook; return its status record for the manifest."""
    import papermill as pm
    from papermill.exceptions import PapermillExecutionError

    stage = task.budget_dir / STAGING / f"{task.artefact}-{uuid.uuid4().hex[:8]}"
    stage.mkdir(parents=True)
    executed = stage / f"{task.artefact}.ipynb"
    os.environ.update({
        OUTPUT_DIR_ENV: str(stage),
        TORCH_THREADS_ENV: str(task.torch_threads),
        BATCH_ENV: "1",
        "OMP_NUM_THREADS": str(task.torch_threads),
        "MKL_NUM_THREADS": str(task.torch_threads),
        "MPLBACKEND": "Agg",
        "PYDEVD_DISABLE_FILE_VALIDATION": "1",
    })
    record: dict[str, Any] = {
        "artefact": task.artefact, "cache_key": task.cache_key, "params": task.params,
        "budget": task.budget, "host": socket.gethostname(),
        "started": time.time(), "status": "failed", "error": None,
    }
    # The kernel inherits this process' stderr: send its chatter to a log, not the console.
    log = stage / "kernel.log"
    saved_stderr = os.dup(2)
    try:
        with open(log, "w") as fh:
            os.dup2(fh.fileno(), 2)
            pm.execute_notebook(
                task.notebook, str(executed), parameters=task.params, kernel_name="python3",
                cwd=str(REPO_ROOT), progress_bar=False, log_output=False,
            )
    except PapermillExecutionError as e:
        record["error"] = {"cell": e.cell_index, "ename": e.ename, "evalue": e.evalue}
    except Exception as e:  # kernel died, notebook unreadable, ...
        record["error"] = {"cell": None, "ename": type(e).__name__, "evalue": str(e)}
    else:
        record["status"] = "ok"
    finally:
        os.dup2(saved_stderr, 2)
        os.close(saved_stderr)
    record["ended"] = time.time()
    record["seconds"] = round(record["ended"] - record["started"], 2)

    if record["status"] == "ok":
        log.unlink(missing_ok=True)
        run_json = stage / "run.json"
        if run_json.exists():
            info = json.loads(run_json.read_text())
            record.update({k: info[k] for k in ("seeds", "device", "versions", "claims")
                           if k in info})
        _swap_in(stage, task.final_dir)
        record["executed_notebook"] = str(task.executed_notebook)
    else:
        failed = task.budget_dir / FAILED
        failed.mkdir(parents=True, exist_ok=True)
        kept = failed / f"{task.artefact}.ipynb"
        if executed.exists():
            os.replace(executed, kept)
            record["executed_notebook"] = str(kept)
        if log.exists():
            os.replace(log, failed / f"{task.artefact}.kernel.log")
        shutil.rmtree(stage, ignore_errors=True)
    return record
