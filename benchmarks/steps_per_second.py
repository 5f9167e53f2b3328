"""Steps per second of every training-run family at a budget, measured on this machine: the
reference rates ``python -m thesis_lib.run --plan`` estimates CPU-hours from.

    .venv/bin/python benchmarks/steps_per_second.py --budget full --seconds 120 --jobs 2
    .venv/bin/python benchmarks/steps_per_second.py --budget full --match dreamer --seconds 300

For each family (model, environment, sizes) the first declared run trains in a scratch
store for ``--seconds``, in a child process with one torch thread, exactly as the batch
runner trains it (``thesis_lib.batch.training``); its progress file and its CPU time (user +
system, from ``/proc``) are sampled every second, and the rate is its steps per CPU-second
over the last 40 % of that time (past the random warm-up when the warm-up is shorter): one
core's rate, even on a machine that other work shares (then give it more ``--seconds``). A
run that finishes sooner is rated over its whole run. The world model of a chapter-5 agent
is trained at its smallest size budget (the same networks, so the same cost per step, in
seconds instead of hours). Chapter 6's predictors count epochs (their runs' ``unit``), so
their rate is epochs per CPU-second; give a family at least a few of its epochs' time.
Writes ``data/measured/steps_per_second.csv``,
keeping the rows of other budgets; families that report no progress in time are left out
and ``--plan`` counts their runs as unmeasured.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import os
import pickle
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
from bench_tools import machine_line

from thesis_lib.batch.costs import RATE_COLUMNS, RATES_FILE
from thesis_lib.batch.training import RunTask
from thesis_lib.foundation import progress
from thesis_lib.foundation.paths import REPO_ROOT, TORCH_THREADS_ENV
from thesis_lib.foundation.training_runs import TrainingRun, unique
from thesis_lib.run import _param
from thesis_lib.workbook.registry import REGISTRY

TAIL = 0.4  # the share of the time, at the end, that the rate is measured over


def rerooted(run: TrainingRun, old: Path, new: Path) -> TrainingRun:
    """``run`` with every path under ``old`` (its checkpoint, a store) moved under ``new``,
    and a chapter-5 world model at its cheapest settings."""
    def move(v):
        return new / Path(v).relative_to(old) if isinstance(v, Path) and \
            Path(v).is_relative_to(old) else v
    kwargs = {k: move(v) for k, v in run.kwargs.items()}
    wm = kwargs.get("world_model_settings")
    if wm is not None:
        kwargs["world_model_settings"] = dataclasses.replace(
            wm, episodes=10, vae=wm.vae.replace(epochs=1), lstm=wm.lstm.replace(epochs=1))
    return dataclasses.replace(run, checkpoint=move(run.checkpoint), kwargs=kwargs)


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU seconds of process ``pid`` so far (``/proc``), None once gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def measure(run: TrainingRun, seconds: float) -> dict:
    """Train ``run`` for up to ``seconds`` and return its family's row."""
    task = RunTask(run, "cpu")
    run.stem.parent.mkdir(parents=True, exist_ok=True)
    pkl = run.stem.with_name(run.stem.name + "_task.pkl")
    pkl.write_bytes(pickle.dumps(task))
    env = {**os.environ, progress.PROGRESS_ENV: str(run.progress_file),
           TORCH_THREADS_ENV: "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    result = run.stem.with_name(run.stem.name + "_result.json")  # the child writes it
    proc = subprocess.Popen([sys.executable, "-m", "thesis_lib.batch.training", str(pkl),
                             str(result)],
                            cwd=REPO_ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    samples, t0, last = [], time.time(), None
    while time.time() - t0 < seconds and proc.poll() is None:
        time.sleep(1.0)
        p, cpu = progress.read(run.progress_file), cpu_seconds(proc.pid)
        if p and cpu is not None and p["updated"] != last:  # a fresh count: pair it now
            samples.append((cpu, p["steps"]))
            last = p["updated"]
    proc.kill()
    proc.wait()
    samples = sorted(set(samples))
    rate = float("nan")
    if len(samples) >= 2:
        t_end, s_end = samples[-1]
        start = [s for s in samples if s[0] <= t_end - TAIL * (t_end - samples[0][0])]
        t_a, s_a = start[-1] if start else samples[0]
        if t_end > t_a and s_end > s_a:
            rate = (s_end - s_a) / (t_end - t_a)
    print(f"  {run.family:<48} {rate:>9.2f} {run.unit}/s  ({len(samples)} samples)", flush=True)
    return {"family": run.family, "steps_per_second": rate}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--budget", default="full")
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", nargs="*", help="artefact ids (default: every one with runs)")
    ap.add_argument("--match", default="", help="only families whose name contains this")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                    help="a notebook parameter (YAML value) for the artefacts that take it, "
                         "e.g. models=[dreamer_gru,dreamer_cglstm]")
    ap.add_argument("--out", type=Path, default=RATES_FILE)
    a = ap.parse_args()
    store = Path("/nonexistent-store")
    runs = []
    extra = dict(_param(p) for p in a.param)
    for art in REGISTRY.select(a.only):
        if art.runs and a.budget in art.budgets:
            mine = {k: v for k, v in extra.items() if k in {q.name for q in art.params}}
            runs += art.training_runs(art.validate({"budget": a.budget, **mine}), store)
    first: dict[str, TrainingRun] = {}
    for r in unique(runs):
        if a.match in r.family:
            first.setdefault(r.family, r)
    print(f"{len(first)} families at {a.budget}, {a.seconds:g} s each, {a.jobs} at a time")
    with tempfile.TemporaryDirectory(prefix="steps_per_second_") as scratch:
        todo = [rerooted(r, store, Path(scratch)) for r in first.values()]
        with ThreadPoolExecutor(a.jobs) as pool:
            rows = list(pool.map(lambda r: measure(r, a.seconds), todo))
    new = pd.DataFrame(rows).dropna().round({"steps_per_second": 2}).assign(
        budget=a.budget, machine=machine_line(), measured=datetime.date.today().isoformat())
    old = pd.read_csv(a.out) if a.out.exists() else pd.DataFrame(columns=RATE_COLUMNS)
    keep = old[~((old["budget"] == a.budget) & old["family"].isin(new["family"]))]
    table = pd.concat([keep, new[list(RATE_COLUMNS)]], ignore_index=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    table.sort_values(["budget", "family"]).to_csv(a.out, index=False)
    print(f"wrote {a.out} ({len(new)} families measured)")


if __name__ == "__main__":
    main()
