"""Train SB3 SAC on a :class:`PredictiveHorizonWrapper`, logging what the horizon rule did.

    result = train_adaptive_sac(AdaptiveHorizon(SET_B), steps=5_000, seed=0,
                                checkpoint=run.checkpoints / "set_b_seed0.zip")
    result.episodes   # one row per training episode: step, return, length, wall_s, horizons
    result.steps      # one row per env step: step, wall_s, horizon, entropy

One run = the wrapper (holding a fresh :class:`SequencePredictor`), SAC built on it and
attached to it, and two callbacks: :class:`PredictorTrainer` (online predictor training)
and :class:`RunRecorder` (per-step horizon/entropy and wall time, per-episode return).

A run is a :class:`~thesis_lib.foundation.cache.CachedRun` at the checkpoint's stem: beside
``<name>.zip`` live ``<name>.predictor.pt`` (:func:`predictor_path`), ``<name>.json``
(its key: the settings and the sources of this module and of the env's classes; then the
measured times), ``<name>_episodes.csv``, ``<name>_steps.csv``, ``<name>.monitor.csv``
(SB3's Monitor CSV, one row per training episode; :func:`training_curve` reads it) and
``<name>_tb/`` (SB3's TensorBoard log ``SAC_1``, with the predictor's ``predictor/loss``).
While training, the step count goes to :class:`thesis_lib.foundation.progress.Progress` (the batch
runner's progress file). A finished run with the same key is loaded instead of retrained.

Every ``save_every`` steps a resumable part goes to ``<name>_parts/``: SAC and its replay
buffer (SB3's zip and pickle), a copy of the Monitor CSV, and ``part_<n>_steps.pt`` with
the predictor (weights, normalisation, ``n_updates``), the :class:`PredictorTrainer`'s
state (its :class:`SequenceBuffer`, Adam, generator, losses), the :class:`RunRecorder`'s
rows, the wrapper's counters and generator, and the seconds trained so far. A killed run
resumes from the latest complete part: the same step count, not bit for bit the same
run (a new episode starts and SB3's generators are reseeded from the seed and the step);
``train_seconds`` and the logs' ``wall_s`` add up the parts, ``resumed_at`` says from which
step. ``force=True`` retrains from scratch.

Wall time is measured from the start of ``learn`` (SAC updates, predictor training, the
wrapper's look-ahead and the parts' writing included), with ``time.perf_counter``.
"""

from __future__ import annotations

import copy
import json
import re
import time
from collections import Counter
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
from thesis_lib.agents.training_logs import (
    MONITOR,
    TENSORBOARD,
    ProgressCallback,
    close_logger,
    fresh_tensorboard,
    keep_monitor,
    monitor_part,
    monitored,
    read_monitor,
    stop_monitor,
)
from thesis_lib.foundation.cache import CachedRun, class_modules
from thesis_lib.foundation.outputs import atomic_write

ENV_ID = "LunarLander-v3"
ENV_KWARGS: Mapping[str, Any] = {"continuous": True}


class RunRecorder(BaseCallback):
    """Per env step: wall time, the horizon and entropy the wrapper used for the new
    observation (``info["horizon"]``, 0 while it is not predicting); per finished episode:
    return, length, wall time and the mean horizon/entropy over its steps."""

    def __init__(self) -> None:
        super().__init__()
        self.t0, self.wall_offset = 0.0, 0.0
        self.step_rows: list[tuple[int, float, int, float]] = []
        self.episode_rows: list[dict[str, Any]] = []
        self._ret, self._len, self._first = 0.0, 0, 0

    def resume(self, step_rows: list[tuple[int, float, int, float]],
               episode_rows: list[dict[str, Any]], wall_s: float) -> None:
        """Carry on from a part's rows, ``wall_s`` seconds into the run; the episode in
        progress then was dropped (the env restarts), its steps stay in ``step_rows``."""
        self.step_rows, self.episode_rows = [tuple(r) for r in step_rows], list(episode_rows)
        self.wall_offset = wall_s
        self._ret, self._len, self._first = 0.0, 0, len(self.step_rows)

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def wall(self) -> float:
        """Seconds since the run started (the parts before a resume included)."""
        return self.wall_offset + time.perf_counter() - self.t0

    def _on_step(self) -> bool:
        wall = self.wall()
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
OUTPUTS = (".zip", ".predictor.pt", "_episodes.csv", "_steps.csv", MONITOR)
_PART = re.compile(r"part_(\d+)_steps\.pt$")


def training_curve(checkpoint: str | Path) -> pd.DataFrame:
    """The training episodes of ``checkpoint``'s run from its Monitor CSV: step (the
    cumulative episode length), return, length, outcome."""
    stem = Path(checkpoint).name.removesuffix(".zip")
    return read_monitor(Path(checkpoint).with_name(stem + MONITOR))


def _part(parts: Path, steps: int | str) -> tuple[Path, Path, Path, Path]:
    """SAC, its replay buffer, the Monitor CSV's copy and the rest of the part at ``steps``
    (the last written: its presence makes the part complete)."""
    return (parts / f"part_{steps}_steps.zip", parts / f"part_replay_buffer_{steps}_steps.pkl",
            monitor_part(parts, steps), parts / f"part_{steps}_steps.pt")


def _state(env: PredictiveHorizonWrapper, trainer: PredictorTrainer, recorder: RunRecorder
           ) -> dict[str, Any]:
    """What a part keeps beside SAC: predictor, its trainer, the logs, the wrapper's
    counters (only public attributes of the predictor, trainer and wrapper)."""
    buf, n = trainer.buffer, len(trainer.buffer)  # the filled slots: [:n] until it wraps
    return {
        "predictor": trainer.predictor.state_dict(),  # weights, normalisation, n_updates
        "trainer": {"capacity": buf.capacity, "states": buf.states[:n].copy(),
                    "actions": buf.actions[:n].copy(), "dones": buf.dones[:n].copy(),
                    "pos": buf.pos, "full": buf.full,
                    "n_added": buf.n_added, "optimizer": trainer.optimizer.state_dict(),
                    "rng": trainer.rng.bit_generator.state, "losses": list(trainer.losses),
                    "loss_steps": list(trainer.loss_steps), "n_calls": trainer.n_calls},
        "recorder": {"step_rows": list(recorder.step_rows),
                     "episode_rows": list(recorder.episode_rows)},
        "wrapper": {"timing_s": env.timing.total_s, "timing_steps": env.timing.steps,
                    "horizon_counts": dict(env.horizon_counts),
                    "agent_seconds": env.agent_seconds, "rng": env.rng.bit_generator.state},
        "train_seconds": recorder.wall(),
    }


def _restore(state: Mapping[str, Any], env: PredictiveHorizonWrapper,
             trainer: PredictorTrainer, recorder: RunRecorder) -> None:
    """Put a part's :func:`_state` back into a freshly built wrapper, trainer and recorder."""
    trainer.predictor.load_state_dict(state["predictor"])
    t, buf = state["trainer"], trainer.buffer
    if t["capacity"] != buf.capacity:
        raise ValueError(f"the part's predictor buffer holds {t['capacity']} entries, "
                         f"this run's {buf.capacity}")
    n = len(t["dones"])
    buf.states[:n], buf.actions[:n], buf.dones[:n] = t["states"], t["actions"], t["dones"]
    buf.pos, buf.full, buf.n_added = t["pos"], t["full"], t["n_added"]
    if len(buf):  # the episode in progress at the part ends there (the env restarts)
        buf.dones[(buf.pos - 1) % buf.capacity] = True
    trainer.optimizer.load_state_dict(t["optimizer"])
    trainer.rng.bit_generator.state = t["rng"]
    trainer.losses, trainer.loss_steps = list(t["losses"]), list(t["loss_steps"])
    trainer.n_calls = t["n_calls"]  # its train_every schedule counts calls
    w = state["wrapper"]
    env.timing.total_s, env.timing.steps = w["timing_s"], w["timing_steps"]
    env.horizon_counts = Counter(w["horizon_counts"])
    env.agent_seconds = w["agent_seconds"]
    env.rng.bit_generator.state = w["rng"]
    recorder.resume(state["recorder"]["step_rows"], state["recorder"]["episode_rows"],
                    state["train_seconds"])


class _LatestPart(BaseCallback):
    """Every ``every`` steps, at the end of a rollout (the replay buffer and the callbacks
    have seen every counted step), the part of :func:`_part`; only the latest is kept."""

    def __init__(self, every: int, run: CachedRun, env: PredictiveHorizonWrapper,
                 trainer: PredictorTrainer, recorder: RunRecorder):
        super().__init__()
        self.every, self.run, self.last = every, run, 0
        self.env, self.trainer, self.recorder = env, trainer, recorder

    def _on_training_start(self) -> None:
        self.last = self.model.num_timesteps

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        steps = self.model.num_timesteps
        if steps - self.last < self.every:
            return
        self.last, keep = steps, _part(self.run.parts, steps)
        keep_monitor(self.run, keep[2])
        atomic_write(keep[0], self.model.save)
        atomic_write(keep[1], self.model.save_replay_buffer)
        state = _state(self.env, self.trainer, self.recorder)
        atomic_write(keep[3], lambda p: torch.save(state, p))
        for old in self.run.parts.iterdir():
            if old not in keep:
                old.unlink()


def make_env(env_id: str = ENV_ID, env_kwargs: Mapping[str, Any] = ENV_KWARGS) -> gym.Env:
    return gym.make(env_id, **dict(env_kwargs))


def train_adaptive_sac(rule: Callable[[float], int], steps: int, seed: int,
                       checkpoint: str | Path, *, env_id: str = ENV_ID,
                       env_kwargs: Mapping[str, Any] = ENV_KWARGS,
                       predictor: Mapping[str, Any] | None = None,
                       trainer: Mapping[str, Any] | None = None,
                       wrapper: Mapping[str, Any] | None = None,
                       sac: Mapping[str, Any] | None = None, device: str = "cpu",
                       force: bool = False, save_every: int | None = None) -> AdaptiveRun:
    """SAC + CGLSTM with horizon ``rule`` for ``steps`` env steps, or the finished run.

    ``predictor`` / ``trainer`` / ``wrapper`` are keyword arguments of
    :class:`SequencePredictor`, :class:`PredictorTrainer` and
    :class:`PredictiveHorizonWrapper` (their own defaults for the rest); ``sac`` goes to SB3's
    ``SAC`` (``policy`` defaults to ``"MlpPolicy"``, ``buffer_size`` to ``steps``). An
    unfinished run with the same key resumes from its latest part, saved every
    ``save_every`` steps (default: a tenth of the run); ``force`` retrains from scratch."""
    pred_kw, train_kw, wrap_kw = dict(predictor or {}), dict(trainer or {}), dict(wrapper or {})
    # deep copies: SB3 writes into policy_kwargs, which would change the caller's settings
    sac_kw = copy.deepcopy({"policy": "MlpPolicy", "buffer_size": steps, **(sac or {})})
    sac_kw.pop("tensorboard_log", None)  # always <stem>_tb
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
        run.begin(OUTPUTS, fresh=force)
        parts = run.parts
        done = sorted(int(m[1]) for p in parts.glob("part_*_steps.pt")
                      if (m := _PART.search(p.name))
                      and all(f.exists() for f in _part(parts, m[1])))
        resumed_at = done[-1] if done else None
        tensorboard = str(run.path(TENSORBOARD) if done else fresh_tensorboard(run))
        torch.manual_seed(seed)  # the predictor's first weights: from the seed, not the process
        pred = SequencePredictor(base.observation_space.shape[0], base.action_space.shape[0],
                                 **pred_kw)
        env = PredictiveHorizonWrapper(base, pred, rule, seed=seed, **wrap_kw)
        callback = PredictorTrainer(pred, seed=seed, **train_kw)
        recorder = RunRecorder()
        outer = monitored(env, run, _part(parts, resumed_at)[2] if done else None)
        if done:  # resume from the latest complete part
            sac_path, buffer_path, _, state_path = _part(parts, resumed_at)
            _restore(torch.load(state_path, weights_only=False), env, callback, recorder)
            model = SAC.load(sac_path, env=outer, device=device, tensorboard_log=tensorboard)
            model.set_random_seed(seed + resumed_at)  # reproducible, not identical
            model.load_replay_buffer(buffer_path)
        else:
            model = SAC(env=outer, seed=seed, device=device, verbose=0,
                        tensorboard_log=tensorboard, **copy.deepcopy(sac_kw))
        env.attach(model)
        every = save_every or max(steps // 10, 1)
        callbacks = [callback, recorder, _LatestPart(every, run, env, callback, recorder),
                     ProgressCallback(steps)]
        t0 = time.perf_counter()
        try:  # a resumed run continues the same TensorBoard log (SAC_1)
            model.learn(steps - model.num_timesteps, callback=callbacks,
                        reset_num_timesteps=not done, tb_log_name="SAC")
        finally:
            stop_monitor(outer)
            close_logger(model)
        train_seconds = recorder.wall_offset + time.perf_counter() - t0
        meta = {"train_seconds": train_seconds,
                "predictor_seconds": env.timing.total_s, "predicted_steps": env.timing.steps,
                "predictor_ms_per_step": 1e3 * env.timing.per_step_s,
                "predictor_updates": int(pred.n_updates),
                "predictor_final_loss": callback.losses[-1] if callback.losses else None,
                "horizon_counts": {str(k): v for k, v in sorted(env.horizon_counts.items())},
                "resumed_at": resumed_at}
        episodes, step_log = recorder.episodes_frame(), recorder.steps_frame()
        atomic_write(run.path(".zip"), model.save)
        atomic_write(run.path(".predictor.pt"), pred.save)
        atomic_write(run.path("_episodes.csv"), lambda p: episodes.to_csv(p, index=False))
        atomic_write(run.path("_steps.csv"), lambda p: step_log.to_csv(p, index=False))
        run.finish(**meta)  # last: it marks the run finished
    return AdaptiveRun(model, pred, episodes, step_log, run.meta, False, rule, env_id,
                       env_kwargs, wrap_kw)
