"""Chapter 5's experiment: Dueling Double DQN agents over the world-model inputs, trained
on SocNavGym-v1, and the scripted ORCA and SFM robots, each tested on the same episodes.

    run = declare("2stepahead_maspm", seed=0, preset=preset, store=store)
    model = run.train()  # the shared world model first, then the agent
    wm = world_model(preset, checkpoint_dir=world_model_dir(store))
    table = evaluate_agent(model, "2stepahead_maspm", wm, episodes=100)

Each agent is a declared training run (:func:`declare`) in the budget's store, one per
input, trunk and seed, so the chapter's three notebooks train each agent once (the batch
runner trains them first, spread over its workers); a file lock makes a second process
wait for a model the first is training, and an agent killed mid-run resumes from its last
saved part (:func:`thesis_lib.agents.sb3_runs.train`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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
from thesis_lib.envs.socnav.recorder import EpisodeRecorder, record_test_episodes
from thesis_lib.foundation.settings import ExperimentSettings, Settings, per_budget
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in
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


def world_model_dir(store: str | Path) -> Path:
    """Where the shared world model is kept, beside the agents in the store."""
    return Path(store) / "socnav_ch5_world_model"


def declare(builder: str, seed: int, preset: Mapping[str, Any], store: str | Path, *,
            net_arch: tuple[int, ...] = (512, 128)) -> TrainingRun:
    """The training run of the Dueling Double DQN on ``builder``'s inputs: named by input,
    trunk and seed, keyed by the agent's and (for world-model inputs) the world model's
    settings, so the chapter's three notebooks share it."""
    if builder not in BUILDERS:
        raise ValueError(f"unknown agent input {builder!r}; valid: {', '.join(BUILDERS)}")
    a = AgentTraining.of(preset["agent"])
    wm = None if builder == "vanilla" else WorldModelTraining.of(preset["world_model"])
    name = f"socnav-dqn_{builder}-{'x'.join(map(str, net_arch))}-s{seed}"
    ckpt = checkpoint_in(store, name, {"agent": a, "world_model": wm, "seed": seed,
                                       "net_arch": list(net_arch)}, ".zip")
    return TrainingRun(name, ckpt, train_declared,
                       kwargs={"builder": builder, "seed": seed, "checkpoint": ckpt, "agent": a,
                               "world_model_settings": wm, "store": Path(store),
                               "net_arch": tuple(net_arch)},
                       steps=a.steps,
                       family=f"dqn_{builder}@socnav-v1:{'x'.join(map(str, net_arch))}")


def train_declared(builder: str, seed: int, checkpoint: Path, agent: AgentTraining, *,
                   world_model_settings: WorldModelTraining | None, store: Path,
                   net_arch: tuple[int, ...] = (512, 128), device: str = "cpu"):
    """A declared agent's training: the shared world model first (trained once, by whichever
    run needs it first), then the agent (:func:`train_agent`)."""
    wm = (None if world_model_settings is None else
          world_model({"world_model": world_model_settings}, checkpoint_dir=world_model_dir(store)))
    return train_agent(builder, wm, {"agent": agent}, seed, checkpoint=checkpoint,
                       net_arch=net_arch, device=device)


def train_agent(builder: str, wm: WorldModel | None, preset: Mapping[str, Any], seed: int, *,
                checkpoint: Path, net_arch: tuple[int, ...] = (512, 128),
                progress: bool = False, device: str = "cpu"):
    """Train (or load) the Dueling Double DQN on ``builder``'s inputs for
    ``preset["agent"]["steps"]`` environment steps, at ``checkpoint`` (:func:`declare`'s).
    The world model's key joins the agent's: a retrained world model retrains it."""
    if builder not in BUILDERS:
        raise ValueError(f"unknown agent input {builder!r}; valid: {', '.join(BUILDERS)}")
    a = AgentTraining.of(preset["agent"])
    hp = hyperparameters(builder, net_arch, a["author_overrides"],
                         learning_starts=a["learning_starts"], train_freq=a["train_freq"])
    hp["buffer_size"] = min(hp["buffer_size"], a["steps"])
    torch.manual_seed(seed)
    wm_key = None if builder == "vanilla" or wm is None else wm.lstm_run.key
    return sb3_runs.train("DuelingDoubleDQN", lambda: make_env(builder, wm),
                          total_timesteps=a["steps"], seed=seed, checkpoint=checkpoint,
                          progress=progress, device=device,
                          depends_on={"world_model": wm_key}, **hp)


def training_runs(agents: Sequence[str] | None = None, trunks: Sequence[tuple[int, ...]] = (
        (512, 128),)):
    """The declaration of a chapter-5 notebook: ``agents`` (default: all five) on each of
    ``trunks``, for every seed."""
    def runs(params: Mapping[str, Any], preset: WorldModelAgentsSettings,
             seeds: Sequence[int], store: Path) -> list[TrainingRun]:
        return [declare(builder, seed, preset, store, net_arch=arch) for builder in
                (agents or list(AGENTS.values())) for arch in trunks for seed in seeds]
    return runs


#: Figs 5.5-5.7: the five agents; §5.3: the plain agent on both trunks.
agents_runs = training_runs()
trunk_runs = training_runs(["vanilla"], [(128, 128), (512, 128)])


def evaluate_agent(model, builder: str, wm: WorldModel | None, episodes: int,
                   seed: int = TEST_SEED, **labels: Any) -> pd.DataFrame:
    """Greedy test episodes, one tidy row each with the nine metrics."""
    return record_test_episodes(model, make_env(builder, wm), episodes, seed,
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
