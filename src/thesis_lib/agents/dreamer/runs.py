"""Train, checkpoint and resume DreamerV3 runs, as ``thesis_lib.agents.sb3_runs`` does SB3's.

    agent = train_dreamer(lambda: gym.make("CartPole-v1"), 20_000, seed=0,
                          checkpoint=run.checkpoints / "dreamer_cglstm_seed0.pt",
                          cell="cglstm", config=DreamerConfig())

The plumbing is :func:`thesis_lib.agents.resumable.train_resumable`'s; this module holds
the method. A run is a :class:`~thesis_lib.foundation.cache.CachedRun` at the checkpoint's
stem: beside ``<name>.pt`` live ``<name>.json`` (its key: the settings and the sources of this
module and of the env's classes; any difference retrains from scratch; ``train_seconds`` once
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
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import torch

from thesis_lib.agents.dreamer.agent import DreamerConfig, DreamerV3
from thesis_lib.agents.resumable import Method, Session, Writer, train_resumable
from thesis_lib.agents.sb3_runs import describe_env, training_curve, training_seconds
from thesis_lib.foundation.cache import CachedRun, class_modules

__all__ = ["train_dreamer", "training_curve", "training_seconds"]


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
    method = _Dreamer(env=env, cell=cell, config=config, seed=seed, device=device,
                      progress_bar=progress, log_every=log_every)
    return train_resumable(method, stem=checkpoint.with_suffix(""), settings=settings,
                           modules=[__name__, *class_modules(env)],
                           total_timesteps=total_timesteps, save_every=save_every)


@dataclass(kw_only=True)
class _Dreamer(Method[DreamerV3, DreamerV3]):
    """DreamerV3 with ``cell`` and ``config`` on ``env``; a part is the agent (weights,
    optimisers, counters, generators) and its replay buffer."""

    env: gym.Env
    cell: str
    config: DreamerConfig
    seed: int
    device: str
    progress_bar: bool
    log_every: int
    outputs: ClassVar[tuple[str, ...]] = (".pt",)
    part: ClassVar[Mapping[str, str]] = {"agent": "part_{steps}_steps.pt",
                                         "buffer": "part_replay_buffer_{steps}_steps.npz"}

    def load(self, run: CachedRun) -> DreamerV3:
        return DreamerV3.load(run.path(".pt"), env=self.env, device=self.device)

    def build(self, session: Session) -> DreamerV3:
        env = session.monitored(self.env)
        if session.part is None:
            return DreamerV3(env, cell=self.cell, config=self.config, seed=self.seed,
                             device=self.device)
        agent = DreamerV3.load(session.part["agent"], env=env, device=self.device)
        agent.set_random_seed(self.seed + session.resumed_at)  # reproducible, not identical
        agent.load_replay_buffer(session.part["buffer"])
        return agent

    def learn(self, agent: DreamerV3, steps: int, session: Session) -> None:
        writer = session.writer()  # a resumed log hides what a killed run logged after the part
        logged = agent.num_updates // self.log_every

        def callback(step: dict[str, Any]) -> None:
            nonlocal logged
            n = step["num_timesteps"]
            if step["episode"] is not None:
                writer.add_scalar("episode/return", step["episode"]["r"], n)
                writer.add_scalar("episode/length", step["episode"]["l"], n)
            if agent.num_updates // self.log_every > logged:
                logged = agent.num_updates // self.log_every
                for name, value in agent.metrics.items():
                    writer.add_scalar(f"train/{name}", value, n)
            session.step(n)  # progress, and every save_every steps a part

        agent.learn(steps, callback=callback, progress_bar=self.progress_bar)

    def save_part(self, agent: DreamerV3) -> dict[str, Writer]:
        return {"agent": agent.save, "buffer": agent.save_replay_buffer}

    def save(self, agent: DreamerV3) -> dict[str, Writer]:
        return {".pt": agent.save}

    def meta(self, agent: DreamerV3, seconds: float) -> dict[str, Any]:
        return {"torch": torch.__version__, "device": str(agent.device),
                "train_seconds": seconds}
