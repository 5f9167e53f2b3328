"""Train SB3 SAC on a :class:`PredictiveHorizonWrapper`, logging what the horizon rule did.

    result = train_adaptive_sac(AdaptiveHorizon(SET_B), steps=5_000, seed=0,
                                checkpoint=run.checkpoints / "set_b_seed0.zip")
    result.episodes   # one row per training episode: step, return, length, wall_s, horizons
    result.steps      # one row per env step: step, wall_s, horizon, entropy

One run = the wrapper (holding a fresh :class:`SequencePredictor`), SAC built on it and
attached to it, and two callbacks: :class:`PredictorTrainer` (online predictor training)
and :class:`RunRecorder` (per-step horizon/entropy and wall time, per-episode return).

The plumbing is :func:`thesis_lib.agents.resumable.train_resumable`'s; this module holds
the method. A run is a :class:`~thesis_lib.foundation.cache.CachedRun` at the checkpoint's
stem: beside ``<name>.zip`` live ``<name>.predictor.pt`` (:func:`predictor_path`), ``<name>.json``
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
wrapper's look-ahead and the parts' writing included), with ``time.perf_counter``; the
process's CPU seconds over the same span (``train_cpu_seconds``, ``time.process_time``)
are what a run costs whatever else shared the machine, so runs trained in different
batches compare on them.
"""

from __future__ import annotations

import copy
import json
import time
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pandas as pd
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback

from thesis_lib.agents.observation_noise import ObservationNoise
from thesis_lib.agents.predictive_wrapper import PredictiveHorizonWrapper
from thesis_lib.agents.predictor import PredictorTrainer, SequencePredictor
from thesis_lib.agents.resumable import Method, Session, Writer, train_resumable
from thesis_lib.agents.training_logs import MONITOR, read_monitor
from thesis_lib.foundation.cache import CachedRun, class_modules

ENV_ID = "LunarLander-v3"
ENV_KWARGS: Mapping[str, Any] = {"continuous": True}


class RunRecorder(BaseCallback):
    """Per env step: wall time, the horizon and entropy the wrapper used for the new
    observation (``info["horizon"]``, 0 while it is not predicting); per finished episode:
    return, length, wall time and the mean horizon/entropy over its steps."""

    def __init__(self) -> None:
        super().__init__()
        self.t0, self.wall_offset = 0.0, 0.0
        self.cpu0, self.cpu_offset = 0.0, 0.0
        self.step_rows: list[tuple[int, float, int, float]] = []
        self.episode_rows: list[dict[str, Any]] = []
        self._ret, self._len, self._first = 0.0, 0, 0

    def resume(self, step_rows: list[tuple[int, float, int, float]],
               episode_rows: list[dict[str, Any]], wall_s: float, cpu_s: float = 0.0) -> None:
        """Carry on from a part's rows, ``wall_s`` seconds (``cpu_s`` CPU seconds) into the
        run; the episode in progress then was dropped (the env restarts), its steps stay in
        ``step_rows``."""
        self.step_rows, self.episode_rows = [tuple(r) for r in step_rows], list(episode_rows)
        self.wall_offset, self.cpu_offset = wall_s, cpu_s
        self._ret, self._len, self._first = 0.0, 0, len(self.step_rows)

    def _on_training_start(self) -> None:
        self.t0, self.cpu0 = time.perf_counter(), time.process_time()

    def cpu(self) -> float:
        """CPU seconds of this process since the run started (its parts before a resume
        included): what the run cost, whatever else shared the machine."""
        return self.cpu_offset + time.process_time() - self.cpu0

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
        :class:`~thesis_lib.agents.observation_noise.ObservationNoise` *under* the wrapper, so the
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
    def train_cpu_seconds(self) -> float:
        """The run's CPU seconds (NaN for a run recorded before they were kept)."""
        return float(self.meta.get("train_cpu_seconds", float("nan")))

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


def training_curve(checkpoint: str | Path) -> pd.DataFrame:
    """The training episodes of ``checkpoint``'s run from its Monitor CSV: step (the
    cumulative episode length), return, length, outcome."""
    stem = Path(checkpoint).name.removesuffix(".zip")
    return read_monitor(Path(checkpoint).with_name(stem + MONITOR))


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
        "train_cpu_seconds": recorder.cpu(),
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
                    state["train_seconds"], state.get("train_cpu_seconds", 0.0))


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
    method = _AdaptiveSAC(base=base, rule=rule, seed=seed, device=device, predictor_kw=pred_kw,
                          trainer_kw=train_kw, wrapper_kw=wrap_kw, sac_kw=sac_kw,
                          env_id=env_id, env_kwargs=env_kwargs)
    stem = Path(checkpoint).with_name(Path(checkpoint).name.removesuffix(".zip"))
    return train_resumable(method, stem=stem, settings=settings,
                           modules=[__name__, *class_modules(base)], total_timesteps=steps,
                           save_every=save_every, force=force)


@dataclass(kw_only=True)
class _AdaptiveSAC(Method[SAC, AdaptiveRun]):
    """SAC on a :class:`PredictiveHorizonWrapper` around ``base`` (holding a fresh
    :class:`SequencePredictor`), with the :class:`PredictorTrainer` and
    :class:`RunRecorder` callbacks; a part is SAC, its replay buffer and the rest of the
    run's state (:func:`_state`), written last."""

    base: gym.Env
    rule: Callable[[float], int]
    seed: int
    device: str
    predictor_kw: dict[str, Any]
    trainer_kw: dict[str, Any]
    wrapper_kw: dict[str, Any]
    sac_kw: dict[str, Any]
    env_id: str
    env_kwargs: Mapping[str, Any]
    outputs: ClassVar[tuple[str, ...]] = (".zip", ".predictor.pt", "_episodes.csv",
                                          "_steps.csv")
    part: ClassVar[Mapping[str, str]] = {"model": "part_{steps}_steps.zip",
                                         "buffer": "part_replay_buffer_{steps}_steps.pkl",
                                         "state": "part_{steps}_steps.pt"}
    # built by build(), read by the later hooks
    predictor: SequencePredictor = field(init=False, repr=False)
    env: PredictiveHorizonWrapper = field(init=False, repr=False)
    trainer: PredictorTrainer = field(init=False, repr=False)
    recorder: RunRecorder = field(init=False, repr=False)
    logs: tuple[pd.DataFrame, pd.DataFrame] = field(init=False, repr=False)

    def load(self, run: CachedRun) -> AdaptiveRun:
        predictor = SequencePredictor.load(run.path(".predictor.pt"))
        env = PredictiveHorizonWrapper(self.base, predictor, self.rule, seed=self.seed,
                                       **self.wrapper_kw)
        model = SAC.load(run.path(".zip"), env=env, device=self.device)
        env.attach(model)
        return self._run(model, predictor=predictor,
                         episodes=pd.read_csv(run.path("_episodes.csv")),
                         steps=pd.read_csv(run.path("_steps.csv")), meta=run.meta, loaded=True)

    def build(self, session: Session) -> SAC:
        torch.manual_seed(self.seed)  # the predictor's first weights: from the seed only
        self.predictor = SequencePredictor(self.base.observation_space.shape[0],
                                           self.base.action_space.shape[0], **self.predictor_kw)
        self.env = PredictiveHorizonWrapper(self.base, self.predictor, self.rule, seed=self.seed,
                                            **self.wrapper_kw)
        self.trainer = PredictorTrainer(self.predictor, seed=self.seed, **self.trainer_kw)
        self.recorder = RunRecorder()
        outer, tensorboard = session.monitored(self.env), str(session.tensorboard)
        if session.part is None:
            model = SAC(env=outer, seed=self.seed, device=self.device, verbose=0,
                        tensorboard_log=tensorboard, **copy.deepcopy(self.sac_kw))
        else:  # the predictor, its trainer, the logs and the wrapper's counters first
            state = torch.load(session.part["state"], weights_only=False)
            _restore(state, self.env, self.trainer, self.recorder)
            model = SAC.load(session.part["model"], env=outer, device=self.device,
                             tensorboard_log=tensorboard)
            model.set_random_seed(self.seed + session.resumed_at)  # reproducible, not identical
            model.load_replay_buffer(session.part["buffer"])
        self.env.attach(model)
        return model

    def learn(self, model: SAC, steps: int, session: Session) -> None:
        # a resumed run continues the same TensorBoard log (SAC_1)
        model.learn(steps, callback=[self.trainer, self.recorder, session.callback()],
                    reset_num_timesteps=session.resumed_at is None, tb_log_name="SAC")

    def save_part(self, model: SAC) -> dict[str, Writer]:
        def state(path: Path) -> None:
            torch.save(_state(self.env, self.trainer, self.recorder), path)

        return {"model": model.save, "buffer": model.save_replay_buffer, "state": state}

    def save(self, model: SAC) -> dict[str, Writer]:
        self.logs = (self.recorder.episodes_frame(), self.recorder.steps_frame())
        episodes, step_log = self.logs
        return {".zip": model.save, ".predictor.pt": self.predictor.save,
                "_episodes.csv": lambda p: episodes.to_csv(p, index=False),
                "_steps.csv": lambda p: step_log.to_csv(p, index=False)}

    def meta(self, model: SAC, seconds: float) -> dict[str, Any]:
        timing, losses = self.env.timing, self.trainer.losses
        return {"train_seconds": self.recorder.wall_offset + seconds,
                "train_cpu_seconds": self.recorder.cpu(),
                "predictor_seconds": timing.total_s, "predicted_steps": timing.steps,
                "predictor_ms_per_step": 1e3 * timing.per_step_s,
                "predictor_updates": int(self.predictor.n_updates),
                "predictor_final_loss": losses[-1] if losses else None,
                "horizon_counts": {str(k): v for k, v in sorted(self.env.horizon_counts.items())}}

    def result(self, model: SAC, run: CachedRun) -> AdaptiveRun:
        episodes, step_log = self.logs
        return self._run(model, predictor=self.predictor, episodes=episodes, steps=step_log,
                         meta=run.meta, loaded=False)

    def _run(self, model: SAC, **logs: Any) -> AdaptiveRun:
        return AdaptiveRun(model=model, rule=self.rule, env_id=self.env_id,
                           env_kwargs=self.env_kwargs, wrapper_kwargs=self.wrapper_kw, **logs)
