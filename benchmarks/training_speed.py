"""Training speed of the chapter-7 models, side by side, optionally against an older commit.

    PYTHONPATH=src .venv/bin/python benchmarks/training_speed.py --steps 15000 \\
        --dreamer-updates 10 [--sb3] [--baseline c0125cc] [--repeat 2] [--json out.json]
    PYTHONPATH=src .venv/bin/python benchmarks/training_speed.py --budget full \\
        --steps 3000 --models sac sac_cglstm_fixed sac_cglstm_adaptive --dreamer-cells \\
        --baseline a86ac66 --repeat 2

Measures, at the LunarLander settings of Tables 7.3/7.4 at ``--budget`` (default ``small``,
``experiments.ch7_comparison.LUNARLANDER``), each in a fresh subprocess with one torch
thread:

- plain SAC and SAC + CGLSTM (Fixed Horizon 8) through ``ch7_comparison.train_model``:
  training env steps per second over ``--steps`` steps after the budget's warm-up (its
  ``learning_starts``, random actions and no updates: the run trains warm-up + steps, the
  clocks start when the warm-up ends and stop at the last step, before the run is saved),
  per wall and per CPU second (on a shared machine the CPU time is the steadier of the
  two), and the hybrid / SAC ratio of CPU time per step, against the target of at most 2
  (``--models`` adds ``sac_cglstm_adaptive``, ``td3``, ...);
- one DreamerV3 update (world model + actor-critic) at ``DREAMER["small"]`` (train ratio
  128) on continuous LunarLander, the comparison's setting: the median CPU seconds of
  ``--dreamer-updates`` updates after a replay of random steps, per RSSM cell;
- with ``--sb3``: our SAC, TD3, DDPG and PPO through ``sb3_runs.train`` (its checkpoint and
  curve callbacks included) beside plain SB3 (``SAC("MlpPolicy", env).learn(n)``) with the
  same hyper-parameters, at net_arch [64, 64] and [256, 256].

``--baseline REV`` runs every measurement a second time on a ``git worktree`` of ``REV``
(made under ``--worktrees`` if missing), the two alternating ``--repeat`` times, and prints
the ratios new / old: old "today" numbers from the same run, on the same loaded machine.
The results go to ``--csv`` (default ``data/measured/training_speed.csv``, its columns in
``data/measured/README.md``): one row per measurement and budget, replacing the rows of
the same measurement and budget and keeping the others.
The targets: the hybrid's training at most 2 x plain SAC's; a DreamerV3 update at most
half of the baseline's. Each code version keeps its compiled CGLSTM kernel in its own
folder (``THESIS_EXTENSIONS_DIR``), so the two never rebuild each other's.
"""

from __future__ import annotations

import argparse
import datetime
import json
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from bench_tools import REPO, commit, machine, run_worker, worktree

CSV = REPO / "data" / "measured" / "training_speed.csv"
COLUMNS = ("measurement", "budget", "unit", "old", "new", "ratio", "old_hybrid_sac_ratio",
           "hybrid_sac_ratio", "target", "met", "steps", "repeat", "baseline", "commit",
           "machine", "cpu", "cores", "measured")
HYBRID_TARGET = 2.0  # the hybrid's training time at most 2 x plain SAC's
DREAMER_TARGET = 0.5  # one DreamerV3 update at most half of the baseline's


# -- the measurements (run in a worker subprocess, on whichever code PYTHONPATH names) -----
def warmup(settings: Any, key: str) -> int:
    """The random steps before a model's first update at ``settings`` (SAC's and, for a
    hybrid, its predictor's ``learning_starts``)."""
    starts = [int(getattr(settings.sac, "learning_starts", 0))]
    if key.startswith("sac_cglstm"):
        starts.append(int(dict(settings.trainer).get("learning_starts", 0)))
    return max(starts)


def _train(key: str, steps: int, seed: int, budget: str = "small") -> dict[str, float]:
    from stable_baselines3.common.callbacks import BaseCallback

    from thesis_lib.experiments import ch7_comparison as c

    settings = c.LUNARLANDER[budget]
    start = warmup(settings, key)
    first, last = max(start, 1), start + steps  # SB3 counts the first step as 1
    marks: dict[int, tuple[float, float]] = {}
    on_step = BaseCallback.on_step

    def timed(self: BaseCallback) -> bool:  # the clocks at the warm-up's end and the last step
        n = self.model.num_timesteps
        if n in (first, last) and n not in marks:
            marks[n] = (time.process_time(), time.perf_counter())
        return on_step(self)

    BaseCallback.on_step = timed  # this worker process only
    with tempfile.TemporaryDirectory() as folder:
        c.train_model(key, c.ENVIRONMENTS["lunarlander"], start + steps, seed, folder, settings)
    if set(marks) != {first, last}:
        raise RuntimeError(f"{key} trains without SB3 callbacks: its steps cannot be timed")
    (c0, w0), (c1, w1), n = marks[first], marks[last], last - first
    return {"wall_s": w1 - w0, "cpu_s": c1 - c0, "steps_per_s": n / (w1 - w0),
            "steps_per_cpu_s": n / (c1 - c0)}


def _sb3(algo: str, steps: int, seed: int, net: list[int], ours: bool) -> dict[str, float]:
    import gymnasium as gym
    import numpy as np
    import stable_baselines3 as sb3
    from stable_baselines3.common.noise import NormalActionNoise

    from thesis_lib.agents import sb3_runs
    from thesis_lib.experiments import ch7_comparison as c

    env_def = c.ENVIRONMENTS["lunarlander"]
    kwargs = c.baseline_kwargs(algo.lower(), c.LUNARLANDER["small"])
    kwargs["policy_kwargs"] = {"net_arch": net}
    if std := kwargs.pop("action_noise_std", None):
        n = env_def.make().action_space.shape[0]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n), np.full(n, float(std)))
    cpu = time.process_time()
    if ours:
        with tempfile.TemporaryDirectory() as folder:
            sb3_runs.train(algo, env_def.make, steps, seed, Path(folder) / "m.zip",
                           device="cpu", **kwargs)
            wall = sb3_runs.training_seconds(Path(folder) / "m.zip")
    else:
        model = getattr(sb3, algo)("MlpPolicy", gym.make(env_def.env_id, **env_def.env_kwargs),
                                   seed=seed, device="cpu", **kwargs)
        t0 = time.perf_counter()
        model.learn(steps)
        wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu
    return {"wall_s": wall, "cpu_s": cpu, "steps_per_s": steps / wall,
            "steps_per_cpu_s": steps / cpu}


def _dreamer(cell: str, updates: int, seed: int) -> dict[str, float]:
    from thesis_lib.agents.dreamer import DreamerV3
    from thesis_lib.experiments import ch7_comparison as c

    config = c.LUNARLANDER["small"].dreamer.replace(learning_starts=10**9)  # replay only
    agent = DreamerV3(c.ENVIRONMENTS["lunarlander"].make(), cell, config, seed=seed,
                      device="cpu")
    agent.learn(2_000)  # random steps into the replay; no update yet
    agent.train_step()  # warm-up
    cpu, wall = [], []
    for _ in range(updates):
        t0, c0 = time.perf_counter(), time.process_time()
        agent.train_step()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return {"update_cpu_s": statistics.median(cpu), "update_wall_s": statistics.median(wall)}


def worker(spec: dict[str, Any]) -> dict[str, float]:
    import torch

    from thesis_lib.models.cosine_gate import fused_kernels

    torch.set_num_threads(1)
    fused_kernels()  # built (once per code version) before any clock starts
    kind = spec["kind"]
    if kind == "train":
        return _train(spec["key"], spec["steps"], spec["seed"], spec.get("budget", "small"))
    if kind == "sb3":
        return _sb3(spec["algo"], spec["steps"], spec["seed"], spec["net"], spec["ours"])
    return _dreamer(spec["cell"], spec["updates"], spec["seed"])


# -- orchestration -------------------------------------------------------------------------
def specs(a: argparse.Namespace) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for key in a.models:
        out[key] = {"kind": "train", "key": key, "steps": a.steps, "seed": a.seed,
                    "budget": a.budget}
    for cell in a.dreamer_cells:
        out[f"dreamer_{cell} update"] = {"kind": "dreamer", "cell": cell,
                                         "updates": a.dreamer_updates, "seed": a.seed}
    if a.sb3:
        for net in ([64, 64], [256, 256]):
            for algo in ("SAC", "TD3", "DDPG", "PPO"):
                for ours in (True, False):
                    name = f"{algo} {net[0]}x{net[1]} {'ours' if ours else 'plain SB3'}"
                    out[name] = {"kind": "sb3", "algo": algo, "steps": a.sb3_steps,
                                 "seed": a.seed, "net": net, "ours": ours}
    return out


def _fmt(value: float | None, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def report(results: dict[str, dict[str, list[dict[str, float]]]], a: argparse.Namespace) -> None:
    def med(name: str, tree: str, field: str) -> float | None:
        runs = results.get(name, {}).get(tree, [])
        return statistics.median(r[field] for r in runs) if runs else None

    trees = ["new", *(["old"] if a.baseline else [])]
    print(f"\n{'measurement':<34}{'field':<16}" + "".join(f"{t:>12}" for t in trees)
          + ("     new/old" if a.baseline else ""))
    for name, by_tree in results.items():
        fields = list(next(iter(by_tree.values()))[0])
        for field in fields:
            vals = [med(name, t, field) for t in trees]
            line = f"{name:<34}{field:<16}" + "".join(f"{_fmt(v):>12}" for v in vals)
            if a.baseline and vals[0] and vals[1]:
                line += f"{vals[0] / vals[1]:>12.3f}"
            print(line)
    print("\ntargets")
    for tree in trees:
        for field in ("wall_s", "cpu_s"):
            sac, hyb = med("sac", tree, field), med("sac_cglstm_fixed", tree, field)
            if sac and hyb:
                met = "met" if hyb / sac <= HYBRID_TARGET else "NOT met"
                print(f"  [{tree}] fixed-8 hybrid / plain SAC training {field}: {hyb / sac:.2f}"
                      f" (target <= {HYBRID_TARGET}: {met})")
    if a.baseline:
        for cell in a.dreamer_cells:
            new = med(f"dreamer_{cell} update", "new", "update_cpu_s")
            old = med(f"dreamer_{cell} update", "old", "update_cpu_s")
            if new and old:
                print(f"  DreamerV3 ({cell}) update CPU s new / old: {new / old:.2f} (target <= "
                      f"{DREAMER_TARGET}: {'met' if new / old <= DREAMER_TARGET else 'NOT met'})")


def rows(results: dict[str, dict[str, list[dict[str, float]]]], a: argparse.Namespace
         ) -> list[dict[str, Any]]:
    """One row per measurement: the medians of old and new (steps per CPU second of
    training, or DreamerV3 updates per CPU second), new / old, and for a hybrid its CPU
    time per step over plain SAC's (old and new) against the target of at most 2."""
    def med(name: str, tree: str, field: str) -> float | None:
        runs = results.get(name, {}).get(tree, [])
        return statistics.median(r[field] for r in runs) if runs else None

    common = {"budget": a.budget, "steps": a.steps, "repeat": a.repeat,
              "baseline": a.baseline or "", "commit": commit(paths=("src", "benchmarks")),
              **machine(), "measured": datetime.date.today().isoformat()}
    out = []
    for name in results:
        dreamer = name.startswith("dreamer_")
        field = "update_cpu_s" if dreamer else "steps_per_cpu_s"
        old, new = med(name, "old", field), med(name, "new", field)
        if dreamer:  # updates per CPU second, so that new / old is a speed-up too
            old, new = (1 / old if old else None), (1 / new if new else None)
        row: dict[str, Any] = {"measurement": name,
                               "unit": "updates per CPU s" if dreamer else "env steps per CPU s",
                               "old": old, "new": new, "ratio": new / old if old and new else None,
                               "old_hybrid_sac_ratio": None, "hybrid_sac_ratio": None,
                               "target": "", "met": ""}
        if name.startswith("sac_cglstm"):
            for tree, col in (("old", "old_hybrid_sac_ratio"), ("new", "hybrid_sac_ratio")):
                sac, hyb = med("sac", tree, field), med(name, tree, field)
                row[col] = sac / hyb if sac and hyb else None
            if row["hybrid_sac_ratio"] is not None:
                row["target"] = f"hybrid / SAC CPU s per step <= {HYBRID_TARGET}"
                row["met"] = row["hybrid_sac_ratio"] <= HYBRID_TARGET
        elif dreamer and row["ratio"] is not None:
            row["target"] = f"update CPU s new / old <= {DREAMER_TARGET}"
            row["met"] = 1 / row["ratio"] <= DREAMER_TARGET
        out.append({**row, **common})
    return out


def write_csv(new_rows: list[dict[str, Any]], path: Path) -> None:
    """Write ``new_rows`` to ``path``, replacing its rows of the same measurement and
    budget and keeping the rest."""
    import pandas as pd

    new = pd.DataFrame(new_rows, columns=list(COLUMNS))
    if path.exists():
        old = pd.read_csv(path)
        same = old.set_index(["measurement", "budget"]).index.isin(
            new.set_index(["measurement", "budget"]).index)
        new = pd.concat([old[~same], new], ignore_index=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    new.sort_values(["budget", "measurement"]).round(4).to_csv(path, index=False)
    print(f"wrote {path}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--budget", default="small", help="the LUNARLANDER settings to train at")
    ap.add_argument("--steps", type=int, default=15_000,
                    help="env steps timed per training run, after the budget's warm-up")
    ap.add_argument("--models", nargs="*", default=["sac", "sac_cglstm_fixed"],
                    help="ch7_comparison model keys to train")
    ap.add_argument("--dreamer-updates", type=int, default=10)
    ap.add_argument("--dreamer-cells", nargs="*", default=["gru", "cglstm"])
    ap.add_argument("--sb3", action="store_true", help="also ours vs plain SB3, 4 algorithms")
    ap.add_argument("--sb3-steps", type=int, default=5_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=1, help="alternating rounds per measurement")
    ap.add_argument("--baseline", help="a git revision to measure the same way (e.g. c0125cc)")
    ap.add_argument("--worktrees", type=Path, default=Path(tempfile.gettempdir()))
    ap.add_argument("--json", type=Path, help="write every single measurement here")
    ap.add_argument("--csv", type=Path, default=CSV, help="the results table to update")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(worker(json.loads(a.worker))))
        return
    trees = {"new": REPO}
    if a.baseline:
        trees["old"] = worktree(a.baseline, a.worktrees, "training_speed")
    results: dict[str, dict[str, list[dict[str, float]]]] = {}
    for name, spec in specs(a).items():
        for i in range(a.repeat):  # alternate which code goes first
            for tree, path in (reversed(trees.items()) if i % 2 else trees.items()):
                r = run_worker(__file__, spec, path)
                results.setdefault(name, {}).setdefault(tree, []).append(r)
                print(f"{name:<34}[{tree}] " + "  ".join(f"{k} {v:.3f}" for k, v in r.items()),
                      flush=True)
    if a.json:
        a.json.write_text(json.dumps(results, indent=2))
    report(results, a)
    write_csv(rows(results, a), a.csv)


if __name__ == "__main__":
    main()
