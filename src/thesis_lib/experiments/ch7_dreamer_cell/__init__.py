"""DreamerV3 with the GRU or the CGLSTM as its RSSM cell (thesis §7.3.4, Fig 7.4), and the
DreamerV3 sizes of every budget, which the chapter-7 comparison shares.

Both cells train :func:`thesis_lib.agents.dreamer.train_dreamer` with the same config,
seeds and steps; the notebook compares their learning curves, their greedy test return and
how far their world models' open-loop imagination drifts from the real trajectory.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from thesis_lib.agents.dreamer.config import DreamerConfig
from thesis_lib.agents.dreamer.runs import train_dreamer
from thesis_lib.foundation.settings import ExperimentSettings, per_budget
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in

#: DreamerV3's sizes per budget: smoke takes seconds, small is the config's defaults (CPU
#: sized), medium is small's model at a CPU-sized train ratio (below), full is the thesis'
#: chapter-7 setting (§7.4.3: batch 64 and hidden 256 for all models; the MLPs as wide as
#: the recurrent state) with the paper's latents, rates and train ratio.
#:
#: medium, from the profile of an update (``benchmarks/dreamer_update.py``): at small's
#: sizes an update is bound by the number of torch operations, not by arithmetic, and
#: three quarters of it is the imagination (all starts × 15 steps), so its cost per env
#: step is about the train ratio × 0.6 ms (GRU) or 0.9 ms (CGLSTM) per replayed step.
#: Sequences of 64 (the paper's) give each update twice small's starts at the same cost
#: per replayed step; a train ratio of 32 then puts 150k env steps of the dearer cell
#: near 1.3 CPU-hours, inside the 1.5 of the training-speed issue; the imagination horizon
#: stays the paper's 15. ``benchmarks/dreamer_steps_to_competence.py`` measures when it
#: lands (a test holds ``medium`` to that file).
DREAMER = per_budget(
    smoke=DreamerConfig(deter=32, classes=4, groups=4, units=32, layers=1, batch_size=4,
                        seq_len=16, train_ratio=32.0, learning_starts=64,
                        buffer_size=100_000),
    small=DreamerConfig(),
    medium=DreamerConfig(seq_len=64, train_ratio=32.0),
    full=DreamerConfig(deter=256, units=256, batch_size=64, classes=32, groups=32, seq_len=64,
                       train_ratio=512.0, learning_starts=5000, model_lr=1e-4, actor_lr=3e-5,
                       critic_lr=3e-5),
)


#: The two RSSM cells compared (the ``cell`` argument of ``train_dreamer``) and their names.
CELLS = {"gru": "DreamerV3 (GRU)", "cglstm": "DreamerV3 + CGLSTM"}


@dataclass(frozen=True, kw_only=True)
class DreamerCellSettings(ExperimentSettings):
    """§7.3.4: both cells on one environment."""

    env_id: str = "CartPole-v1"
    """the Gymnasium environment both agents learn"""
    steps: int
    """env steps per cell and seed"""
    config: DreamerConfig
    """the agents' sizes and rates (the same for both cells)"""
    test_episodes: int
    """greedy test episodes per agent"""
    smooth: int
    """episodes in the rolling mean of the curves"""
    quality_episodes: int
    """test trajectories per agent on which imagination is scored"""
    context: int
    """observed steps before the world model imagines on its own"""
    imagine: int
    """imagined steps scored against the real trajectory"""


SETTINGS = per_budget(
    smoke=DreamerCellSettings(seeds=1, steps=300, config=DREAMER["smoke"], test_episodes=2,
                              smooth=3, quality_episodes=3, context=3, imagine=4),
    small=DreamerCellSettings(seeds=1, steps=8_000, config=DREAMER["small"], test_episodes=10,
                              smooth=10, quality_episodes=10, context=15, imagine=30),
    full=DreamerCellSettings(seeds=3, steps=100_000, config=DREAMER["full"],
                             test_episodes=100, smooth=20, quality_episodes=50, context=25,
                             imagine=50),
)


def make_env(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> gym.Env:
    return gym.make(env_id, **dict(env_kwargs or {}))


def dreamer_checkpoint(store: str | Path, env_id: str, cell: str, steps: int, seed: int,
                       config: DreamerConfig, env_kwargs: Mapping[str, Any] | None = None
                       ) -> Path:
    """Where a DreamerV3 run lives in the store, keyed by everything it trains with (shared
    by §7.3.4 and Tables 7.3-7.6 when they match)."""
    settings = {"env_id": env_id, "env_kwargs": dict(env_kwargs or {}), "cell": cell,
                "steps": steps, "seed": seed, "config": asdict(DreamerConfig.of(config))}
    return checkpoint_in(store, f"{env_id.split('-')[0].lower()}-dreamer_{cell}-s{seed}",
                         settings, ".pt")


def train(env_id: str, cell: str, steps: int, seed: int, checkpoint: Path,
          config: DreamerConfig, env_kwargs: Mapping[str, Any] | None = None,
          device: str = "cpu"):
    """Train (or load) DreamerV3 with ``cell`` on ``env_id``: :func:`train_dreamer` on a
    named environment, so a run can be declared and sent to a worker."""
    return train_dreamer(lambda: make_env(env_id, env_kwargs), steps, seed, checkpoint,
                         cell=cell, config=config, device=device)


def dreamer_run(store: str | Path, env_id: str, cell: str, steps: int, seed: int,
                config: DreamerConfig, env_kwargs: Mapping[str, Any] | None = None
                ) -> TrainingRun:
    """The declared training run of one DreamerV3 agent."""
    ckpt = dreamer_checkpoint(store, env_id, cell, steps=steps, seed=seed, config=config,
                              env_kwargs=env_kwargs)
    kwargs = {"env_id": env_id, "cell": cell, "steps": steps, "seed": seed,
              "checkpoint": ckpt, "config": config, "env_kwargs": dict(env_kwargs or {})}
    return TrainingRun(ckpt.stem.rsplit("-", 1)[0], ckpt, train, kwargs=kwargs, steps=steps,
                       family=f"dreamer_{cell}@{env_id}:{config.deter}")


def training_runs(params: Mapping[str, Any], preset: DreamerCellSettings,
                  seeds: Sequence[int], store: Path) -> list[TrainingRun]:
    """§7.3.4: both cells for every seed."""
    return [dreamer_run(store, preset.env_id, cell, preset.steps, seed=seed,
                        config=preset.config)
            for cell in CELLS for seed in seeds]
