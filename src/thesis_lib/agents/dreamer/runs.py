"""Train, checkpoint and resume DreamerV3 runs, as ``thesis_lib.agents.sb3_runs`` does SB3's.

    agent = train_dreamer(lambda: gym.make("CartPole-v1"), 20_000, seed=0,
                          checkpoint=run.checkpoints / "dreamer_cglstm_seed0.pt",
                          cell="cglstm", config=DreamerConfig())

A run is a :class:`~thesis_lib.cache.CachedRun` at the checkpoint's stem: beside
``<name>.pt`` live ``<name>.json`` (its key: the settings and the sources of this module
and of the env's classes; any difference retrains from scratch; ``train_seconds`` once
finished), ``<name>_curve.csv`` (``step,return,length,
outcome``, one row per training episode; read it with :func:`training_curve`) and, while
training, ``<name>_parts/`` (the latest intermediate agent and its replay buffer, every
``save_every`` steps). A killed run resumes from the latest part: same step count, not bit
for bit the same agent (a new episode starts and the generators are reseeded from the seed
and the step).
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch

from thesis_lib.agents.dreamer.agent import DreamerConfig, DreamerV3
from thesis_lib.agents.sb3_runs import describe_env, start_curve, training_curve, training_seconds
from thesis_lib.cache import CachedRun, class_modules
from thesis_lib.outputs import atomic_write

__all__ = ["train_dreamer", "training_curve", "training_seconds"]

_PART = re.compile(r"part_(\d+)_steps\.pt$")


def _part(parts: Path, steps: int | str) -> tuple[Path, Path]:
    return (parts / f"part_{steps}_steps.pt", parts / f"part_replay_buffer_{steps}_steps.npz")


def train_dreamer(make_env: Callable[[], gym.Env], total_timesteps: int, seed: int,
                  checkpoint: Path, cell: str = "gru", config: DreamerConfig | None = None,
                  device: str = "cpu", save_every: int | None = None,
                  progress: bool = False) -> DreamerV3:
    """Train DreamerV3 (``cell`` ``"gru"`` or ``"cglstm"``; ``config`` a
    :class:`DreamerConfig`, a mapping of some of its fields, or None for its defaults) for
    ``total_timesteps`` env steps on ``make_env()``, or load it.

    A finished ``checkpoint`` with the same settings (cell, steps, seed, config,
    environment) is loaded instead of retrained; other settings retrain. Otherwise
    training resumes from the latest part saved every ``save_every`` steps (default: a
    tenth of the run). ``device`` only says where to train, so it is not a setting."""
    config = DreamerConfig.of(config)
    checkpoint, env = Path(checkpoint), make_env()
    settings = json.loads(json.dumps(
        {"algo": "DreamerV3", "cell": cell, "total_timesteps": total_timesteps, "seed": seed,
         "env": describe_env(env), "config": asdict(config)}, default=str))
    run = CachedRun(checkpoint.with_suffix(""), settings, [__name__, *class_modules(env)])
    with run.locked():
        if run.finished(".pt"):
            return DreamerV3.load(checkpoint, env=env, device=device)
        run.begin(outputs=(".pt", "_curve.csv"))
        parts, curve = run.parts, run.path("_curve.csv")
        done = sorted(int(m[1]) for p in parts.glob("part_*_steps.pt")
                      if (m := _PART.search(p.name)) and _part(parts, m[1])[1].exists())
        if done:  # resume from the latest complete part (agent and its replay buffer)
            agent_path, buffer_path = _part(parts, done[-1])
            agent = DreamerV3.load(agent_path, env=env, device=device)
            agent.set_random_seed(seed + done[-1])  # a resumed run is reproducible, not identical
            agent.load_replay_buffer(buffer_path)
        else:
            agent = DreamerV3(env, cell, config, seed, device)
        start_curve(run, done[-1] if done else None)

        every = save_every or max(total_timesteps // 10, 1)
        last = agent.num_timesteps

        def callback(step: dict[str, Any]) -> None:
            nonlocal last
            if step["episode"] is not None:
                ep = step["episode"]
                with curve.open("a") as f:
                    f.write(f"{step['num_timesteps']},{ep['r']},{ep['l']},"
                            f"{step['info'].get('outcome') or ''}\n")
            if step["num_timesteps"] - last >= every:
                last = step["num_timesteps"]
                keep = _part(parts, last)
                atomic_write(keep[0], agent.save)
                atomic_write(keep[1], agent.save_replay_buffer)
                for old in parts.iterdir():
                    if old not in keep:
                        old.unlink()

        t0 = time.perf_counter()
        agent.learn(total_timesteps - agent.num_timesteps, callback=callback,
                    progress_bar=progress)
        seconds = time.perf_counter() - t0
        atomic_write(checkpoint, agent.save)
        run.finish(torch=torch.__version__, device=str(agent.device), train_seconds=seconds,
                   resumed_at=done[-1] if done else None)
    return agent
