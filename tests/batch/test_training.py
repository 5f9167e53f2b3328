"""The runner's training stage: declared runs train first, once each, over local processes
or Dask workers; progress and a heartbeat show; a failed run fails only its notebooks; a
killed worker's run resumes elsewhere; a cluster gives the tables a local run gives.

Most tests use ``fake_training``'s counter, whose pace they set; one runs a real notebook."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import fake_training
import pytest
from fake_notebooks import counter_artefact

from thesis_lib.batch import runner
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation import progress
from thesis_lib.workbook.registry import REGISTRY, Registry

pytestmark = [pytest.mark.notebook, pytest.mark.timeout(600)]
TESTS = Path(__file__).resolve().parents[1]  # the helpers (fake_training) live there


def _importable(monkeypatch: pytest.MonkeyPatch) -> None:
    """The training children, the notebook kernels and the Dask workers import
    ``fake_training`` too."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(TESTS), *filter(None, [os.environ.get("PYTHONPATH")])]))


@pytest.fixture(autouse=True)
def _tests_importable(monkeypatch):
    _importable(monkeypatch)


def _counter(tmp_path: Path, artefact: str = "counter", runs="counter") -> Artefact:
    return counter_artefact(tmp_path, artefact, runs)


def _manifest(out: Path) -> dict:
    return json.loads((out / "smoke" / "manifest.json").read_text())


def test_runs_train_once_before_the_notebooks_with_progress_and_heartbeat(tmp_path, capsys):
    reg = Registry((_counter(tmp_path), _counter(tmp_path, "counter_too")))
    out = tmp_path / "out"
    p = runner.plan("smoke", out, registry=reg, extra={"steps": 40, "step_seconds": 0.03})
    assert [r.name for r in p.needed_runs()] == ["counter-s0", "counter-s1"]  # shared, once
    statuses = runner.execute_plan(p, jobs=2, quiet=True, registry=reg, heartbeat_s=0.3)
    assert statuses == {"counter": "ok", "counter_too": "ok"}
    trained = _manifest(out)["training"]
    assert set(trained) == {"counter-s0", "counter-s1"}
    assert all(r["status"] == "ok" and r["worker"] and r["resumed_at"] is None
               for r in trained.values())
    # the child's CPU: at least its imports, at most its wall time on its one thread + a margin
    assert all(0 < r["cpu_seconds"] <= 1.5 * r["seconds"] for r in trained.values()), trained
    expect = {s: fake_training.train_counter(40, s, tmp_path / f"ref{s}.out")["value"]
              for s in (0, 1)}
    table = (out / "smoke" / "counter" / "table.csv").read_text()
    assert table == "seed,value\n" + "".join(f"{s},{v}\n" for s, v in expect.items())
    assert (out / "smoke" / "counter_too" / "table.csv").read_text() == table
    err = capsys.readouterr().err
    beats = [line for line in err.splitlines() if line.startswith("[training")]
    assert beats and any("counter-s" in b and "/40 (" in b for b in beats), err
    assert "trained counter-s0" in err and "trained counter-s1" in err
    # the notebooks ran after the stage and only loaded: a second batch trains nothing
    again = runner.execute_plan(runner.plan("smoke", out, registry=reg, force=True,
                                            extra={"steps": 40, "step_seconds": 0.03}),
                                jobs=2, quiet=True, registry=reg)
    assert again == statuses and "training 0 run" not in capsys.readouterr().err
    assert _manifest(out)["training"] == trained


def test_a_failed_run_fails_only_the_notebooks_that_need_it(tmp_path):
    reg = Registry((_counter(tmp_path), REGISTRY.get("table_7_1")))
    out = tmp_path / "out"
    p = runner.plan("smoke", out, registry=reg, extra={"fail": True}, seeds=[0])
    statuses = runner.execute_plan(p, jobs=2, quiet=True, registry=reg)
    assert statuses == {"counter": "failed", "table_7_1": "ok"}
    m = _manifest(out)
    run = m["training"]["counter-s0"]
    assert run["status"] == "failed" and run["error"]["ename"] == "RuntimeError"
    assert "deliberate training failure" in run["error"]["traceback"]
    assert not Path(run["log"]).is_absolute() and (out / run["log"]).exists(), run["log"]
    err = m["runs"]["counter"]["error"]
    assert err["ename"] == "TrainingRunFailed" and "counter-s0" in err["evalue"]
    assert not (out / "smoke" / "counter").exists()  # never executed, nothing published


def test_a_run_the_notebook_did_not_declare_fails_it_by_name(tmp_path):
    reg = Registry((_counter(tmp_path, runs=None),))  # trains in the store, declares nothing
    out = tmp_path / "out"
    assert runner.execute_plan(runner.plan("smoke", out, registry=reg), quiet=True,
                               registry=reg) == {"counter": "failed"}
    err = _manifest(out)["runs"]["counter"]["error"]
    assert err["ename"] == "NotTrained" and "counter-s0" in err["evalue"]


def test_plan_estimates_the_hours_left_from_measured_rates(tmp_path):
    reg = Registry((_counter(tmp_path),))
    out = tmp_path / "out"
    extra = {"steps": 40, "step_seconds": 0.01}
    assert runner.run("smoke", out, registry=reg, extra=extra, seeds=[0], quiet=True) == 0
    from thesis_lib.batch.costs import estimate

    p = runner.plan("smoke", out, registry=reg, extra=extra, seeds=[0, 1], force=True)
    est = estimate(p.runs, "smoke", rates_file=tmp_path / "none.csv")
    t = est.table.set_index("run")
    assert t.loc["counter-s0", "state"] == "done" and t.loc["counter-s1", "state"] == "todo"
    rate = t.loc["counter-s1", "rate"]  # measured on counter-s0 in this store
    assert t.loc["counter-s1", "rate_source"] == "this store" and 10 < rate < 200
    assert est.cpu_hours_left == pytest.approx(40 / rate / 3600) and est.unknown == 0
    assert any("CPU-hours left" in line for line in est.lines(cores=2))
    unmeasured = estimate(runner.plan("smoke", tmp_path / "fresh", registry=reg, extra=extra,
                                      seeds=[0]).runs, "smoke", rates_file=tmp_path / "no")
    assert unmeasured.unknown == 1 and "without a measured rate" in unmeasured.lines(2)[-1]


def test_a_chapter_6_notebook_trains_its_models_first_then_only_loads_them(tmp_path, capsys):
    from thesis_lib.experiments.ch6_falling_ball import LONG_RUN

    out, extra = tmp_path / "out", {"models": ["gru"]}
    p = runner.plan("smoke", out, only=["table_6_6"], extra=extra)
    assert [(r.name, r.steps, r.unit) for r in p.needed_runs()] == [
        ("fallingball-gru-full-k1-s0", LONG_RUN["smoke"].train.epochs, "epochs")]
    assert runner.execute_plan(p, jobs=1, quiet=True, heartbeat_s=0.3) == {"table_6_6": "ok"}
    rec = _manifest(out)["training"]["fallingball-gru-full-k1-s0"]
    assert rec["status"] == "ok" and rec["family"].startswith("fallingball-gru@full:")
    beats = [line for line in capsys.readouterr().err.splitlines()
             if line.startswith("[training")]
    assert any("fallingball-gru-full-k1-s0" in b and " epochs (" in b for b in beats), beats
    # under the runner the notebook may not train (NotTrained): it found its run and loaded it
    again = runner.plan("smoke", out, only=["table_6_6"], extra=extra, force=True)
    assert [r.status().state for r in again.needed_runs()] == ["done"]


# ----- Dask: two single-threaded workers on loopback ----------------------------------------
@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import LocalCluster

    with pytest.MonkeyPatch.context() as mp:
        _importable(mp)  # before the workers start
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as c:
            yield c


def test_cluster_spreads_a_notebooks_runs_and_matches_a_local_run(tmp_path, cluster):
    ids = ["sec_2_5_1"]  # SAC in two frames: two runs
    local, dask = tmp_path / "local", tmp_path / "dask"
    assert runner.execute_plan(runner.plan("smoke", local, only=ids), jobs=2,
                               quiet=True) == {"sec_2_5_1": "ok"}
    assert runner.execute_plan(runner.plan("smoke", dask, only=ids),
                               scheduler=cluster.scheduler_address, quiet=True) == {
        "sec_2_5_1": "ok"}
    workers = {r["worker"] for r in _manifest(dask)["training"].values()}
    assert len(_manifest(dask)["training"]) == 2 and len(workers) == 2, workers
    assert workers <= {str(w.name) for w in cluster.workers.values()}
    tables = sorted(p.relative_to(local) for p in (local / "smoke" / "sec_2_5_1").glob("*.csv"))
    assert tables
    for rel in tables:
        assert (dask / rel).read_bytes() == (local / rel).read_bytes(), rel


def test_a_killed_worker_leaves_a_part_that_another_worker_resumes(tmp_path, cluster):
    reg = Registry((_counter(tmp_path),))
    out, extra = tmp_path / "out", {"steps": 150, "step_seconds": 0.04}
    p = runner.plan("smoke", out, registry=reg, extra=extra, seeds=[0])
    (run,) = p.needed_runs()
    result: dict = {}
    batch = threading.Thread(target=lambda: result.update(runner.execute_plan(
        p, scheduler=cluster.scheduler_address, quiet=True, registry=reg)))
    batch.start()
    deadline, victim = time.time() + 120, None
    while time.time() < deadline and victim is None:
        seen = progress.read(run.progress_file)
        if seen and seen["steps"] >= 50:  # parts at 10, 20, ... are saved
            victim = seen["pid"]
        time.sleep(0.05)
    assert victim is not None, "the run never got going"
    worker_pid = int(Path(f"/proc/{victim}/stat").read_text().split()[3])  # its parent
    os.kill(worker_pid, signal.SIGKILL)  # the worker dies; its child dies with it
    batch.join(timeout=240)
    assert result == {"counter": "ok"}
    rec = _manifest(out)["training"]["counter-s0"]
    assert rec["status"] == "ok" and rec["resumed_at"] >= 50 and rec["worker_pid"] != worker_pid
    value = fake_training.train_counter(150, 0, tmp_path / "uninterrupted.out")["value"]
    assert (out / "smoke" / "counter" / "table.csv").read_text() == f"seed,value\n0,{value}\n"


@pytest.mark.parametrize("budget", ["small", "medium", "full"])
def test_the_costs_page_states_what_a_budget_costs(tmp_path, budget):
    """The costs page's estimates are what ``--plan`` prints on an empty store."""
    from doc_blocks import block

    from thesis_lib.batch.costs import estimate

    shown = block("docs/costs.md", f"plan:{budget}")
    assert shown is not None, f"docs/costs.md lacks the {budget} budget's estimate"
    p = runner.plan(budget, tmp_path)
    assert len(p.needed_runs()) > {"medium": 10}.get(budget, 50)  # every run of the batch
    assert shown == estimate(p.runs, budget).markdown(), (
        f"docs/costs.md's {budget} estimate is stale: paste `python -m thesis_lib.run --plan "
        f"--markdown --budget {budget} --out /tmp/empty`")
