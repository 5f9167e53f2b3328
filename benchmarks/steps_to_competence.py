"""How many env steps plain SAC needs on LunarLander (continuous) before it has learned the
task: the measurement the ``medium`` budget of chapter 7 is sized by.

    .venv/bin/python benchmarks/steps_to_competence.py --jobs 2
    .venv/bin/python benchmarks/steps_to_competence.py --configs zoo --max-steps 60000 --every 20000

Each configuration trains SB3's SAC with networks [256, 256] (the thesis' hidden size) and
differs from the other only where thesis and rl-zoo differ:

- ``thesis``: batch 64 (§7.4.3), the rest as rl-zoo's;
- ``zoo``: rl-baselines3-zoo's LunarLanderContinuous SAC (batch 256, learning rate 7.3e-4,
  τ 0.01, γ 0.99, learning starts 10k, buffer 1M) with the thesis' networks.

Every ``--every`` steps the policy is tested greedily on ``--episodes`` noise-free episodes,
episode ``i`` reset with seed ``TEST_SEED + i`` (the chapter-7 notebooks' test episodes),
success as :func:`thesis_lib.agents.evaluation.succeeded` defines it. A configuration stops
once ``--confirm`` tests in a row reach ``--gate`` (or at ``--max-steps``). Each runs in a
process of its own with one torch thread. Each test is written to
``data/measured/steps_to_competence.csv`` as it comes (one row per test), keeping the rows of
other configurations and seeds, so a killed measurement keeps its tests.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from thesis_lib.foundation.paths import REPO_ROOT

OUT = REPO_ROOT / "data" / "measured" / "steps_to_competence.csv"
COLUMNS = ["config", "seed", "step", "success_rate", "mean_return", "train_seconds",
           "machine", "measured"]
ZOO = {"learning_rate": 7.3e-4, "batch_size": 256, "tau": 0.01, "gamma": 0.99,
       "learning_starts": 10_000, "buffer_size": 1_000_000,
       "policy_kwargs": {"net_arch": [256, 256]}}
CONFIGS = {"thesis": {**ZOO, "batch_size": 64}, "zoo": ZOO}


def machine() -> str:
    return f"{platform.node() or 'vm'} ({os.cpu_count()} cores, {platform.machine()})"


def save(rows: list[dict], out: Path) -> None:
    """Put ``rows`` (one configuration and seed) into ``out``, replacing that pair's old rows
    and keeping the others'; one writer at a time."""
    import fcntl

    from thesis_lib.foundation.outputs import atomic_write

    new = pd.DataFrame(rows, columns=COLUMNS)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(Path(tempfile.gettempdir()) / f"{out.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        old = pd.read_csv(out) if out.exists() else pd.DataFrame(columns=COLUMNS)
        redone = (old["config"] == rows[0]["config"]) & (old["seed"] == rows[0]["seed"])
        table = pd.concat([old[~redone], new]).sort_values(["config", "seed", "step"])
        atomic_write(out, lambda p: table.to_csv(p, index=False))


def measure(config: str, seed: int, max_steps: int, every: int, episodes: int, gate: float,
            confirm: int, out: Path = OUT) -> list[dict]:
    """Train configuration ``config`` and test it every ``every`` steps; one row per test."""
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback

    from thesis_lib.agents.evaluation import evaluate
    from thesis_lib.experiments.ch5_world_model_agents import TEST_SEED
    from thesis_lib.experiments.ch7_comparison import ENVIRONMENTS

    torch.set_num_threads(1)
    env = ENVIRONMENTS["lunarlander"]
    rows: list[dict] = []
    clock = {"train": 0.0, "since": time.perf_counter()}

    class Test(BaseCallback):
        def _on_training_start(self) -> None:
            clock["since"] = time.perf_counter()

        def _on_step(self) -> bool:
            if self.num_timesteps % every:
                return True
            clock["train"] += time.perf_counter() - clock["since"]
            ep = evaluate(self.model, env.make(), episodes, TEST_SEED)
            rows.append({"config": config, "seed": seed, "step": self.num_timesteps,
                         "success_rate": float(ep["success"].mean()),
                         "mean_return": float(ep["return"].mean()),
                         "train_seconds": round(clock["train"], 1), "machine": machine(),
                         "measured": datetime.date.today().isoformat()})
            print(f"{config} s{seed} step {self.num_timesteps:,}: "
                  f"{100 * rows[-1]['success_rate']:.0f} % landed, mean return "
                  f"{rows[-1]['mean_return']:.0f} ({clock['train'] / 60:.1f} min training)",
                  file=sys.stderr, flush=True)
            clock["since"] = time.perf_counter()
            save(rows, out)  # each test as it comes: a killed run keeps what it measured
            recent = [r["success_rate"] >= gate for r in rows[-confirm:]]
            return not (len(recent) == confirm and all(recent))

    model = SAC("MlpPolicy", env.make(), seed=seed, device="cpu", verbose=0,
                **CONFIGS[config])
    model.learn(max_steps, callback=Test())
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--configs", nargs="+", default=list(CONFIGS), choices=list(CONFIGS))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--max-steps", type=int, default=200_000)
    ap.add_argument("--every", type=int, default=10_000)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--gate", type=float, default=0.9, help="share of landed test episodes")
    ap.add_argument("--confirm", type=int, default=2, help="tests in a row at the gate")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args()
    with ProcessPoolExecutor(a.jobs) as pool:
        futures = [pool.submit(measure, c, s, a.max_steps, a.every, a.episodes, a.gate,
                               a.confirm, a.out) for c in a.configs for s in a.seeds]
        tests = sum(len(f.result()) for f in futures)
    print(f"wrote {tests} test(s) to {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
