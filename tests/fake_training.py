"""A stand-in training run for the runner's tests: a counter that steps at a set pace, saves
resumable parts, reports progress and fails on request. It keeps a real trainer's contract
(:class:`~thesis_lib.foundation.cache.CachedRun`, parts,
:class:`~thesis_lib.foundation.progress.Progress`) in
a few lines, so the tests control how long a run takes. Its result depends only on the steps
and the seed, whether or not the run was resumed."""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from thesis_lib.foundation.cache import CachedRun
from thesis_lib.foundation.outputs import write_json
from thesis_lib.foundation.progress import Progress
from thesis_lib.foundation.settings import ExperimentSettings, same_for_all
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in

SETTINGS = same_for_all(ExperimentSettings(seeds=2))


def train_counter(steps: int, seed: int, checkpoint: Path, step_seconds: float = 0.0,
                  save_every: int = 10, fail: bool = False, device: str = "cpu"
                  ) -> dict[str, Any]:
    run = CachedRun(Path(checkpoint).with_suffix(""),
                    {"steps": steps, "seed": seed, "fail": fail}, ["thesis_lib.foundation.cache"])
    with run.locked():
        if run.finished(".out"):
            return json.loads(run.path(".out").read_text())
        run.begin(outputs=(".out",))
        parts = sorted(run.parts.glob("part_*_steps.json"),
                       key=lambda p: int(p.name.split("_")[1])) if run.parts.is_dir() else []
        state = json.loads(parts[-1].read_text()) if parts else {"step": 0, "value": seed}
        start, value = state["step"], state["value"]
        progress, t0 = Progress(steps, start, every_s=0.1), time.perf_counter()
        for i in range(start, steps):
            if fail and i == steps // 2:
                raise RuntimeError("deliberate training failure")
            time.sleep(step_seconds)
            value = (value * 31 + seed + i) % 1_000_003
            if (i + 1) % save_every == 0:
                write_json(run.parts / f"part_{i + 1}_steps.json", {"step": i + 1,
                                                                    "value": value})
            progress.update(i + 1)
        progress.close(steps)
        result = {"value": value, "steps": steps, "seed": seed}
        write_json(run.path(".out"), result)
        run.finish(train_seconds=time.perf_counter() - t0, resumed_at=start or None)
    return result


def declare(seed: int, params: Mapping[str, Any], store: Path) -> TrainingRun:
    settings = {"steps": params["steps"], "seed": seed, "fail": params["fail"]}
    ckpt = checkpoint_in(store, f"counter-s{seed}", settings, ".out")
    return TrainingRun(f"counter-s{seed}", ckpt, train_counter,
                       {**settings, "checkpoint": ckpt, "step_seconds": params["step_seconds"]},
                       params["steps"], "counter")


def counter_runs(params: Mapping[str, Any], preset: ExperimentSettings, seeds: Sequence[int],
                 store: Path) -> list[TrainingRun]:
    return [declare(seed, params, store) for seed in seeds]
