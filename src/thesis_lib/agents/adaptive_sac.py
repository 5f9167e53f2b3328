"""Train SB3 SAC on a :class:`PredictiveHorizonWrapper`, logging what the horizon rule did.

    result = train_adaptive_sac(AdaptiveHorizon(SET_B), steps=5_000, seed=0,
                                checkpoint=run.checkpoints / "set_b_seed0.zip")
    result.episodes   # one row per training episode: step, return, length, wall_s, horizons
    result.steps      # one row per env step: step, wall_s, horizon, entropy

One run = the wrapper (holding a fresh :class:`SequencePredictor`), SAC built on it and
attached to it, and two callbacks: :class:`PredictorTrainer` (online predictor training)
and :class:`RunRecorder` (per-step horizon/entropy and wall time, per-episode return).

A run is a :class:`~thesis_lib.cache.CachedRun` at the checkpoint's stem: beside
``<name>.zip`` live ``<name>.predictor.pt`` (:func:`predictor_path`), ``<name>.json``
(its key: the settings and the sources of this module and of the env's classes; then the
measured times), ``<name>_episodes.csv`` and ``<name>_steps.csv``. A finished run with
the same key is loaded instead of retrained. There is no mid-run resume: a killed run restarts.

Wall time is measured from the start of ``learn`` (SAC updates, predictor training and the
wrapper's look-ahead included), with ``time.perf_counter``.
"""

from __future__ import annotations

import copy
import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback

from thesis_lib.agents.evaluation import ObservationNoise
from thesis_lib.agents.predictive_wrapper import PredictiveHorizonWrapper
from thesis_lib.agents.predictor import PredictorTrainer, SequencePredictor
from thesis_lib.cache import CachedRun, class_modules
from thesis_lib.outputs import atomic_write

ENV_ID = "LunarLander-v3"
ENV_KWARGS: Mapping[str, Any] = {"continuous": True}


class RunRecorder(BaseCallback):
    """Per env step: wall time, the horizon and entropy the wrapper used for the new
    observation (``info["horizon"]``, 0 while it is not predicting); per finished episode:
    return, length, wall time and the mean horizon/entropy over its steps."""

    def __init__(self) -> None:
        super().__init__()
        self.t0 = 0.0
        self.step_rows: list[tuple[int, float, int, float]] = []
        self.episode_rows: list[dict[str, Any]] = []
        self._ret, self._len, self._first = 0.0, 0, 0

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        wall = time.perf_counter() - self.t0
        info = self.locals["infos"][0]
        self.step_rows.append((self.num_timesteps, wall, int(info.get("horizon", 0)),
                               float(info.get("entropy", np.nan))))
        self._ret += float(np.asarray(self.locals["rewards"]).reshape(-1)[0])
        self._len += 1
        if bool(np.asarray(self.locals["dones"]).reshape(-1)[0]):
            h = np.array([r[2] for r in self.step_rows[self._first:]], dtype=float)
            e = np.array([r[3] for r in self.step_rows[self._first:]], dtype=float)
            used = h > 0
            self.episode_rows.append({
                "episode": len(self.episode_rows) + 1, "step": self.num_timesteps,
                "return": self._ret, "length": self._len, "wall_s": wall,
                "horizon_mean": h[used].mean() if used.any() else np.nan,
                "entropy_mean": np.nanmean(e) if np.isfinite(e).any() else np.nan})
            self._ret, self._len, self._first = 0.0, 0, len(self.step_rows)
        return True

    def steps_frame(self) -> pd.DataFrame:
        return pd.DataFrame(self.step_rows, columns=["step", "wall_s", "horizon", "entropy"])

    def episodes_frame(self) -> pd.DataFrame:
        cols = ["episode", "step", "return", "length", "wall_s", "horizon_mean",
                "entropy_mean"]
        return pd.DataFrame(self.episode_rows, columns=cols)


@dataclass
class AdaptiveRun:
    """A trained (or loaded) run and its logs."""

    model: SAC
    predictor: SequencePredictor
    episodes: pd.DataFrame
    steps: pd.DataFrame
    meta: dict[str, Any]
    loaded: bool  # True when read from the checkpoint rather than trained now
    rule: Callable[[float], int] | None = None
    env_id: str = ENV_ID
    env_kwargs: Mapping[str, Any] = field(default_factory=lambda: dict(ENV_KWARGS))
    wrapper_kwargs: Mapping[str, Any] | None = None

    def test_env(self, noise_std: float = 0.0, seed: int = 0) -> PredictiveHorizonWrapper:
        """A fresh wrapper around a fresh env, holding this run's predictor and rule and
        attached to its model, for test episodes; ``noise_std`` > 0 puts
        :class:`~thesis_lib.agents.evaluation.ObservationNoise` *under* the wrapper, so the
        predictor and the policy both see the noisy observation (as a noisy sensor would).
        Its look-ahead and horizon log start empty."""
        env = make_env(self.env_id, self.env_kwargs)
        if noise_std:
            env = ObservationNoise(env, noise_std)
        wrapped = PredictiveHorizonWrapper(env, self.predictor, self.rule, seed=seed,
                                           **dict(self.wrapper_kwargs or {}))
        return wrapped.attach(self.model)

    @property
    def train_seconds(self) -> float:
        return float(self.meta["train_seconds"])

    @property
    def predictor_ms_per_step(self) -> float:
        """Mean wall time of the wrapper's look-ahead (candidates + rollouts) per step."""
        return float(self.meta["predictor_ms_per_step"])

    def horizon_usage(self) -> dict[int, float]:
        """Fraction of predicted steps that used each horizon (0 = not predicting, left
        out)."""
        h = self.steps["horizon"]
        h = h[h > 0]
        return (h.value_counts(normalize=True).sort_index().to_dict() if len(h) else {})


#: What a finished run leaves beside its stem (``<stem>.json`` marks it finished).
OUTPUTS = (".zip", ".predictor.pt", "_episodes.csv", "_steps.csv")


def make_env(env_id: str = ENV_ID, env_kwargs: Mapping[str, Any] = ENV_KWARGS) -> gym.Env:
    return gym.make(env_id, **dict(env_kwargs))


def train_adaptive_sac(rule: Callable[[float], int], steps: int, seed: int,
                       checkpoint: str | Path, *, env_id: str = ENV_ID,
                       env_kwargs: Mapping[str, Any] = ENV_KWARGS,
                       predictor: Mapping[str, Any] | None = None,
                       trainer: Mapping[str, Any] | None = None,
                       wrapper: Mapping[str, Any] | None = None,
                       sac: Mapping[str, Any] | None = None, device: str = "cpu",
                       force: bool = False) -> AdaptiveRun:
    """SAC + CGLSTM with horizon ``rule`` for ``steps`` env steps, or the finished run.

    ``predictor`` / ``trainer`` / ``wrapper`` are keyword arguments of
    :class:`SequencePredictor`, :class:`PredictorTrainer` and
    :class:`PredictiveHorizonWrapper` (their own defaults for the rest); ``sac`` goes to SB3's
    ``SAC`` (``policy`` defaults to ``"MlpPolicy"``, ``buffer_size`` to ``steps``)."""
    pred_kw, train_kw, wrap_kw = dict(predictor or {}), dict(trainer or {}), dict(wrapper or {})
    # deep copies: SB3 writes into policy_kwargs, which would change the caller's settings
    sac_kw = copy.deepcopy({"policy": "MlpPolicy", "buffer_size": steps, **(sac or {})})
    settings = json.loads(json.dumps(
        {"rule": repr(rule), "steps": steps, "seed": seed, "env_id": env_id,
         "env_kwargs": dict(env_kwargs), "predictor": pred_kw, "trainer": train_kw,
         "wrapper": wrap_kw, "sac": sac_kw}, default=str))
    base = make_env(env_id, env_kwargs)
    stem = Path(checkpoint).with_name(Path(checkpoint).name.removesuffix(".zip"))
    run = CachedRun(stem, settings, [__name__, *class_modules(base)])
    with run.locked():
        if not force and run.finished(*OUTPUTS):
            env = PredictiveHorizonWrapper(base, SequencePredictor.load(run.path(".predictor.pt")),
                                           rule, seed=seed, **wrap_kw)
            model = SAC.load(run.path(".zip"), env=env, device=device)
            env.attach(model)
            return AdaptiveRun(model, env.predictor, pd.read_csv(run.path("_episodes.csv")),
                               pd.read_csv(run.path("_steps.csv")), run.meta, True, rule,
                               env_id, env_kwargs, wrap_kw)
        run.begin(OUTPUTS, fresh=True)  # no mid-run resume: a killed run restarts
        torch.manual_seed(seed)  # the predictor's first weights: from the seed, not the process
        pred = SequencePredictor(base.observation_space.shape[0], base.action_space.shape[0],
                                 **pred_kw)
        env = PredictiveHorizonWrapper(base, pred, rule, seed=seed, **wrap_kw)
        model = SAC(env=env, seed=seed, device=device, verbose=0, **copy.deepcopy(sac_kw))
        env.attach(model)
        callback = PredictorTrainer(pred, seed=seed, **train_kw)
        recorder = RunRecorder()
        t0 = time.perf_counter()
        model.learn(steps, callback=[callback, recorder])
        train_seconds = time.perf_counter() - t0
        meta = {"train_seconds": train_seconds,
                "predictor_seconds": env.timing.total_s, "predicted_steps": env.timing.steps,
                "predictor_ms_per_step": 1e3 * env.timing.per_step_s,
                "predictor_updates": int(pred.n_updates),
                "predictor_final_loss": callback.losses[-1] if callback.losses else None,
                "horizon_counts": {str(k): v for k, v in sorted(env.horizon_counts.items())}}
        episodes, step_log = recorder.episodes_frame(), recorder.steps_frame()
        atomic_write(run.path(".zip"), model.save)
        atomic_write(run.path(".predictor.pt"), pred.save)
        atomic_write(run.path("_episodes.csv"), lambda p: episodes.to_csv(p, index=False))
        atomic_write(run.path("_steps.csv"), lambda p: step_log.to_csv(p, index=False))
        run.finish(**meta)  # last: it marks the run finished
    return AdaptiveRun(model, pred, episodes, step_log, run.meta, False, rule, env_id,
                       env_kwargs, wrap_kw)
