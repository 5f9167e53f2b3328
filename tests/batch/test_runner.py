"""The batch runner: smoke execution of every notebook, caching, failures, kill/resume,
Dask, determinism. These execute notebooks through papermill (a few seconds each)."""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import numpy as np
import pandas as pd
import papermill as pm
import pytest

from thesis_lib.batch import runner
from thesis_lib.batch.execute import FAILED, STAGING
from thesis_lib.experiments.artefact import Artefact
from thesis_lib.foundation.params import Param
from thesis_lib.foundation.paths import REPO_ROOT
from thesis_lib.workbook import tables
from thesis_lib.workbook.registry import REGISTRY, Registry

# 1200 s: the first test pays for the smoke execution of every notebook (about 7 min on
# CI's 2 cores, more on a busy machine)
pytestmark = [pytest.mark.notebook, pytest.mark.timeout(1200)]


def _partial_files(root: Path) -> list[Path]:
    return [p for p in root.rglob("*") if p.name.endswith(".tmp") and STAGING not in p.parts]


# ----- every registered notebook at the smoke budget -----------------------------------------
def test_every_notebook_runs_at_smoke(smoke_run):
    out, statuses = smoke_run
    assert statuses == {a.id: "ok" for a in REGISTRY}
    budget_dir = out / "smoke"
    for a in REGISTRY:
        folder = budget_dir / a.id
        assert (folder / f"{a.id}.ipynb").exists(), "executed notebook kept"
        assert (folder / "table.csv").exists() and (folder / "table.md").exists()
        assert json.loads((folder / "claims.json").read_text()), "claims decided"
        info = json.loads((folder / "run.json").read_text())
        assert info["budget"] == "smoke" and info["versions"]["torch"].startswith("2.13")
    assert not _partial_files(out) and not (budget_dir / STAGING).exists() or not any(
        (budget_dir / STAGING).iterdir())


def test_executed_notebooks_carry_the_figures_they_save(smoke_run):
    """As in Jupyter: each saved figure is shown inline, so the executed notebook has it."""
    out, _ = smoke_run
    checked = 0
    for a in REGISTRY:
        folder = out / "smoke" / a.id
        saved = sorted(folder.glob("*.png"))
        if not saved:
            continue
        nb = nbformat.read(folder / f"{a.id}.ipynb", as_version=4)
        images = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                  if "image/png" in o.get("data", {})]
        assert len(images) >= len(saved), f"{a.id}: {len(saved)} PNGs, {len(images)} inline"
        checked += 1
    assert checked >= 15


def test_the_chapter_5_and_7_notebooks_show_a_trained_agent(smoke_run):
    """Each watched episode is saved as a GIF and shown inline (as HTML: nbconvert and
    GitHub render that, not an ``image/gif`` output)."""
    out, _ = smoke_run
    watched = {"figs_5_6_5_7": 2, "figs_7_7_7_8": 1, "tables_7_3_7_4": 1, "tables_7_5_7_6": 1}
    for artefact, n in watched.items():
        folder = out / "smoke" / artefact
        gifs = sorted(folder.glob("*.gif"))
        nb = nbformat.read(folder / f"{artefact}.ipynb", as_version=4)
        inline = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                  if "data:image/gif;base64," in o.get("data", {}).get("text/html", "")]
        assert len(gifs) == len(inline) == n, (artefact, gifs, len(inline))


def _intervals(table: pd.DataFrame) -> list[tuple[str, float, float]]:
    """(quantity, low, high) of every interval in a saved table: the long tables'
    ``metric`` / ``ci95_low`` / ``ci95_high`` and any ``<quantity>_ci95_low`` column."""
    out = []
    if {"metric", "ci95_low", "ci95_high"} <= set(table.columns):
        out += list(zip(table["metric"].astype(str), table["ci95_low"], table["ci95_high"],
                        strict=True))
    for c in (c for c in table.columns if c.endswith("_ci95_low")):
        base = c.removesuffix("_ci95_low")
        high = table.get(f"{base}_ci95_high", pd.Series(np.nan, index=table.index))
        out += [(base, lo, hi) for lo, hi in zip(table[c], high, strict=True)]
    numbers = pd.to_numeric(pd.Series([v for _, lo, hi in out for v in (lo, hi)], dtype=object),
                            errors="coerce").to_numpy(float).reshape(-1, 2)
    return [(m, lo, hi) for (m, _, _), (lo, hi) in zip(out, numbers, strict=True)]


def test_no_interval_in_any_table_leaves_its_quantitys_range(smoke_run):
    out, _ = smoke_run
    checked, outside = 0, []
    for f in sorted((out / "smoke").glob("*/*.csv")):
        for metric, lo, hi in _intervals(pd.read_csv(f, comment="#")):
            low, high = tables.value_range(metric)
            checked += 1
            if (low is not None and lo < low) or (high is not None and hi > high) or lo > hi:
                outside.append(f"{f.parent.name}/{f.name}: {metric} [{lo}, {hi}]")
    assert checked > 100 and outside == []


def test_manifest_and_report(smoke_run):
    out, _ = smoke_run
    manifest = json.loads((out / "smoke" / "manifest.json").read_text())["runs"]
    rec = manifest["fig_3_2"]
    for key in ("params", "budget", "seeds", "git_commit", "git_dirty", "versions", "device",
                "started", "ended", "seconds", "status", "cache_key"):
        assert key in rec, key
    assert rec["seeds"] == [0, 1, 2] and rec["status"] == "ok"
    report = (out / "smoke" / "README.md").read_text()
    for a in REGISTRY:
        assert f"## {a.id}" in report and f"({a.id}/{a.id}.ipynb)" in report
    assert "smoke budget" in report and "**Claims**" in report


def test_second_run_is_cached(smoke_run):
    out, _ = smoke_run
    t0 = time.time()
    readers = [a.id for a in REGISTRY if a.reads_results]  # they re-read, never cached
    p = runner.plan("smoke", out, only=[a.id for a in REGISTRY if not a.reads_results])
    assert p.tasks == [] and len(p.cached) == len(REGISTRY) - len(readers)
    statuses = runner.execute_plan(p, quiet=True)
    assert set(statuses.values()) == {"cached"}
    assert time.time() - t0 < 10
    assert [t.artefact for t in runner.plan("smoke", out).tasks] == readers
    # A changed parameter is not the same run.
    p = runner.plan("smoke", out, only=["fig_3_2"], extra={"adam_lr": 0.2})
    assert [t.artefact for t in p.tasks] == ["fig_3_2"]


# ----- failures ------------------------------------------------------------------------------
def _flaky_notebook(path: Path) -> None:
    nb = nbformat.v4.new_notebook()
    params = nbformat.v4.new_code_cell('budget = "smoke"\nseeds = None\ndevice = "auto"\n'
                                       "fail = False")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell(
        "import json, os, pathlib\nout = pathlib.Path(os.environ['THESIS_OUTPUT_DIR'])\n"
        "(out / 'table.csv').write_text('good\\n')\n"
        "(out / 'run.json').write_text(json.dumps({'artefact': 'flaky'}))"),
        nbformat.v4.new_code_cell("if fail:\n    raise RuntimeError('deliberate failure')")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nbformat.write(nb, path)


def test_failure_is_isolated_and_keeps_good_results(tmp_path):
    nb = tmp_path / "flaky.ipynb"
    _flaky_notebook(nb)
    reg = Registry((Artefact("flaky", str(nb), "flaky", "§0",
                             params=(Param("fail", "bool", False, "fail on purpose"),)),
                    REGISTRY.get("table_7_1")))
    out = tmp_path / "out"
    first = runner.execute_plan(runner.plan("smoke", out, registry=reg), quiet=True,
                                registry=reg)
    assert first == {"flaky": "ok", "table_7_1": "ok"}
    good = (out / "smoke" / "flaky" / "table.csv").read_text()
    p = runner.plan("smoke", out, registry=reg, extra={"fail": True}, force=True)
    second = runner.execute_plan(p, quiet=True, registry=reg)
    assert second == {"flaky": "failed", "table_7_1": "ok"}  # the other one still ran
    assert (out / "smoke" / "flaky" / "table.csv").read_text() == good  # never overwritten
    rec = json.loads((out / "smoke" / "manifest.json").read_text())["runs"]["flaky"]
    assert rec["error"]["ename"] == "RuntimeError" and rec["error"]["cell"] == 3
    assert rec["error"]["code_cell"] == 3 and rec["error"]["cell_source"] == "if fail:"
    kept = out / "smoke" / FAILED / "flaky.ipynb"
    assert kept.exists() and "deliberate failure" in kept.read_text()
    assert (out / "smoke" / FAILED / "flaky.log").exists()
    assert "failed" in (out / "smoke" / "README.md").read_text()
    # The batch's exit code says something failed.
    assert runner.run("smoke", out, registry=reg, extra={"fail": True}, quiet=True) == 1


def test_cli_runs_selected_notebook_with_parameters(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "thesis_lib.run", "--out", str(tmp_path), "--only", "fig_3_2",
         "-p", "learning_rates=[0.1]", "-p", "adam_lr=0.1", "--quiet"],
        capture_output=True, text=True, cwd=REPO_ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "fig_3_2" in proc.stderr and "ok" in proc.stderr
    rec = json.loads((tmp_path / "smoke" / "manifest.json").read_text())["runs"]["fig_3_2"]
    assert rec["params"]["learning_rates"] == [0.1] and rec["params"]["adam_lr"] == 0.1


def test_notebook_itself_rejects_unknown_parameter(tmp_path, monkeypatch):
    """Papermill alone only warns about unknown names; the notebook refuses them."""
    monkeypatch.setenv("THESIS_OUTPUT_DIR", str(tmp_path / "out"))
    with pytest.raises(pm.PapermillExecutionError) as err:
        pm.execute_notebook(str(REGISTRY.get("table_7_1").path), str(tmp_path / "o.ipynb"),
                            parameters={"seedz": [1]}, kernel_name="python3",
                            cwd=str(REPO_ROOT), progress_bar=False)
    assert err.value.ename == "ParameterError" and "seedz" in err.value.evalue
    assert not (tmp_path / "out").exists()


# ----- kill and resume -----------------------------------------------------------------------
def test_kill_mid_batch_then_resume(tmp_path):
    ids = ["table_7_1", "table_4_1", "table_7_2", "eq_7_6"]
    cmd = [sys.executable, "-m", "thesis_lib.run", "--out", str(tmp_path), "--jobs", "1",
           "--quiet", "--only", *ids]
    proc = subprocess.Popen(cmd, cwd=REPO_ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    manifest = tmp_path / "smoke" / "manifest.json"
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None:
        if manifest.exists() and json.loads(manifest.read_text())["runs"]:
            break
        time.sleep(0.2)
    assert proc.poll() is None, "the batch finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = json.loads(manifest.read_text())["runs"]
    assert 1 <= len(done) < len(ids)
    assert not _partial_files(tmp_path)
    for a in ids:  # every artefact folder that exists is complete
        folder = tmp_path / "smoke" / a
        if folder.exists():
            assert (folder / "run.json").exists() and a in done

    rerun = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    for a in done:
        assert any(a in line and "cached" in line for line in rerun.stderr.splitlines())
    runs = json.loads(manifest.read_text())["runs"]
    assert {a: runs[a]["status"] for a in ids} == dict.fromkeys(ids, "ok")
    assert not _partial_files(tmp_path)


# ----- Dask ----------------------------------------------------------------------------------
def test_dask_scheduler(tmp_path):
    from dask.distributed import LocalCluster

    ids = ["table_7_1", "eq_7_6", "table_4_1"]
    # Several threads per worker: tasks running side by side must not share anything.
    with LocalCluster(n_workers=1, threads_per_worker=3, processes=True,
                      dashboard_address=None) as cluster:
        p = runner.plan("smoke", tmp_path, only=ids)
        statuses = runner.execute_plan(p, scheduler=cluster.scheduler_address, quiet=True)
    assert statuses == dict.fromkeys(ids, "ok")
    runs = json.loads((tmp_path / "smoke" / "manifest.json").read_text())["runs"]
    for a in ids:
        assert runs[a]["executor"].startswith("tcp://")
        info = json.loads((tmp_path / "smoke" / a / "run.json").read_text())
        assert info["artefact"] == a and (tmp_path / "smoke" / a / "table.csv").exists()
    assert (tmp_path / "smoke" / "table_7_1" / "entropy_to_horizon.png").exists()


# ----- determinism ---------------------------------------------------------------------------
def test_seeded_notebook_is_deterministic(tmp_path, smoke_run):
    out, _ = smoke_run
    again = tmp_path / "again"
    statuses = runner.execute_plan(runner.plan("smoke", again, only=["fig_3_2"]), quiet=True)
    assert statuses == {"fig_3_2": "ok"}
    first = (out / "smoke" / "fig_3_2" / "table.csv").read_bytes()
    assert (again / "smoke" / "fig_3_2" / "table.csv").read_bytes() == first
    # ... and a different seed gives a different table (the check can fail).
    other = tmp_path / "other"
    runner.execute_plan(runner.plan("smoke", other, only=["fig_3_2"], seeds=[7, 8, 9]),
                        quiet=True)
    assert (other / "smoke" / "fig_3_2" / "table.csv").read_bytes() != first


# ----- robustness ----------------------------------------------------------------------------
def test_relative_out_and_moved_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert runner.run("smoke", "rel", only=["table_7_1"], quiet=True) == 0
    assert (tmp_path / "rel" / "smoke" / "README.md").exists()
    shutil.copytree(tmp_path / "rel", tmp_path / "moved")
    p = runner.plan("smoke", Path("moved"), only=["table_7_1"])
    assert len(p.cached) == 1
    assert runner.execute_plan(p, quiet=True) == {"table_7_1": "cached"}
    assert "(table_7_1/table_7_1.ipynb)" in (tmp_path / "moved/smoke/README.md").read_text()


def test_cache_notices_missing_outputs_and_bad_manifest(tmp_path):
    assert runner.run("smoke", tmp_path, only=["table_7_1"], quiet=True) == 0
    (tmp_path / "smoke" / "table_7_1" / "table.csv").unlink()
    assert len(runner.plan("smoke", tmp_path, only=["table_7_1"]).tasks) == 1
    (tmp_path / "smoke" / "manifest.json").write_text("[1, 2]")
    with pytest.warns(UserWarning, match="unreadable"):
        p = runner.plan("smoke", tmp_path, only=["table_7_1"])
    assert len(p.tasks) == 1 and (tmp_path / "smoke" / "manifest.json.unreadable").exists()


def test_one_batch_at_a_time(tmp_path):
    budget_dir = tmp_path / "smoke"
    budget_dir.mkdir()
    with open(budget_dir / ".lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        with pytest.raises(RuntimeError, match="another batch is writing"):
            runner.execute_plan(runner.plan("smoke", tmp_path, only=["table_7_1"]),
                                quiet=True)
    assert not (budget_dir / "table_7_1").exists()


def test_sigterm_stops_the_notebooks(tmp_path):
    cmd = [sys.executable, "-m", "thesis_lib.run", "--out", str(tmp_path), "--quiet",
           "--jobs", "2", "--only", "table_7_1", "table_4_1"]
    proc = subprocess.Popen(cmd, cwd=REPO_ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    staging = tmp_path / "smoke" / STAGING
    deadline = time.time() + 60
    while time.time() < deadline and not (staging.exists() and any(staging.iterdir())):
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) != 0
    time.sleep(3)  # a notebook process left running would now swap its results in
    assert not (tmp_path / "smoke" / "table_7_1").exists()
    assert not (tmp_path / "smoke" / "table_4_1").exists()


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    p = runner.plan("smoke", tmp_path, only=["table_7_1"])
    with pytest.raises(RuntimeError, match="cannot reach the Dask scheduler"):
        runner.execute_plan(p, scheduler="tcp://127.0.0.1:9", quiet=True, connect_timeout=3)


def test_a_stopped_runner_starts_no_child_and_keeps_no_late_result(tmp_path, monkeypatch):
    """The class behind a notebook that finished after SIGTERM: its thread was between two
    steps when the stop came (starting its child, or swapping its result in)."""
    from thesis_lib.batch import execute as ex

    with open(tmp_path / "log", "w") as log:
        try:
            ex.terminate_children()
            with pytest.raises(ex.Stopped, match="not started"):
                ex.run_child([sys.executable, "-c", "pass"], dict(os.environ), log)
            ex.allow_children()
            assert ex.run_child([sys.executable, "-c", "pass"], dict(os.environ), log) == 0
            # a notebook whose child finished just as the runner stopped: nothing is swapped in
            task = runner.plan("smoke", tmp_path, only=["table_7_1"]).tasks[0]
            real = ex.run_child

            def finish_then_stop(*a, **kw):
                rc = real(*a, **kw)
                ex.terminate_children()
                return rc

            monkeypatch.setattr(ex, "run_child", finish_then_stop)
            with pytest.raises(ex.Stopped, match="not kept"):
                ex.execute(task)
            assert not task.final_dir.exists()
            assert not any((task.budget_dir / STAGING).iterdir())
        finally:
            ex.allow_children()
