"""Train, checkpoint and resume DreamerV3 runs, as ``thesis_lib.agents.sb3_runs`` does SB3's.

    agent = train_dreamer(lambda: gym.make("CartPole-v1"), 20_000, seed=0,
                          checkpoint=run.checkpoints / "dreamer_cglstm_seed0.pt",
                          cell="cglstm", config=DreamerConfig())

A run is a :class:`~thesis_lib.foundation.cache.CachedRun` at the checkpoint's stem: beside
``<name>.pt`` live ``<name>.json`` (its key: the settings and the sources of this module
and of the env's classes; any difference retrains from scratch; ``train_seconds`` once
finished), ``<name>.monitor.csv`` (SB3's Monitor CSV around the env, one row per training
episode with its ``outcome``; read it with :func:`training_curve`), ``<name>_tb/`` (a
TensorBoard log: the agent's losses and gradient norms ``train/*`` every ``log_every``
updates, ``episode/return`` and ``episode/length`` per episode, against the env step) and,
while training, ``<name>_parts/`` (the latest intermediate agent, its replay buffer and a
copy of the Monitor CSV, every ``save_every`` steps). While training, the step count goes
to :class:`thesis_lib.foundation.progress.Progress` (the batch runner's progress file). A killed run
resumes from the latest part: same step count, not bit for bit the same agent (a new
episode starts and the generators are reseeded from the seed and the step); the Monitor
CSV is cut back to the part's copy and the TensorBoard log purged of the steps after the
part, then both carry on.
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
from torch.utils.tensorboard import SummaryWriter

from thesis_lib.agents.dreamer.agent import DreamerConfig, DreamerV3
from thesis_lib.agents.sb3_runs import describe_env, training_curve, training_seconds
from thesis_lib.agents.training_logs import (
    MONITOR,
    TENSORBOARD,
    fresh_tensorboard,
    keep_monitor,
    monitor_part,
    monitored,
    stop_monitor,
)
from thesis_lib.foundation.cache import CachedRun, class_modules
from thesis_lib.foundation.outputs import atomic_write
from thesis_lib.foundation.progress import Progress

__all__ = ["train_dreamer", "training_curve", "training_seconds"]

_PART = re.compile(r"part_(\d+)_steps\.pt$")


def _part(parts: Path, steps: int | str) -> tuple[Path, Path, Path]:
    """The agent, its replay buffer and the Monitor CSV's copy of the part at ``steps``."""
    return (parts / f"part_{steps}_steps.pt", parts / f"part_replay_buffer_{steps}_steps.npz",
            monitor_part(parts, steps))


def train_dreamer(make_env: Callable[[], gym.Env], total_timesteps: int, seed: int,
                  checkpoint: Path, cell: str = "gru", config: DreamerConfig | None = None,
                  device: str = "cpu", save_every: int | None = None,
                  progress: bool = False, log_every: int = 50) -> DreamerV3:
    """Train DreamerV3 (``cell`` ``"gru"`` or ``"cglstm"``; ``config`` a
    :class:`DreamerConfig`, a mapping of some of its fields, or None for its defaults) for
    ``total_timesteps`` env steps on ``make_env()``, or load it.

    A finished ``checkpoint`` with the same settings (cell, steps, seed, config,
    environment) is loaded instead of retrained; other settings retrain. Otherwise
    training resumes from the latest part saved every ``save_every`` steps (default: a
    tenth of the run). ``device`` only says where to train and ``log_every`` (updates
    between two TensorBoard points of ``agent.metrics``) only what is logged, so neither
    is a setting."""
    config = DreamerConfig.of(config)
    checkpoint, env = Path(checkpoint), make_env()
    settings = json.loads(json.dumps(
        {"algo": "DreamerV3", "cell": cell, "total_timesteps": total_timesteps, "seed": seed,
         "env": describe_env(env), "config": asdict(config)}, default=str))
    run = CachedRun(checkpoint.with_suffix(""), settings, [__name__, *class_modules(env)])
    with run.locked():
        if run.finished(".pt", MONITOR):
            return DreamerV3.load(checkpoint, env=env, device=device)
        run.begin(outputs=(".pt", MONITOR))
        parts = run.parts
        done = sorted(int(m[1]) for p in parts.glob("part_*_steps.pt")
                      if (m := _PART.search(p.name))
                      and all(f.exists() for f in _part(parts, m[1])))
        resumed_at = done[-1] if done else None
        if not done:
            fresh_tensorboard(run)
        env = monitored(env, run, _part(parts, resumed_at)[2] if done else None)
        if done:  # resume from the latest complete part (agent and its replay buffer)
            agent_path, buffer_path, _ = _part(parts, resumed_at)
            agent = DreamerV3.load(agent_path, env=env, device=device)
            agent.set_random_seed(seed + resumed_at)  # reproducible, not identical
            agent.load_replay_buffer(buffer_path)
        else:
            agent = DreamerV3(env, cell, config, seed, device)
        # purge_step: TensorBoard hides what a killed run logged after the part
        writer = SummaryWriter(str(run.path(TENSORBOARD)), purge_step=resumed_at)
        watch = Progress(total_timesteps, done=agent.num_timesteps)
        every = save_every or max(total_timesteps // 10, 1)
        last, logged = agent.num_timesteps, agent.num_updates // log_every

        def callback(step: dict[str, Any]) -> None:
            nonlocal last, logged
            n = step["num_timesteps"]
            if step["episode"] is not None:
                writer.add_scalar("episode/return", step["episode"]["r"], n)
                writer.add_scalar("episode/length", step["episode"]["l"], n)
            if agent.num_updates // log_every > logged:
                logged = agent.num_updates // log_every
                for name, value in agent.metrics.items():
                    writer.add_scalar(f"train/{name}", value, n)
            watch.update(n)
            if n - last >= every:
                last = n
                keep = _part(parts, last)
                keep_monitor(run, keep[2])
                atomic_write(keep[0], agent.save)
                atomic_write(keep[1], agent.save_replay_buffer)
                for old in parts.iterdir():
                    if old not in keep:
                        old.unlink()

        t0 = time.perf_counter()
        try:
            agent.learn(total_timesteps - agent.num_timesteps, callback=callback,
                        progress_bar=progress)
        finally:
            stop_monitor(env)
            writer.close()
        seconds = time.perf_counter() - t0
        watch.close(agent.num_timesteps)
        atomic_write(checkpoint, agent.save)
        run.finish(torch=torch.__version__, device=str(agent.device), train_seconds=seconds,
                   resumed_at=resumed_at)
    return agent
