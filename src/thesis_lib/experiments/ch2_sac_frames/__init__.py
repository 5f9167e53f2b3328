"""SAC with the simple reward in the world frame and in the robot frame (thesis §2.5.1).

Both frames train SB3's SAC (:mod:`thesis_lib.agents.sb3_runs`) on SocNavGym-v1 with the
same steps and seeds, then drive greedy test episodes; only the observation's frame
differs.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm

from thesis_lib.agents import sb3_runs
from thesis_lib.envs.socnav import SOCNAV_V1, SocNavConfig, SocNavEnv
from thesis_lib.foundation.settings import ExperimentSettings, per_budget
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in

_WORLD = replace(SOCNAV_V1, n_humans=(2, 2), max_humans=2, action="continuous",
                 reward="simple", observation="workbook")  # a world-frame layout exists
#: The two observation frames of §2.5.1: the same world, seen from above or by the robot.
FRAMES: dict[str, SocNavConfig] = {"world": replace(_WORLD, robot_view=False),
                                   "robot": replace(_WORLD, robot_view=True)}


@dataclass(frozen=True, kw_only=True)
class SacFramesSettings(ExperimentSettings):
    """How long SAC trains in each frame, and how it is tested. The thesis counted episodes
    (100,000 and 3.5 million), out of reach here (the notebook computes how far, from the
    speed SAC trains at: the runs' own, or `data/measured/steps_per_second.csv`)."""

    steps: int
    """SAC env steps per frame and seed (the same for both frames)"""
    learning_starts: int = 100
    """env steps of random actions before SAC's first update (SB3's ``learning_starts``)"""
    test_episodes: int
    """greedy test episodes per trained model"""
    save_every: int
    """env steps between resumable checkpoints"""


SETTINGS = per_budget(
    smoke=SacFramesSettings(seeds=1, steps=200, test_episodes=3, save_every=100),
    small=SacFramesSettings(seeds=2, steps=12_000, test_episodes=50, save_every=2_000),
    full=SacFramesSettings(seeds=3, steps=1_000_000, test_episodes=500, save_every=50_000),
)


def sac_kwargs(preset: SacFramesSettings) -> dict[str, Any]:
    """SAC's keyword arguments: ``learning_starts``; everything else SB3's defaults."""
    return {"learning_starts": preset.learning_starts}


def train(frame: str, steps: int, seed: int, checkpoint: Path, save_every: int,
          sac: Mapping[str, Any], device: str = "cpu") -> BaseAlgorithm:
    """Train (or load) SAC on SocNavGym-v1 seen in ``frame``."""
    cfg = FRAMES[frame]
    return sb3_runs.train("SAC", lambda: SocNavEnv(cfg), total_timesteps=steps, seed=seed,
                          checkpoint=checkpoint, save_every=save_every, device=device, **sac)


def declare(frame: str, seed: int, preset: SacFramesSettings, store: str | Path
            ) -> TrainingRun:
    """The training run of SAC in ``frame`` with ``seed``."""
    sac = sac_kwargs(preset)
    name = f"socnav-sac_{frame}_frame-s{seed}"
    ckpt = checkpoint_in(store, name, {"frame": FRAMES[frame], "steps": preset.steps,
                                       "seed": seed, "sac": sac}, ".zip")
    return TrainingRun(name, ckpt, train,
                       kwargs={"frame": frame, "steps": preset.steps, "seed": seed,
                               "checkpoint": ckpt, "save_every": preset.save_every, "sac": sac},
                       steps=preset.steps, family="sac@socnav-v1")


def training_runs(params: Mapping[str, Any], preset: SacFramesSettings, seeds: Sequence[int],
                  store: Path) -> list[TrainingRun]:
    """§2.5.1: SAC in both frames for every seed."""
    return [declare(frame, seed, preset, store) for frame in FRAMES for seed in seeds]
