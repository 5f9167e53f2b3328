"""How many epochs chapter 6's next-state predictors train before their validation loss
stops improving: the measurement the ``medium`` budget of chapter 6 is sized by (issue 35).

    PYTHONPATH=src .venv/bin/python benchmarks/epochs_to_convergence.py --jobs 2
    PYTHONPATH=src .venv/bin/python benchmarks/epochs_to_convergence.py \\
        --studies ch6_socnav_prediction --models gru cglstm --seeds 0 1 2 3 4

Every run is one the batch trains, through the study's own ``train`` (so what is measured
is what the notebooks train), with the epoch cap raised to ``--max-epochs`` and ``full``'s
early-stopping patience (``--patience``):

- ``ch6_falling_ball``: Tables 6.4/6.5 (their default models on their default set, every
  ``k`` of ``KS``: the one-step model and the direct ones) and Fig 6.9 (its default models
  on its default sets, ``k`` = 1), at ``SEEDED[--data-budget]``'s datasets;
- ``ch6_socnav_prediction``: Table 6.9's default models on the four-human rollouts of its
  notebook, ``SETTINGS[--data-budget].episodes`` of them.

The other training settings (batch, learning rate, validation share, sizes) are
``--budget``'s. Each run is a process of its own with one torch thread (the CGLSTM kernel
built before the clock starts); its CPU seconds (``time.process_time``) cover the training
call, validation included, and its CPU seconds per epoch are the median over its epochs
(each with its validation), which leaves out the first epoch's start-up. Each run's row
is written to ``data/measured/epochs_to_convergence.csv`` as it finishes, under a file
lock, keeping the other rows (a run measured again replaces its row), so a killed
measurement keeps what it measured; runs already in the file are skipped unless
``--again``.
:func:`thesis_lib.experiments.convergence.medium_epochs` turns the file into ``medium``'s
epochs per study.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from bench_tools import commit
from bench_tools import machine as where

from thesis_lib.experiments.convergence import COLUMNS, EPOCHS_FILE, RUN_KEY, STUDIES

OUT = EPOCHS_FILE


# -- what is trained ---------------------------------------------------------------------------
def _defaults(study: str, artefact: str) -> dict[str, Any]:
    """The notebook parameters' defaults of ``artefact`` (what the batch runs)."""
    import importlib

    arts = importlib.import_module(f"thesis_lib.experiments.{study}.artefacts").ARTEFACTS
    art = next(a for a in arts if a.id == artefact)
    return {p.name: p.default for p in art.params}


def runs(studies: list[str], seeds: list[int], *, budget: str = "small",
         data_budget: str | None = None, max_epochs: int = 200, patience: int = 10,
         models: list[str] | None = None) -> list[dict[str, Any]]:
    """One job per training run the studies' seeded artefacts make (see the module's
    docstring), for every seed; ``models`` keeps only those models."""
    from thesis_lib.experiments import ch6_falling_ball as fb

    common = {"budget": budget, "data_budget": data_budget or budget,
              "max_epochs": max_epochs, "patience": patience}
    trained: dict[tuple[str, str, str, int], list[str]] = {}  # run -> its artefacts
    if "ch6_falling_ball" in studies:
        tables = _defaults("ch6_falling_ball", "tables_6_4_6_5")
        for name in tables["models"]:
            for k in fb.KS:
                trained.setdefault(("ch6_falling_ball", tables["dataset"], name, k),
                                   []).append("tables_6_4_6_5")
        fig = _defaults("ch6_falling_ball", "fig_6_9")
        for ds in fig["datasets"]:
            for name in fig["models"]:
                trained.setdefault(("ch6_falling_ball", ds, name, 1), []).append("fig_6_9")
    if "ch6_socnav_prediction" in studies:
        for name in _defaults("ch6_socnav_prediction", "table_6_9")["models"]:
            trained[("ch6_socnav_prediction", "rollouts", name, 1)] = ["table_6_9"]
    unknown = set(studies) - set(STUDIES)
    if unknown:
        raise ValueError(f"unknown studies {sorted(unknown)}; valid: {', '.join(STUDIES)}")
    return [{"study": s, "dataset": ds, "model": m, "k": k, "seed": seed, **common,
             "artefacts": " ".join(arts)}
            for (s, ds, m, k), arts in trained.items() if models is None or m in models
            for seed in seeds]


def socnav_rollouts(data_budget: str, cache_dir: Path | None = None):
    """Table 6.9's episodes at ``data_budget`` (its notebook's world and seed, as the study
    declares them: :func:`ch6_socnav_prediction.rollout_spec`)."""
    from thesis_lib.data.socnav_rollouts import load
    from thesis_lib.experiments.ch6_socnav_prediction import SETTINGS, rollout_spec

    return load(rollout_spec(SETTINGS[data_budget].episodes), cache_dir=cache_dir)


def _prepare(job: dict[str, Any], cache_dir: Path | None):
    """The data, settings and trainer of ``job``: ``(train(progress), training windows)``,
    ``progress`` wrapping the trainer's epoch loop."""
    cap = {"epochs": job["max_epochs"], "patience": job["patience"]}
    if job["study"] == "ch6_falling_ball":
        from thesis_lib.data.falling_ball import load
        from thesis_lib.experiments import ch6_falling_ball as fb

        data = load(fb.SEEDED[job["data_budget"]].data, cache_dir=cache_dir)
        settings = fb.SEEDED[job["budget"]].train.replace(**cap)
        windows = len(data.dataset(job["dataset"]))  # less its validation share, as _fit
        windows -= max(1, int(round(settings.val_fraction * windows)))
        return (lambda progress: fb.train(job["model"], job["dataset"], job["seed"], data,
                                          settings, k=job["k"], progress=progress)), windows
    from thesis_lib.experiments import ch6_socnav_prediction as sp

    data = socnav_rollouts(job["data_budget"], cache_dir)
    settings = sp.SETTINGS[job["budget"]].train.replace(**cap)
    train_eps, _, _ = sp.split(data, settings.val_fraction, settings.context)
    windows = len(data.windows(settings.context, train_eps)[0])
    return (lambda progress: sp.train(job["model"], job["seed"], data, settings,
                                      progress=progress)), windows


def machine() -> dict[str, Any]:
    """Where and when: the commit (``+dirty``: src or benchmarks had uncommitted changes),
    host, CPU model, cores, the date."""
    return {"commit": commit(paths=("src", "benchmarks")), **where(),
            "measured": datetime.date.today().isoformat()}


def measure(job: dict[str, Any], out: Path = OUT, cache_dir: Path | None = None
            ) -> dict[str, Any]:
    """Train ``job`` (one of :func:`runs`) on one torch thread and write its row to
    ``out``; the row."""
    import torch

    from thesis_lib.models.cosine_gate import fused_kernels
    from thesis_lib.training import stopped_improving

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        fused_kernels()  # built (once per code version) before the clock starts
        train, windows = _prepare(job, cache_dir)
        starts: list[float] = []  # the CPU clock as each epoch starts

        def clocked(epochs, desc=None):
            for epoch in epochs:
                starts.append(time.process_time())
                yield epoch

        c0, t0 = time.process_time(), time.perf_counter()
        fit = train(clocked)
        cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    finally:
        torch.set_num_threads(threads)
    h = fit.history
    # each epoch's CPU seconds, its validation included; the median is the steady rate
    per_epoch = statistics.median(b - a for a, b in zip(starts, [*starts[1:], c0 + cpu],
                                                         strict=True))
    row = {**{c: job[c] for c in RUN_KEY}, "artefacts": job.get("artefacts", ""),
           "train_windows": windows, "epochs_run": len(h.val_loss), "best_epoch": h.best_epoch,
           "best_val_loss": h.val_loss[h.best_epoch], "best_val_mae": h.val_metric[h.best_epoch],
           "stopped_early": h.stopped_early, "stopped_improving": stopped_improving(h),
           "cpu_s": round(cpu, 2), "cpu_s_per_epoch": round(per_epoch, 3),
           "train_wall_s": round(wall, 2), **machine()}
    save([row], out)
    return row


def save(rows: list[dict[str, Any]], out: Path) -> None:
    """Put ``rows`` into ``out``, replacing the rows of the same runs (:data:`RUN_KEY`) and
    keeping the others; one writer at a time."""
    import fcntl

    import pandas as pd

    from thesis_lib.foundation.outputs import atomic_write

    new = pd.DataFrame(rows, columns=list(COLUMNS))
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(Path(tempfile.gettempdir()) / f"{out.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        old = pd.read_csv(out) if out.exists() else pd.DataFrame(columns=list(COLUMNS))
        keys = list(RUN_KEY)
        redone = old.set_index(keys).index.isin(new.set_index(keys).index)
        table = pd.concat([old[~redone], new] if len(old[~redone]) else [new])
        table = table.sort_values(["study", "data_budget", "dataset", "model", "k", "seed"])
        atomic_write(out, lambda p: table.to_csv(p, index=False))


def measured_runs(out: Path) -> set[tuple]:
    """The :data:`RUN_KEY` of every run already in ``out``."""
    import pandas as pd

    if not out.exists():
        return set()
    table = pd.read_csv(out)
    return {tuple(r) for r in table[list(RUN_KEY)].astype(str).itertuples(index=False)}


def _in_process(job: dict[str, Any], out: Path) -> dict[str, Any]:
    """Measure ``job`` in a fresh interpreter (one torch thread, its own CPU clock)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, __file__, "--worker", json.dumps(job),
                           "--out", str(out)], env=env, check=True, stdout=subprocess.PIPE,
                          text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--studies", nargs="+", default=list(STUDIES), choices=list(STUDIES))
    ap.add_argument("--models", nargs="+", help="only these models (default: every one)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--budget", default="small", help="whose training settings")
    ap.add_argument("--data-budget", help="whose data sizes (default: --budget's)")
    ap.add_argument("--max-epochs", type=int, default=200, help="the epoch cap")
    ap.add_argument("--patience", type=int, default=None,
                    help="early stopping's patience (default: full's)")
    ap.add_argument("--jobs", type=int, default=1, help="runs at a time, one core each")
    ap.add_argument("--again", action="store_true", help="measure runs already in the file")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(measure(json.loads(a.worker), a.out), default=str))
        return
    from thesis_lib.experiments.ch6_falling_ball import SEEDED

    patience = a.patience if a.patience is not None else SEEDED["full"].train.patience
    jobs = runs(a.studies, a.seeds, budget=a.budget, data_budget=a.data_budget,
                max_epochs=a.max_epochs, patience=patience, models=a.models)
    done = set() if a.again else measured_runs(a.out)
    todo = [j for j in jobs if tuple(str(j[c]) for c in RUN_KEY) not in done]
    print(f"{len(todo)} of {len(jobs)} run(s) to measure", file=sys.stderr, flush=True)

    def one(job: dict[str, Any]) -> dict[str, Any]:
        row = _in_process(job, a.out)
        print(f"{job['study']} {job['dataset']} {job['model']} k{job['k']} s{job['seed']}: "
              f"best epoch {row['best_epoch']} of {row['epochs_run']} "
              f"(stopped early: {row['stopped_early']}), {row['cpu_s_per_epoch']:.2f} CPU s "
              "per epoch", file=sys.stderr, flush=True)
        return row

    with ThreadPoolExecutor(a.jobs) as pool:
        finished = list(pool.map(one, todo))
    print(f"wrote {len(finished)} run(s) to {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
