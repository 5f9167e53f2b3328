"""How many env steps DreamerV3 needs on LunarLander (continuous) or LiteSocNavGym, per RSSM
cell, before it is competent by the chapter-7 gate: the measurement DreamerV3's ``medium`` is
held to.

    .venv/bin/python benchmarks/dreamer_steps_to_competence.py --jobs 2
    .venv/bin/python benchmarks/dreamer_steps_to_competence.py --env litesocnav --jobs 2
    .venv/bin/python benchmarks/dreamer_steps_to_competence.py --cells gru --max-steps 4000 \\
        --every 2000 --out /tmp/stc.csv --state /tmp/stc_state

Each cell trains :class:`thesis_lib.agents.dreamer.DreamerV3` at
``experiments.ch7_dreamer_cell.DREAMER[--budget]`` (``medium`` by default). Every
``--every`` env steps it is tested greedily on ``--episodes`` noise-free episodes, episode
``i`` reset with seed ``TEST_SEED + i`` (the chapter-7 notebooks' test episodes), success
the claims' reading (on LunarLander :data:`thesis_lib.agents.landing.DEFAULT_READING`,
"landed"; on LiteSocNavGym the goal reached). Competent: at least ``--gate`` of the episodes
succeeded (the chapter-7 gate,
``ch7_comparison.findings.COMPETENCE`` of at least ``COMPETENCE_EPISODES``); a cell stops
once ``--confirm`` tests in a row are competent, or at ``--max-steps``.

Resumable: after every test the agent, its replay buffer and its clocks are saved under
``--state`` (one folder per environment, budget, config digest, cell and seed); started again, a
measurement carries on from its last test (same step count, not bit for bit the same run:
the episode in progress is dropped). Each test is written to
``data/measured/dreamer_steps_to_competence.csv`` as it comes (one row per test), keeping
the rows of other environments, cells, seeds and configurations. Each cell runs in a process
of its own with one torch thread; ``train_cpu_s`` is that process's CPU time spent training.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pandas as pd
from bench_tools import machine_line

from thesis_lib.foundation.paths import REPO_ROOT

OUT = REPO_ROOT / "data" / "measured" / "dreamer_steps_to_competence.csv"
STATE = REPO_ROOT / "data" / "cache" / "dreamer_steps_to_competence"
COLUMNS = ["env", "budget", "config", "cell", "seed", "step", "success_rate", "mean_return",
           "episodes", "train_cpu_s", "train_seconds", "machine", "measured"]


def config_digest(config: Any) -> str:
    """A short digest of a :class:`DreamerConfig`'s fields: the file's ``config``."""
    text = json.dumps(asdict(config), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def save(rows: list[dict], out: Path) -> None:
    """Put ``rows`` (one environment, config, cell and seed) into ``out``, replacing those
    rows of an earlier measurement and keeping the others'; one writer at a time."""
    import fcntl

    from thesis_lib.foundation.outputs import atomic_write

    new = pd.DataFrame(rows, columns=COLUMNS)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(Path(tempfile.gettempdir()) / f"{out.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        old = pd.read_csv(out) if out.exists() else pd.DataFrame(columns=COLUMNS)
        first = rows[0]
        redone = ((old["env"] == first["env"]) & (old["config"] == first["config"])
                  & (old["cell"] == first["cell"]) & (old["seed"] == first["seed"]))
        table = pd.concat([old[~redone], new]) if (~redone).any() else new
        table = table.sort_values(["env", "config", "cell", "seed", "step"])
        atomic_write(out, lambda p: table.to_csv(p, index=False))


def _done(rows: list[dict], gate: float, confirm: int) -> bool:
    recent = [r["success_rate"] >= gate for r in rows[-confirm:]]
    return len(recent) == confirm and all(recent)


def measure(cell: str, seed: int, budget: str, max_steps: int, every: int, episodes: int,
            gate: float, confirm: int, out: Path = OUT, state: Path = STATE,
            env_key: str = "lunarlander") -> list[dict]:
    """Train DreamerV3 with ``cell`` on ``ENVIRONMENTS[env_key]`` and test it every ``every``
    steps, resuming from ``state`` where an earlier measurement stopped; one row per
    test."""
    import torch

    from thesis_lib.agents.dreamer import DreamerV3
    from thesis_lib.agents.evaluation import evaluate
    from thesis_lib.experiments.ch5_world_model_agents import TEST_SEED
    from thesis_lib.experiments.ch7_comparison import ENVIRONMENTS
    from thesis_lib.experiments.ch7_dreamer_cell import DREAMER
    from thesis_lib.foundation.outputs import atomic_write

    torch.set_num_threads(1)
    env, config = ENVIRONMENTS[env_key], DREAMER[budget]
    digest = config_digest(config)
    folder = Path(state) / f"{env_key}-{budget}-{digest}-{cell}-s{seed}"
    saved = folder / "progress.json"
    rows: list[dict] = []
    clock = {"cpu": 0.0, "wall": 0.0}
    if saved.exists():  # carry on from the last test
        progress = json.loads(saved.read_text())
        agent = DreamerV3.load(folder / "agent.pt", env=env.make(), device="cpu")
        agent.load_replay_buffer(folder / "replay.npz")
        rows, clock = progress["rows"], progress["clock"]
        print(f"{cell} s{seed}: resumed at step {agent.num_timesteps:,}", file=sys.stderr)
    else:
        agent = DreamerV3(env.make(), cell, config, seed=seed, device="cpu")
    while agent.num_timesteps < max_steps and not _done(rows, gate, confirm):
        c0, t0 = time.process_time(), time.perf_counter()
        agent.learn(min(max_steps, (agent.num_timesteps // every + 1) * every)
                    - agent.num_timesteps)
        clock["cpu"] += time.process_time() - c0
        clock["wall"] += time.perf_counter() - t0
        ep = evaluate(agent, env.make(), episodes, TEST_SEED)
        rows.append({"env": env_key, "budget": budget, "config": digest, "cell": cell, "seed": seed,
                     "step": agent.num_timesteps, "success_rate": float(ep["success"].mean()),
                     "mean_return": float(ep["return"].mean()), "episodes": episodes,
                     "train_cpu_s": round(clock["cpu"], 1),
                     "train_seconds": round(clock["wall"], 1), "machine": machine_line(),
                     "measured": datetime.date.today().isoformat()})
        print(f"{env_key} {cell} s{seed} step {agent.num_timesteps:,}: "
              f"{100 * rows[-1]['success_rate']:.0f} % succeeded, mean return "
              f"{rows[-1]['mean_return']:.0f} ({clock['cpu'] / 3600:.2f} CPU-hours training)",
              file=sys.stderr, flush=True)
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write(folder / "agent.pt", agent.save)
        atomic_write(folder / "replay.npz", agent.save_replay_buffer)
        atomic_write(saved, lambda p: Path(p).write_text(json.dumps(
            {"rows": rows, "clock": clock})))
        save(rows, out)  # each test as it comes: a killed run keeps what it measured
    return rows


def main() -> None:
    from thesis_lib.experiments.ch7_comparison.findings import (
        COMPETENCE,
        COMPETENCE_EPISODES,
    )

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", default="lunarlander", choices=["lunarlander", "litesocnav"])
    ap.add_argument("--cells", nargs="+", default=["gru", "cglstm"],
                    choices=["gru", "cglstm"])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--budget", default="medium", help="whose DREAMER config is measured")
    ap.add_argument("--max-steps", type=int, default=150_000)
    ap.add_argument("--every", type=int, default=10_000)
    ap.add_argument("--episodes", type=int, default=COMPETENCE_EPISODES)
    ap.add_argument("--gate", type=float, default=COMPETENCE, help="share of successful episodes")
    ap.add_argument("--confirm", type=int, default=2, help="tests in a row at the gate")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--state", type=Path, default=STATE, help="where a measurement resumes")
    a = ap.parse_args()
    with ProcessPoolExecutor(a.jobs) as pool:
        futures = [pool.submit(measure, c, s, a.budget, a.max_steps, a.every, a.episodes,
                               a.gate, a.confirm, a.out, a.state, a.env)
                   for c in a.cells for s in a.seeds]
        tests = sum(len(f.result()) for f in futures)
    print(f"{tests} test(s) in {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
