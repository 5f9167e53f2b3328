"""Chapter 7's comparison (thesis §7.4–7.6): every model trained for the same steps and
seeds in one environment, tested by :mod:`thesis_lib.agents.evaluation`, and summarised as
the rows of Tables 7.3–7.6 and the curves of Figs 7.11 / 7.12.

    env = ENVIRONMENTS["lunarlander"]
    trained = train_model("sac_cglstm_adaptive", env, 20_000, seed=0,
                          store=run.training_store, settings=run.preset)
    episodes = trained.evaluate(episodes=50, seed=TEST_SEED, noise_std=env.test_noise)
    table = per_seed_table(episodes)  # Tables 7.3–7.6 columns per (model, seed)

The models (:data:`MODELS`, keys → the thesis' row names):

- ``sac``, ``ppo``, ``td3``, ``ddpg``: SB3's algorithms through
  :func:`thesis_lib.agents.sb3_runs.train` (checkpointed, resumable), with
  :func:`baseline_kwargs` as their keyword arguments (``settings.sac`` for SAC,
  ``settings.sb3.ppo`` / ``.td3`` / ``.ddpg`` for the others; ``action_noise_std``: SB3's
  ``NormalActionNoise`` of that σ, for TD3 and DDPG);
- ``dreamer_gru`` / ``dreamer_cglstm``: :class:`thesis_lib.agents.dreamer.DreamerV3` with
  the GRU or the CGLSTM as its RSSM cell, through
  :func:`thesis_lib.agents.dreamer.train_dreamer`, with the config ``settings["dreamer"]``;
- ``sac_cglstm_fixed`` / ``sac_cglstm_adaptive``: SAC on the predictive wrapper through
  :func:`thesis_lib.agents.adaptive_sac.train_adaptive_sac`, with a
  ``FixedHorizon(settings["fixed_horizon"])`` or the thesis' ``AdaptiveHorizon(SET_B)``,
  and ``settings["predictor" | "trainer" | "wrapper" | "sac"]``.

Every model of one seed sees the same training seed; every model is tested on the same
episodes (episode ``i`` reset with ``seed + i``) with the same observation noise.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd
from stable_baselines3.common.noise import NormalActionNoise

import thesis_lib.envs  # noqa: F401  (registers LiteSocNavGym-v0)
from thesis_lib.agents import evaluation, sb3_runs
from thesis_lib.agents.adaptive_sac import AdaptiveRun
from thesis_lib.agents.dreamer.config import DreamerConfig
from thesis_lib.agents.horizon import SET_B, AdaptiveHorizon, FixedHorizon
from thesis_lib.agents.observation_noise import ObservationNoise
from thesis_lib.experiments.ch7_adaptive_horizon import (
    LOOKAHEAD,
    MEDIUM_STEPS,
    SAC_MEDIUM,
    SAC_ZOO,
    LookAhead,
    SACParams,
    SB3Params,
    hybrid_run,
)
from thesis_lib.experiments.ch7_dreamer_cell import DREAMER, dreamer_run
from thesis_lib.foundation.settings import (
    ExperimentSettings,
    Settings,
    per_budget,
)
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in


@dataclass(frozen=True)
class Environment:
    """One environment of chapter 7 and how it is tested."""

    env_id: str
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    test_noise: float = 0.0  # σ of the test-time observation noise (§7.6.2)

    def make(self, **overrides: Any) -> gym.Env:
        """The environment; ``overrides`` (e.g. ``render_mode="rgb_array"``) join its
        keyword arguments."""
        return gym.make(self.env_id, **{**dict(self.env_kwargs), **overrides})


ENVIRONMENTS: dict[str, Environment] = {
    # The thesis used LunarLander-v2 (continuous), which gymnasium 1.x renamed v3.
    "lunarlander": Environment("LunarLander-v3", {"continuous": True}, test_noise=0.085),
    "litesocnav": Environment("LiteSocNavGym-v0"),
}

SB3_BASELINES = ("sac", "ppo", "td3", "ddpg")
#: The model-free baselines: the competence gate of the chapter-7 comparisons.
BASELINES = SB3_BASELINES
DREAMERS = {"dreamer_gru": "gru", "dreamer_cglstm": "cglstm"}  # key → RSSM cell
#: The models of Tables 7.3–7.6 built here, as the tables name them.
MODELS: dict[str, str] = {
    "sac": "SAC", "ppo": "PPO", "td3": "TD3", "ddpg": "DDPG",
    "dreamer_gru": "DreamerV3 (GRU)", "dreamer_cglstm": "DreamerV3 + CGLSTM",
    "sac_cglstm_fixed": "SAC + CGLSTM (Fixed Horizon)",
    "sac_cglstm_adaptive": "SAC + CGLSTM (Adaptive Prediction Horizon)",
}
#: Row names the thesis prints differently in some tables.
_THESIS_ALIASES = {"DreamerV3": "DreamerV3 (GRU)"}


@dataclass
class TrainedModel:
    """A trained (or loaded) model of the comparison, with its training log."""

    key: str
    seed: int
    environment: Environment
    agent: Any  # anything with SB3's ``predict``
    curve: pd.DataFrame  # one row per training episode: step, return
    train_seconds: float
    run: AdaptiveRun | None = None  # the hybrids' run (predictor, horizon log)

    @property
    def name(self) -> str:
        return MODELS[self.key]

    def test_env(self, noise_std: float = 0.0, seed: int = 0,
                 render_mode: str | None = None) -> gym.Env:
        """The env one test episode of :meth:`evaluate` runs in, with the observation noise
        of ``noise_std`` (under the predictive wrapper for the hybrids); ``render_mode``
        to watch it (:mod:`thesis_lib.workbook.animation`)."""
        extra = {"render_mode": render_mode} if render_mode else {}
        if self.run is not None:
            run = dataclasses.replace(self.run, env_kwargs={**self.run.env_kwargs, **extra})
            return run.test_env(noise_std, seed=seed)
        env = self.environment.make(**extra)
        return ObservationNoise(env, noise_std) if noise_std else env

    def evaluate(self, episodes: int, seed: int, noise_std: float = 0.0) -> pd.DataFrame:
        """Greedy test episodes (:func:`thesis_lib.agents.evaluation.evaluate`), labelled
        with ``model`` (the thesis' name) and ``train_seed``. For the hybrids the noise
        goes under the predictive wrapper, and the look-ahead counts as inference."""
        return self.evaluate_steps(episodes, seed, noise_std)[0]

    def evaluate_steps(self, episodes: int, seed: int, noise_std: float = 0.0
                       ) -> tuple[pd.DataFrame, pd.DataFrame]:
        """:meth:`evaluate`'s episodes and their steps
        (:func:`thesis_lib.agents.evaluation.evaluate_steps`: each step's inference time,
        entropy and horizon), labelled alike."""
        labels = {"model": self.name, "train_seed": self.seed}
        if self.run is not None:
            env = self.run.test_env(noise_std, seed=seed)
            return evaluation.evaluate_steps(self.agent, env, episodes, seed, **labels)
        return evaluation.evaluate_steps(self.agent, self.environment.make(), episodes, seed,
                                         noise_std=noise_std, **labels)


@dataclass(frozen=True, kw_only=True)
class PPOParams(SB3Params):
    """SB3 PPO's hyper-parameters in the comparison (the others: SB3's defaults)."""

    n_steps: int = 1_024
    """env steps per rollout, between updates"""
    batch_size: int
    """transitions per gradient step"""
    n_epochs: int = 4
    """passes over each rollout"""
    gamma: float = 0.999
    """discount factor"""
    gae_lambda: float = 0.98
    """λ of the generalised advantage estimate"""
    ent_coef: float = 0.01
    """weight of the entropy bonus in the loss"""
    net_arch: tuple[int, ...]
    """hidden layers of the policy and the value networks, SB3's
    ``policy_kwargs["net_arch"]``"""


@dataclass(frozen=True, kw_only=True)
class TD3Params(SB3Params):
    """SB3 TD3's or DDPG's hyper-parameters in the comparison (the others: SB3's
    defaults)."""

    batch_size: int
    """transitions per gradient step"""
    learning_starts: int
    """env steps of random actions before the first update"""
    net_arch: tuple[int, ...]
    """hidden layers of the actor and the critics, SB3's ``policy_kwargs["net_arch"]``"""
    learning_rate: float = 1e-3
    """Adam's learning rate of the actor and the critics"""
    action_noise_std: float = 0.1
    """σ of the Gaussian exploration noise on the actions (SB3's ``NormalActionNoise``;
    SB3 leaves it at none)"""


@dataclass(frozen=True, kw_only=True)
class SB3Baselines(Settings):
    """The hyper-parameters of the SB3 baselines but SAC (whose are the settings' ``sac``,
    which the hybrids' SAC shares)."""

    ppo: PPOParams
    """PPO's"""
    td3: TD3Params
    """TD3's"""
    ddpg: TD3Params
    """DDPG's (TD3's, as the same fields)"""


@dataclass(frozen=True, kw_only=True)
class ComparisonSettings(ExperimentSettings, LookAhead):
    """Tables 7.3-7.6 and Figs 7.11/7.12: every model for the same steps and seeds in one
    environment (the look-ahead fields are the hybrids'). At ``full`` the thesis' §7.4.3:
    500k / 5M steps, batch 64 and hidden 256 for every model, five seeds."""

    steps: int
    """env steps per model and seed (the thesis: 500k LunarLander, 5M LiteSocNavGym)"""
    fixed_horizon: int = 8
    """the horizon of SAC + CGLSTM (Fixed Horizon)"""
    test_episodes: int
    """greedy test episodes per model and seed"""
    smooth: int
    """episodes in the rolling mean of the training curves"""
    sb3: SB3Baselines
    """the hyper-parameters of the SB3 baselines but SAC"""
    sac: SACParams
    """SB3 SAC's hyper-parameters: the SAC baseline's, and the hybrids' SAC's alike"""
    dreamer: DreamerConfig
    """the sizes and rates of both DreamerV3 variants"""
    models: tuple[str, ...] = tuple(MODELS)
    """the models trained when the notebook's ``models`` is None (the others keep their
    rows with the thesis' numbers and ``--plan``'s estimate of what they would cost)"""


#: Tables 7.3 / 7.4 and Fig 7.12 (LunarLander). Off-policy learning starts, batch and
#: networks grow with the budget; PPO's batch is at most 64. ``full``: §7.4.3's batch 64
#: and hidden 256 for every model, five seeds.
LUNARLANDER = per_budget(
    smoke=ComparisonSettings(
        seeds=1, steps=300, test_episodes=2, smooth=2, **LOOKAHEAD["smoke"],
        sac=SAC_ZOO.replace(batch_size=32, learning_starts=100, net_arch=(32, 32)),
        sb3=SB3Baselines(
            ppo=PPOParams(n_steps=128, batch_size=32, n_epochs=2, net_arch=(32, 32)),
            td3=TD3Params(batch_size=32, learning_starts=100, net_arch=(32, 32)),
            ddpg=TD3Params(batch_size=32, learning_starts=100, net_arch=(32, 32))),
        dreamer=DREAMER["smoke"]),
    small=ComparisonSettings(
        seeds=3, steps=15_000, test_episodes=10, smooth=5, **LOOKAHEAD["small"],
        sac=SAC_ZOO.replace(net_arch=(64, 64)),
        sb3=SB3Baselines(
            ppo=PPOParams(batch_size=64, net_arch=(64, 64)),
            td3=TD3Params(batch_size=256, learning_starts=1_000, net_arch=(64, 64)),
            ddpg=TD3Params(batch_size=256, learning_starts=1_000, net_arch=(64, 64))),
        dreamer=DREAMER["small"]),
    # medium: where plain SAC has learned (MEDIUM_STEPS), with §7.4.3's batch 64 and networks
    # (SAC_MEDIUM). DreamerV3's medium is CPU sized (DREAMER["medium"]); until its steps to
    # competence are measured (benchmarks/dreamer_steps_to_competence.py) it is left to be
    # asked for.
    medium=ComparisonSettings(
        seeds=2, steps=MEDIUM_STEPS, test_episodes=50, smooth=10, **LOOKAHEAD["medium"],
        sac=SAC_MEDIUM,
        sb3=SB3Baselines(
            ppo=PPOParams(batch_size=64, net_arch=(256, 256)),
            td3=TD3Params(batch_size=64, learning_starts=10_000, net_arch=(256, 256)),
            ddpg=TD3Params(batch_size=64, learning_starts=10_000, net_arch=(256, 256))),
        dreamer=DREAMER["medium"],
        models=tuple(k for k in MODELS if k not in DREAMERS)),
    full=ComparisonSettings(
        seeds=5, steps=500_000, test_episodes=500, smooth=20, **LOOKAHEAD["full"],
        sac=SAC_ZOO.replace(batch_size=64, learning_starts=10_000, net_arch=(256, 256)),
        sb3=SB3Baselines(
            ppo=PPOParams(batch_size=64, net_arch=(256, 256)),
            td3=TD3Params(batch_size=64, learning_starts=10_000, net_arch=(256, 256)),
            ddpg=TD3Params(batch_size=64, learning_starts=10_000, net_arch=(256, 256))),
        dreamer=DREAMER["full"]),
)
#: Tables 7.5 / 7.6 and Fig 7.11 (LiteSocNavGym): LunarLander's settings, but 5M steps at
#: ``full`` (§7.4.3); ``medium`` is ``small``.
LITESOCNAVGYM = per_budget(
    smoke=LUNARLANDER["smoke"],
    small=LUNARLANDER["small"],
    full=LUNARLANDER["full"].replace(steps=5_000_000),
)


def check_models(keys: Iterable[str]) -> list[str]:
    """``keys`` as a list; a clear error names an unknown one and lists the valid ones."""
    keys = list(keys)
    unknown = [k for k in keys if k not in MODELS]
    if unknown:
        raise ValueError(f"unknown model(s) {', '.join(map(repr, unknown))}; valid: "
                         f"{', '.join(MODELS)}")
    return keys


def horizon_rule(key: str, settings: Mapping[str, Any]) -> FixedHorizon | AdaptiveHorizon:
    """The horizon rule of a hybrid: the thesis' set B, or the fixed baseline's horizon."""
    if key == "sac_cglstm_adaptive":
        return AdaptiveHorizon(SET_B)
    return FixedHorizon(int(settings["fixed_horizon"]))


def baseline_kwargs(key: str, settings: Mapping[str, Any]) -> dict[str, Any]:
    """SB3's keyword arguments of the baseline ``key`` (``"sac"``, ``"ppo"``, ``"td3"`` or
    ``"ddpg"``) in comparison ``settings``; ``action_noise_std`` is still a number (see
    :func:`train_baseline`)."""
    params = settings["sac"] if key == "sac" else settings["sb3"][key]
    return params.sb3_kwargs()


def declare(key: str, environment: Environment, steps: int, seed: int, store: str | Path,
            settings: Mapping[str, Any]) -> TrainingRun:
    """The training run of model ``key`` in the store: its path is keyed by what that model
    trains with (not by the rest of the preset), so notebooks whose settings for it match
    share it."""
    check_models([key])
    if key in DREAMERS:
        return dreamer_run(store, environment.env_id, DREAMERS[key], steps, seed=seed,
                           config=DreamerConfig.of(settings["dreamer"]),
                           env_kwargs=environment.env_kwargs)
    if key not in SB3_BASELINES:
        return hybrid_run(store, horizon_rule(key, settings), steps, seed, look=settings,
                          sac=settings["sac"], env_id=environment.env_id,
                          env_kwargs=environment.env_kwargs)
    kwargs = baseline_kwargs(key, settings)
    name = f"{environment.env_id.split('-')[0].lower()}-{key}-s{seed}"
    ckpt = checkpoint_in(store, name, {"env": environment, "steps": steps, "seed": seed,
                                       "sb3": kwargs}, ".zip")
    return TrainingRun(name, ckpt, train_baseline,
                       kwargs={"key": key, "environment": environment, "steps": steps,
                               "seed": seed, "checkpoint": ckpt, "kwargs": kwargs},
                       steps=steps,
                       family=f"{key}@{environment.env_id}:{kwargs['policy_kwargs']['net_arch']}")


def sb3_arguments(environment: Environment, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`baseline_kwargs` as SB3 takes them: ``action_noise_std`` becomes SB3's
    ``NormalActionNoise`` of that σ on ``environment``'s actions."""
    kwargs = dict(kwargs)
    if std := kwargs.pop("action_noise_std", None):  # SB3 takes a noise object
        n = environment.make().action_space.shape[0]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n), np.full(n, float(std)))
    return kwargs


def train_baseline(key: str, environment: Environment, steps: int, seed: int,
                   checkpoint: Path, kwargs: Mapping[str, Any], device: str = "cpu"):
    """Train (or load) the SB3 baseline ``key`` with keyword arguments ``kwargs``
    (:func:`sb3_arguments`)."""
    return sb3_runs.train(key.upper(), environment.make, steps, seed, checkpoint=checkpoint,
                          device=device, **sb3_arguments(environment, kwargs))


def train_model(key: str, environment: Environment, steps: int, seed: int,
                store: str | Path, settings: Mapping[str, Any],
                device: str = "cpu") -> TrainedModel:
    """Train model ``key`` for ``steps`` env steps (or load the finished run) in the store
    ``store`` at :func:`declare`'s path; ``settings`` as in the module docstring."""
    run = declare(key, environment, steps, seed, store=store, settings=settings)
    trained = run.train(device=device)
    if key in SB3_BASELINES or key in DREAMERS:
        curve = sb3_runs.training_curve(run.checkpoint)[["step", "return"]]
        return TrainedModel(key, seed, environment, agent=trained, curve=curve,
                            train_seconds=sb3_runs.training_seconds(run.checkpoint))
    return TrainedModel(key, seed, environment, agent=trained.model,
                        curve=trained.episodes[["step", "return"]],
                        train_seconds=trained.train_seconds, run=trained)


def training_runs(environment: str) -> Callable[..., list[TrainingRun]]:
    """The declaration of Tables 7.3/7.4 (``"lunarlander"``) or 7.5/7.6 (``"litesocnav"``):
    every selected model (the notebook's ``models``) for every seed."""
    def runs(params: Mapping[str, Any], preset: ComparisonSettings, seeds: Sequence[int],
             store: Path) -> list[TrainingRun]:
        keys = check_models(params.get("models") or preset.models)
        return [declare(key, ENVIRONMENTS[environment], preset.steps, seed, store=store,
                        settings=preset)
                for seed in seeds for key in keys]
    return runs


lunarlander_runs = training_runs("lunarlander")
litesocnav_runs = training_runs("litesocnav")


#: The columns of Tables 7.3–7.6 (as transcribed in data/thesis) → the keys of
#: :func:`thesis_lib.agents.evaluation.summarise`.
TABLE_COLUMNS: dict[str, str] = {
    "success_rate_pct": "success_rate", "avg_return": "average_return",
    "avg_path_length": "average_successful_path_length",
    "weighted_success_efficiency": "weighted_score",
    "avg_inference_time_ms": "inference_ms_per_step",
    "avg_simulation_time_ms": "simulation_ms_per_step",
    "computational_efficiency_h": "evaluation_hours",
}


def per_seed_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """One row per (model, training seed), in :data:`MODELS` order: the Tables 7.3–7.6
    columns (:data:`TABLE_COLUMNS`) over that seed's test episodes."""
    order = {n: i for i, n in enumerate(MODELS.values())}
    rows = []
    for (name, seed), ep in episodes.groupby(["model", "train_seed"], sort=False):
        summary = evaluation.summarise(ep)
        rows.append({"model": name, "seed": seed,
                     **{col: summary[key] for col, key in TABLE_COLUMNS.items()}})
    table = pd.DataFrame(rows)
    return table.sort_values(["model", "seed"], key=lambda c: c.map(order) if c.name ==
                             "model" else c, kind="stable").reset_index(drop=True)


def thesis_rows(table: pd.DataFrame) -> pd.DataFrame:
    """A thesis table (``model`` column) indexed by the names :data:`MODELS` uses."""
    return table.assign(model=table["model"].replace(_THESIS_ALIASES)).set_index("model")
