"""Batches that share a run store, and a cluster that loses every worker (issue 36).

Two output roots whose ``.checkpoints/runs`` is one folder (a symlink here; a shared disk on
a cluster): a run one batch trains is waited for by the other, never failed, and recorded
there as trained elsewhere; once the training batch is gone, the other takes the run over
from its latest part. Two Dask workers racing for one run train it once. A cluster whose
workers are all closed mid-run fails the unplaced runs after ``--connect-timeout``, naming
the cause and how to resume; a worker back before then resumes them.

The runs are ``fake_training``'s counter, whose pace the tests set."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import fake_training
import pytest
from fake_notebooks import counter_artefact

from thesis_lib.batch import runner, training
from thesis_lib.foundation import progress
from thesis_lib.foundation.paths import REPO_ROOT
from thesis_lib.workbook.registry import Registry

pytestmark = [pytest.mark.notebook, pytest.mark.timeout(600)]
TESTS = Path(__file__).resolve().parents[1]  # the helpers (fake_training) live there
HANDOFF = ("*_task*", "*_result*", "*_train*")


def _importable(mp: pytest.MonkeyPatch) -> None:
    """Training children, notebook kernels and Dask workers import ``fake_training`` too."""
    mp.setenv("PYTHONPATH", os.pathsep.join(
        [str(TESTS), *filter(None, [os.environ.get("PYTHONPATH")])]))


@pytest.fixture(autouse=True)
def _quick(monkeypatch):
    _importable(monkeypatch)
    monkeypatch.setattr(training, "WAIT_POLL_S", 0.2)


def _two_roots(tmp_path: Path) -> tuple[Path, Path, Path]:
    """Output roots ``a`` and ``b`` over one store (each ``.checkpoints/runs`` a link)."""
    store = tmp_path / "store"
    store.mkdir()
    roots = []
    for name in ("a", "b"):
        (tmp_path / name / ".checkpoints").mkdir(parents=True)
        (tmp_path / name / ".checkpoints" / "runs").symlink_to(store)
        roots.append(tmp_path / name)
    return roots[0], roots[1], store


def _manifest(out: Path) -> dict:
    return json.loads((out / "smoke" / "manifest.json").read_text())


def _wait_for_steps(run, steps: int, timeout: float = 120) -> dict:
    deadline = time.time() + timeout
    while time.time() < deadline:
        seen = progress.read(run.progress_file)
        if seen and seen["steps"] >= steps:
            return seen
        time.sleep(0.05)
    raise AssertionError(f"{run.name} never reached {steps} steps")


def _table(tmp_path: Path, steps: int) -> str:
    value = fake_training.train_counter(steps, 0, tmp_path / "reference.out")["value"]
    return f"seed,value\n0,{value}\n"


def _in_thread(fn) -> tuple[threading.Thread, dict]:
    result: dict = {}
    thread = threading.Thread(target=lambda: result.update(value=fn()))
    thread.start()
    return thread, result


def test_a_run_another_batch_trains_is_waited_for_and_recorded_as_trained_there(
        tmp_path, capsys):
    reg = Registry((counter_artefact(tmp_path),))
    a, b, store = _two_roots(tmp_path)
    extra = {"steps": 120, "step_seconds": 0.03}

    def batch(out: Path) -> dict:
        return runner.execute_plan(runner.plan("smoke", out, registry=reg, extra=extra,
                                               seeds=[0]), jobs=1, quiet=True, registry=reg)

    (run,) = runner.plan("smoke", a, registry=reg, extra=extra, seeds=[0]).needed_runs()
    first, result = _in_thread(lambda: batch(a))
    _wait_for_steps(run, 40)  # a trains it, its parts at 10, 20, ...
    assert batch(b) == {"counter": "ok"}  # waited for a, not failed
    first.join(timeout=240)
    assert result["value"] == {"counter": "ok"}
    mine, theirs = _manifest(a)["training"]["counter-s0"], _manifest(b)["training"]["counter-s0"]
    assert mine["status"] == "ok" and not mine.get("trained_elsewhere")
    assert mine["resumed_at"] is None
    assert theirs["status"] == "ok" and theirs["trained_elsewhere"]
    assert theirs["resumed_at"] is None and theirs["waited_seconds"] > 0
    assert theirs["trained_by"]["host"] and theirs["trained_by"]["pid"] != os.getpid()
    err = capsys.readouterr().err
    assert "loaded  counter-s0" in err and "trained meanwhile by another batch" in err
    assert "resumed at" not in err
    table = _table(tmp_path, 120)
    for out in (a, b):
        assert (out / "smoke" / "counter" / "table.csv").read_text() == table
    assert [p for pattern in HANDOFF for p in store.glob(pattern)] == []


def test_a_run_whose_batch_is_gone_is_taken_over_from_its_latest_part(tmp_path):
    reg = Registry((counter_artefact(tmp_path),))
    a, b, store = _two_roots(tmp_path)
    extra = {"steps": 150, "step_seconds": 0.04}
    driver = tmp_path / "driver.py"
    driver.write_text(
        "import sys\nfrom pathlib import Path\nsys.path.insert(0, sys.argv[1])\n"
        "from fake_notebooks import counter_artefact\nfrom thesis_lib.batch import runner\n"
        "from thesis_lib.workbook.registry import Registry\n"
        "reg = Registry((counter_artefact(Path(sys.argv[2])),))\n"
        "sys.exit(runner.run('smoke', sys.argv[3], registry=reg, jobs=1, quiet=True,"
        " seeds=[0], extra={'steps': 150, 'step_seconds': 0.04}))\n")
    other = subprocess.Popen([sys.executable, str(driver), str(TESTS), str(tmp_path), str(a)],
                             cwd=REPO_ROOT, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        (run,) = runner.plan("smoke", b, registry=reg, extra=extra, seeds=[0]).needed_runs()
        _wait_for_steps(run, 20)
        waiting, result = _in_thread(lambda: runner.execute_plan(
            runner.plan("smoke", b, registry=reg, extra=extra, seeds=[0]), jobs=1,
            quiet=True, registry=reg))
        seen = _wait_for_steps(run, 50)
        os.kill(other.pid, signal.SIGKILL)  # that batch is gone; its child dies with it
        other.wait(timeout=30)
        waiting.join(timeout=240)
    finally:
        if other.poll() is None:
            other.kill()
    assert result["value"] == {"counter": "ok"}
    rec = _manifest(b)["training"]["counter-s0"]
    assert rec["status"] == "ok" and not rec.get("trained_elsewhere")
    assert rec["resumed_at"] >= 50 and rec["waited_seconds"] > 0, (rec, seen)
    assert (b / "smoke" / "counter" / "table.csv").read_text() == _table(tmp_path, 150)
    left = {p.name.split("-", 3)[-1].rsplit(".", 1)[0]  # the hand-off id
            for pattern in HANDOFF for p in store.glob(pattern)}
    assert len(left) == 1, left  # only the killed batch's task and log (kept, as its log is)


# ----- Dask -----------------------------------------------------------------------------------
def test_two_dask_workers_racing_for_one_run_train_it_once(tmp_path):
    """Two batches on one cluster, over one store, need the same run at the same moment:
    one trains it, the other waits and records it as trained there; each batch's notebook
    runs as its own task and publishes into its own output root."""
    from dask.distributed import LocalCluster

    reg = Registry((counter_artefact(tmp_path),))
    a, b, store = _two_roots(tmp_path)
    extra = {"steps": 60, "step_seconds": 0.03}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        plans = [runner.plan("smoke", out, registry=reg, extra=extra, seeds=[0])
                 for out in (a, b)]
        batches = [_in_thread(lambda p=p: runner.execute_plan(
            p, scheduler=cluster.scheduler_address, quiet=True, registry=reg))
            for p in plans]
        for thread, _ in batches:
            thread.join(timeout=300)
    assert [r["value"] for _, r in batches] == [{"counter": "ok"}] * 2
    records = [_manifest(out)["training"]["counter-s0"] for out in (a, b)]
    assert sorted(bool(r.get("trained_elsewhere")) for r in records) == [False, True], records
    assert all(r["status"] == "ok" and r["resumed_at"] is None for r in records), records
    table = _table(tmp_path, 60)
    for out in (a, b):
        assert (out / "smoke" / "counter" / "table.csv").read_text() == table
    assert [p for pattern in HANDOFF for p in store.glob(pattern)] == []


@pytest.fixture
def one_worker():
    from dask.distributed import LocalCluster

    with pytest.MonkeyPatch.context() as mp:
        _importable(mp)  # before the worker starts
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                          dashboard_address=None, worker_dashboard_address=None) as c:
            yield c


def _workers(cluster, n: int, timeout: float = 60) -> None:
    cluster.scale(n)
    deadline = time.time() + timeout
    while time.time() < deadline:
        if len(cluster.scheduler_info["workers"]) == n and len(cluster.workers) == n:
            return
        time.sleep(0.1)
    raise AssertionError(f"the cluster did not reach {n} workers")


def test_every_worker_lost_fails_the_unplaced_runs_in_bounded_time(tmp_path, one_worker,
                                                                   capsys):
    reg = Registry((counter_artefact(tmp_path),))

    def batch(out: Path, seed: int, steps: int, patience: float):
        p = runner.plan("smoke", out, registry=reg, seeds=[seed],
                        extra={"steps": steps, "step_seconds": 0.03})
        (run,) = p.needed_runs()
        thread, result = _in_thread(lambda: runner.execute_plan(
            p, scheduler=one_worker.scheduler_address, quiet=True, registry=reg,
            connect_timeout=patience))
        return run, thread, result

    # a worker back within --connect-timeout takes the run up from its latest part
    run, thread, result = batch(tmp_path / "back", 0, 200, 60)
    _wait_for_steps(run, 30)
    _workers(one_worker, 0)
    _workers(one_worker, 1)
    thread.join(timeout=240)
    assert result["value"] == {"counter": "ok"}
    rec = _manifest(tmp_path / "back")["training"]["counter-s0"]
    assert rec["status"] == "ok" and rec["resumed_at"] >= 30
    # no worker for --connect-timeout: the run fails, naming the cause and how to resume
    run, thread, result = batch(tmp_path / "lost", 1, 2_000, 3)
    _wait_for_steps(run, 30)
    _workers(one_worker, 0)
    t0 = time.time()
    thread.join(timeout=120)
    assert not thread.is_alive(), "the batch still waits for a worker"
    assert time.time() - t0 < 60 and result["value"] == {"counter": "failed"}
    rec = _manifest(tmp_path / "lost")["training"]["counter-s1"]
    err = rec["error"]
    assert rec["status"] == "failed" and err["ename"] == "WorkersLost", rec
    assert "no Dask worker" in err["evalue"] and "--connect-timeout" in err["evalue"]
    assert "dask worker tcp://" in err["evalue"] and "thesis_lib.run" in err["evalue"]
    said = " ".join(capsys.readouterr().err.split())
    assert "WorkersLost" in said and "Traceback" not in said
    assert _manifest(tmp_path / "lost")["runs"]["counter"]["error"]["ename"] == \
        "TrainingRunFailed"
