"""Training speed of the chapter-7 models, side by side, optionally against an older commit.

    PYTHONPATH=src .venv/bin/python benchmarks/training_speed.py --steps 15000 \\
        --dreamer-updates 10 [--sb3] [--baseline c0125cc] [--repeat 2] [--json out.json]

Measures, at the LunarLander ``small`` settings of Tables 7.3/7.4
(``experiments.ch7_comparison.LUNARLANDER["small"]``), each in a fresh subprocess with one
torch thread:

- plain SAC and SAC + CGLSTM (Fixed Horizon 8) through ``ch7_comparison.train_model``:
  training env steps per second over ``--steps`` steps (wall, and per CPU second: on a
  shared machine the CPU time is the steadier of the two) and their ratio, against the
  target of at most 2 (``--models`` adds ``sac_cglstm_adaptive``, ``td3``, ...);
- one DreamerV3 update (world model + actor-critic) at ``DREAMER["small"]`` (train ratio
  128) on continuous LunarLander, the comparison's setting: the median CPU seconds of
  ``--dreamer-updates`` updates after a replay of random steps, per RSSM cell;
- with ``--sb3``: our SAC, TD3, DDPG and PPO through ``sb3_runs.train`` (its checkpoint and
  curve callbacks included) beside plain SB3 (``SAC("MlpPolicy", env).learn(n)``) with the
  same hyper-parameters, at net_arch [64, 64] and [256, 256].

``--baseline REV`` runs every measurement a second time on a ``git worktree`` of ``REV``
(made under ``--worktrees`` if missing), the two alternating ``--repeat`` times, and prints
the ratios new / old: old "today" numbers from the same run, on the same loaded machine.
The targets: the hybrid's training at most 2 x plain SAC's; a DreamerV3 update at most
half of the baseline's. Each code version keeps its compiled CGLSTM kernel in its own
folder (``THESIS_EXTENSIONS_DIR``), so the two never rebuild each other's.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
HYBRID_TARGET = 2.0  # the hybrid's training time at most 2 x plain SAC's
DREAMER_TARGET = 0.5  # one DreamerV3 update at most half of the baseline's


# -- the measurements (run in a worker subprocess, on whichever code PYTHONPATH names) -----
def _train(key: str, steps: int, seed: int) -> dict[str, float]:
    from thesis_lib.experiments import ch7_comparison as c

    settings = c.LUNARLANDER["small"]
    with tempfile.TemporaryDirectory() as folder:
        cpu = time.process_time()
        model = c.train_model(key, c.ENVIRONMENTS["lunarlander"], steps, seed, folder, settings)
        cpu = time.process_time() - cpu
    return {"wall_s": model.train_seconds, "cpu_s": cpu,
            "steps_per_s": steps / model.train_seconds, "steps_per_cpu_s": steps / cpu}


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
        return _train(spec["key"], spec["steps"], spec["seed"])
    if kind == "sb3":
        return _sb3(spec["algo"], spec["steps"], spec["seed"], spec["net"], spec["ours"])
    return _dreamer(spec["cell"], spec["updates"], spec["seed"])


# -- orchestration -------------------------------------------------------------------------
def _worktree(rev: str, root: Path) -> Path:
    path = root / f"training_speed_{rev}"
    if not (path / "src").is_dir():
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(path), rev],
                       check=True, capture_output=True)
    return path


def _run(spec: dict[str, Any], tree: Path) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "OMP_NUM_THREADS": "1",
           "THESIS_EXTENSIONS_DIR": str(Path(tempfile.gettempdir()) / "thesis_ext" / tree.name)}
    out = subprocess.run([sys.executable, __file__, "--worker", json.dumps(spec)], env=env,
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def specs(a: argparse.Namespace) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for key in a.models:
        out[key] = {"kind": "train", "key": key, "steps": a.steps, "seed": a.seed}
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=15_000, help="env steps per training run")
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
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(worker(json.loads(a.worker))))
        return
    trees = {"new": REPO}
    if a.baseline:
        trees["old"] = _worktree(a.baseline, a.worktrees)
    results: dict[str, dict[str, list[dict[str, float]]]] = {}
    for name, spec in specs(a).items():
        for i in range(a.repeat):  # alternate which code goes first
            for tree, path in (reversed(trees.items()) if i % 2 else trees.items()):
                r = _run(spec, path)
                results.setdefault(name, {}).setdefault(tree, []).append(r)
                print(f"{name:<34}[{tree}] " + "  ".join(f"{k} {v:.3f}" for k, v in r.items()),
                      flush=True)
    if a.json:
        a.json.write_text(json.dumps(results, indent=2))
    report(results, a)


if __name__ == "__main__":
    main()
