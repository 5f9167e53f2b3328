"""DreamerV3 learns CartPole-v1, with the GRU or the CGLSTM in its RSSM, on one CPU core.

    .venv/bin/python benchmarks/dreamer_cartpole.py --cell cglstm --steps 20000 --seed 0 \\
        --budget small --out /tmp/dreamer [--set train_ratio=128 model_lr=3e-4]

Prints the mean return of the last 10 training episodes beside a uniformly random policy's
(~22 on CartPole-v1), the training wall and CPU times (they differ on a shared machine; the
CPU time of a loaded checkpoint is that of loading it), and the curve in windows of steps.
The run is a ``train_dreamer`` checkpoint in ``--out`` (curve CSV and JSON beside it), so
running the same command again loads it instead of retraining.
"""

from __future__ import annotations

import argparse
import ast
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from thesis_lib.agents.dreamer import train_dreamer, training_curve
from thesis_lib.agents.sb3_runs import training_seconds
from thesis_lib.experiments.ch7_dreamer_cell import DREAMER

ENV = "CartPole-v1"


def random_return(episodes: int = 100, seed: int = 0) -> float:
    """Mean return of a uniformly random policy over ``episodes`` seeded episodes."""
    env, rng, total = gym.make(ENV), np.random.default_rng(seed), 0.0
    for i in range(episodes):
        env.reset(seed=seed + i)
        done = False
        while not done:
            _, r, terminated, truncated, _ = env.step(int(rng.integers(2)))
            total, done = total + float(r), terminated or truncated
    return total / episodes


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cell", choices=["gru", "cglstm"], default="gru")
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--budget", default="small", choices=list(DREAMER),
                    help="DreamerV3's sizes at this budget (experiments.ch7_dreamer_cell)")
    ap.add_argument("--out", type=Path, default=Path("/tmp/dreamer_cartpole"))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE",
                    help="override DreamerConfig fields, e.g. train_ratio=128")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    overrides = {k: ast.literal_eval(v) for k, v in (s.split("=", 1) for s in a.set)}
    config = DREAMER[a.budget].replace(**overrides)
    ckpt = a.out / f"dreamer_{a.cell}_{a.budget}_seed{a.seed}.pt"
    cpu = time.process_time()
    agent = train_dreamer(lambda: gym.make(ENV), a.steps, a.seed, ckpt, cell=a.cell,
                          config=config, device=a.device)
    cpu = time.process_time() - cpu  # this process' CPU time: the wall time on a shared machine
    curve = training_curve(ckpt)
    window = max(a.steps // 10, 1)
    for lo in range(0, a.steps, window):
        rows = curve[(curve["step"] > lo) & (curve["step"] <= lo + window)]
        if len(rows):
            print(f"steps {lo:>6}-{lo + window:<6} episodes {len(rows):>4} "
                  f"mean return {rows['return'].mean():7.1f}")
    summary = {"cell": a.cell, "budget": a.budget, "overrides": overrides, "steps": a.steps,
               "seed": a.seed, "updates": agent.num_updates,
               "last10_return": float(curve["return"].tail(10).mean()),
               "random_return": random_return(), "train_seconds": training_seconds(ckpt),
               "cpu_seconds": cpu,
               "episodes": len(curve)}
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
