"""Chapter 5's experiment: Dueling Double DQN agents over the world-model inputs, trained
on SocNavGym-v1, and the scripted ORCA and SFM robots, each tested on the same episodes.

    wm = world_model(preset, seed=0, checkpoint_dir=cache)
    model = train_agent("2stepahead_maspm", wm, preset, seed=0, checkpoint_dir=cache)
    table = evaluate_agent(model, "2stepahead_maspm", wm, episodes=100)

Trained agents are cached under ``checkpoint_dir`` (a shared folder), one file per agent,
trunk, seed and world model, so the chapter's three notebooks train each agent once; a
file lock makes a second notebook wait for a model the first is training, and an agent
killed mid-run resumes from its last saved part (:func:`thesis_lib.agents.sb3_runs.train`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pandas as pd
import torch

from thesis_lib.agents import sb3_runs
from thesis_lib.agents.dueling_dqn import THESIS_HYPERPARAMETERS, THESIS_MODEL_OVERRIDES
from thesis_lib.agents.predictive_inputs import BUILDERS, PredictiveObservation
from thesis_lib.data.socnav_rollouts import RolloutSpec, load
from thesis_lib.envs.socnav import SOCNAV_V1, SocNavConfig, SocNavEnv
from thesis_lib.envs.socnav.controllers import ORCARobot, SFMRobot
from thesis_lib.envs.socnav.recorder import EpisodeRecorder
from thesis_lib.settings import ExperimentSettings, Settings, per_budget
from thesis_lib.world_models.latent import WorldModel, fit
from thesis_lib.world_models.train import LSTMSettings, VAESettings

#: The five agents of Fig 5.5, by the thesis' names.
AGENTS = {"Dueling DQN": "vanilla", "WM Dueling DQN": "wm", "2StepAhead": "2stepahead",
          "MASPM": "maspm", "2StepAhead-MASPM": "2stepahead_maspm"}
CONTROLLERS = {"RVO2": ORCARobot, "SFM": SFMRobot}
#: The first test episode's seed: far from every training seed.
TEST_SEED = 1_000_000


@dataclass(frozen=True, kw_only=True)
class WorldModelTraining(Settings):
    """The world model the agents look through (§5.2): a VAE and an LSTM on random-policy
    episodes of SocNavGym-v1."""

    episodes: int
    """random-policy episodes to train on (§2.6: 1,000)"""
    vae: VAESettings
    """the VAE's training"""
    lstm: LSTMSettings
    """the LSTM's training (teacher-forced at every step)"""


@dataclass(frozen=True, kw_only=True)
class AgentTraining(Settings):
    """Each Dueling Double DQN agent's training. The thesis trained 200,000 episodes
    (§5.3), far beyond what steps at ``full`` reach here."""

    steps: int
    """env steps per agent and seed"""
    learning_starts: int
    """env steps of random actions before the first update"""
    train_freq: int
    """env steps per gradient update (1: the author's code; 4: three times faster)"""
    author_overrides: bool = True
    """apply the per-model changes of the author's code to the baseline hyper-parameters"""


@dataclass(frozen=True, kw_only=True)
class WorldModelAgentsSettings(ExperimentSettings):
    """Chapter 5 (§5.3, Figs 5.5-5.7): one world model shared by the five agents."""

    world_model: WorldModelTraining
    """the shared world model"""
    agent: AgentTraining
    """every agent's training"""
    test_episodes: int
    """greedy test episodes per agent and seed (§5.3.2: 500)"""
    smooth: int
    """training episodes in the rolling mean of the curves"""


SETTINGS = per_budget(
    smoke=WorldModelAgentsSettings(
        seeds=1, test_episodes=3, smooth=5,
        world_model=WorldModelTraining(episodes=10, vae=VAESettings(epochs=1),
                                       lstm=LSTMSettings(epochs=1)),
        agent=AgentTraining(steps=300, learning_starts=64, train_freq=4)),
    small=WorldModelAgentsSettings(
        seeds=2, test_episodes=50, smooth=50,
        world_model=WorldModelTraining(episodes=200, vae=VAESettings(epochs=20, patience=4),
                                       lstm=LSTMSettings(epochs=15, patience=4)),
        agent=AgentTraining(steps=30_000, learning_starts=1_000, train_freq=4)),
    full=WorldModelAgentsSettings(
        seeds=3, test_episodes=500, smooth=500,
        world_model=WorldModelTraining(episodes=1_000,
                                       vae=VAESettings(epochs=100, patience=10),
                                       lstm=LSTMSettings(epochs=100, patience=10)),
        agent=AgentTraining(steps=2_000_000, learning_starts=10_000, train_freq=1)),
)


def name_of(builder: str) -> str:
    return {v: k for k, v in AGENTS.items()}[builder]


def world_model(preset: Mapping[str, Any], seed: int = 0, checkpoint_dir: Path | None = None,
                config: SocNavConfig = SOCNAV_V1, progress=None) -> WorldModel:
    """The VAE + LSTM of §5.2 trained on ``preset["world_model"]["episodes"]`` random-policy
    episodes (1,000 at full, as in §2.6)."""
    p = preset["world_model"]
    data = load(RolloutSpec(config=config.as_dict(), episodes=p["episodes"], seed=seed))
    return fit(data, seed=seed, vae_settings=p["vae"], lstm_settings=p["lstm"],
               checkpoint_dir=checkpoint_dir, progress=progress)


def hyperparameters(builder: str, net_arch: tuple[int, ...] = (512, 128),
                    use_author_overrides: bool = True, **extra: Any) -> dict[str, Any]:
    """The Dueling DQN settings of ``builder``: the author's baseline, the per-model changes
    of the author's code (when ``use_author_overrides``), the trunk, then ``extra``."""
    hp = {**THESIS_HYPERPARAMETERS}
    if use_author_overrides:
        hp.update(THESIS_MODEL_OVERRIDES.get(name_of(builder), {}))
    hp["policy_kwargs"] = {**hp.get("policy_kwargs", {}), "net_arch": list(net_arch)}
    return {**hp, **extra}


def make_env(builder: str, wm: WorldModel | None, config: SocNavConfig = SOCNAV_V1):
    return PredictiveObservation(SocNavEnv(config), builder, wm if builder != "vanilla" else None)


def checkpoint(builder: str, wm: WorldModel | None, seed: int, checkpoint_dir: Path,
               net_arch: tuple[int, ...] = (512, 128)) -> Path:
    """Where the agent is kept: named by input, trunk, seed and (for world-model inputs)
    the world model's key, so a retrained world model retrains its agents."""
    wm_tag = "none" if builder == "vanilla" or wm is None else wm.lstm_run.key
    return Path(checkpoint_dir) / f"{builder}-{'x'.join(map(str, net_arch))}-s{seed}-wm{wm_tag}.zip"


def train_agent(builder: str, wm: WorldModel | None, preset: Mapping[str, Any], seed: int,
                checkpoint_dir: Path, net_arch: tuple[int, ...] = (512, 128),
                progress: bool = False, device: str = "cpu"):
    """Train (or load) the Dueling Double DQN on ``builder``'s inputs for
    ``preset["agent"]["steps"]`` environment steps."""
    if builder not in BUILDERS:
        raise ValueError(f"unknown agent input {builder!r}; valid: {', '.join(BUILDERS)}")
    a = AgentTraining.of(preset["agent"])
    path = checkpoint(builder, wm, seed, checkpoint_dir, net_arch)
    hp = hyperparameters(builder, net_arch, a["author_overrides"],
                         learning_starts=a["learning_starts"], train_freq=a["train_freq"])
    hp["buffer_size"] = min(hp["buffer_size"], a["steps"])
    torch.manual_seed(seed)
    return sb3_runs.train("DuelingDoubleDQN", lambda: make_env(builder, wm), a["steps"], seed,
                          path, progress=progress, device=device, **hp)


def training_curve(builder: str, wm: WorldModel | None, seed: int, checkpoint_dir: Path,
                   net_arch: tuple[int, ...] = (512, 128)) -> pd.DataFrame:
    """The training episodes of a trained agent: step, return, length, outcome."""
    return sb3_runs.training_curve(checkpoint(builder, wm, seed, checkpoint_dir, net_arch))


def training_seconds(builder: str, wm: WorldModel | None, seed: int, checkpoint_dir: Path,
                     net_arch: tuple[int, ...] = (512, 128)) -> float:
    """Wall-clock seconds the agent's training took."""
    return sb3_runs.training_seconds(checkpoint(builder, wm, seed, checkpoint_dir, net_arch))


def evaluate_agent(model, builder: str, wm: WorldModel | None, episodes: int,
                   seed: int = TEST_SEED, **labels: Any) -> pd.DataFrame:
    """Greedy test episodes, one tidy row each with the nine metrics."""
    return sb3_runs.evaluate(model, make_env(builder, wm), episodes, seed,
                             agent=name_of(builder), **labels)


def evaluate_controller(name: str, episodes: int, seed: int = TEST_SEED,
                        config: SocNavConfig = SOCNAV_V1, **labels: Any) -> pd.DataFrame:
    """The scripted robot ``name`` (``"RVO2"`` or ``"SFM"``) on the agents' test episodes."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; valid: {', '.join(CONTROLLERS)}")
    env = EpisodeRecorder(SocNavEnv(replace(config)), agent=name, **labels)
    for i in range(episodes):
        controller = CONTROLLERS[name]()
        env.reset(seed=seed + i)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(controller(env.unwrapped))
            done = terminated or truncated
    return env.frame().assign(episode=range(episodes))


def evaluate_random(episodes: int, seed: int = TEST_SEED, config: SocNavConfig = SOCNAV_V1,
                    **labels: Any) -> pd.DataFrame:
    """A uniformly random policy on the agents' test episodes (the same seeds), one row per
    episode with the nine metrics: the floor that a learned agent must clear."""
    env = EpisodeRecorder(SocNavEnv(replace(config)), agent="random policy", **labels)
    env.action_space.seed(seed)
    for i in range(episodes):
        env.reset(seed=seed + i)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            done = terminated or truncated
    return env.frame().assign(episode=range(episodes))


#: The competence gate of chapter 5: the best agent's mean final training return must end
#: this far above a random policy's mean return (a quarter of the span from a collision,
#: −1, to the goal, +1), or no comparison between agents means anything.
LEARNED_MARGIN = 0.5


def learned(finals: Mapping[str, float], random_return: float,
            margin: float = LEARNED_MARGIN) -> tuple[bool, str]:
    """Whether the best of ``finals`` (agent → mean final return) ends at least ``margin``
    above ``random_return``, and the numbers in words."""
    best = max(finals, key=finals.get)
    ok = finals[best] >= random_return + margin
    return ok, (f"{best} ends at {finals[best]:.3f}, a random policy at {random_return:.3f}: "
                f"{'at least' if ok else 'less than'} {margin:g} above")
