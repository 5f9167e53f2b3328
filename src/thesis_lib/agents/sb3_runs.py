"""Train, checkpoint, resume and evaluate Stable-Baselines3 agents (§2.5.1, chapter 7).

    model = train("SAC", lambda: SocNavEnv(cfg), 20_000, seed=0,
                  checkpoint=run.checkpoints / "sac_seed0.zip", learning_starts=100)
    table = evaluate(model, SocNavEnv(cfg), episodes=50, seed=10_000, frame="robot")

A run is a :class:`~thesis_lib.foundation.cache.CachedRun` at the checkpoint's stem: beside
``<name>.zip`` live ``<name>.json`` (its key: the settings the model was trained with and
the sources of this module and of the env's classes; any difference retrains from
scratch), ``<name>.monitor.csv`` (SB3's Monitor CSV, one row per training episode with its
``outcome``; :func:`training_curve` reads it), ``<name>_tb/`` (SB3's TensorBoard log,
``<algo>_1``) and, while training, ``<name>_parts/`` (the latest intermediate model, for
off-policy algorithms its replay buffer, and a copy of the Monitor CSV). While training,
the step count goes to :class:`thesis_lib.foundation.progress.Progress` (the batch runner's progress
file). A run killed mid-way resumes from the latest part: the Monitor CSV is cut back to
the part's copy and appended to, the TensorBoard log carries on in the same folder; it
reaches the same step count, but not bit for bit the same model as an uninterrupted run
(the environment starts a new episode and the generators are reseeded from the seed and
the step). On-policy algorithms count whole rollouts, so PPO may pass the total a little.
"""

from __future__ import annotations

import copy
import inspect
import json
import re
import time
from collections.abc import Callable
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import pandas as pd
import stable_baselines3 as sb3
from stable_baselines3 import DDPG, DQN, PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from thesis_lib.agents.dueling_dqn import DuelingDoubleDQN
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

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"SAC": SAC, "PPO": PPO, "TD3": TD3,
                                              "DDPG": DDPG, "DQN": DQN,
                                              "DuelingDoubleDQN": DuelingDoubleDQN}
#: Keyword arguments that change where or how loudly a model trains, not what it learns.
_NOT_SETTINGS = ("device", "verbose", "tensorboard_log")
_PART = re.compile(r"part_(\d+)_steps\.zip$")


def algorithm(name: str) -> type[BaseAlgorithm]:
    """The SB3 class called ``name`` (``"SAC"``, ...); a clear error lists the valid ones."""
    if name not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}; valid: {', '.join(ALGORITHMS)}")
    return ALGORITHMS[name]


def describe_env(env: gym.Env) -> Any:
    cfg = getattr(env.unwrapped, "cfg", None)
    if is_dataclass(cfg):
        return asdict(cfg)
    if env.spec is not None:  # the id and its keyword arguments (continuous=True, ...)
        return {"id": env.spec.id, "kwargs": dict(env.spec.kwargs)}
    return type(env.unwrapped).__name__


class _LatestPart(BaseCallback):
    """Every ``every`` steps the model (and replay buffer) and a copy of the Monitor CSV,
    written at the end of a rollout so that the buffer holds every counted step; only the
    latest set is kept."""

    def __init__(self, every: int, run: CachedRun):
        super().__init__()
        self.every, self.run, self.folder, self.last = every, run, run.parts, 0

    def _on_training_start(self) -> None:
        self.last = self.model.num_timesteps

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        steps = self.model.num_timesteps
        if steps - self.last < self.every:
            return
        self.last, tag = steps, f"{steps}_steps"
        keep = (f"part_{tag}.zip", f"part_replay_buffer_{tag}.pkl",
                monitor_part(self.folder, steps).name)
        self.folder.mkdir(parents=True, exist_ok=True)
        keep_monitor(self.run, self.folder / keep[2])
        atomic_write(self.folder / keep[0], self.model.save)
        if isinstance(self.model, OffPolicyAlgorithm):
            atomic_write(self.folder / keep[1], self.model.save_replay_buffer)
        for old in self.folder.iterdir():
            if old.name not in keep:
                old.unlink()


def _buffer(parts: Path, steps: int | str) -> Path:
    return parts / f"part_replay_buffer_{steps}_steps.pkl"


def training_curve(checkpoint: Path) -> pd.DataFrame:
    """The training episodes of ``checkpoint``'s run: step (the cumulative episode length),
    return, length, outcome, read from its Monitor CSV ``<stem>.monitor.csv`` (see
    :func:`thesis_lib.agents.training_logs.read_monitor`)."""
    return read_monitor(Path(checkpoint).with_name(Path(checkpoint).stem + MONITOR))


def training_seconds(checkpoint: Path) -> float:
    """Wall-clock seconds of the training that produced ``checkpoint`` (since the resume
    point, for a resumed run: ``resumed_at`` in its JSON says from which step)."""
    meta = json.loads(Path(checkpoint).with_suffix(".json").read_text())
    return float(meta["train_seconds"])


def train(algo: str, make_env: Callable[[], gym.Env], total_timesteps: int, seed: int,
          checkpoint: Path, progress: bool = False, save_every: int | None = None,
          depends_on: Any = None, **algo_kwargs: Any) -> BaseAlgorithm:
    """Train ``algo`` for ``total_timesteps`` env steps on ``make_env()``, or load it.

    A finished ``checkpoint`` trained with the same settings (algorithm, policy, steps,
    seed, hyper-parameters, environment configuration) is loaded instead of retrained;
    other settings retrain. Otherwise training resumes from the latest part saved every
    ``save_every`` steps (default: a tenth of the run). ``algo_kwargs`` go to the SB3
    constructor (``policy`` defaults to ``"MlpPolicy"``). An off-policy replay buffer
    defaults to SB3's size capped at ``total_timesteps``: the same learning (no transition
    is dropped either way), smaller checkpoints. ``depends_on`` is anything else the model
    depends on that neither the settings nor the env's configuration show (e.g. the key of
    the world model its observations come through): it joins the run's key."""
    cls, checkpoint = algorithm(algo), Path(checkpoint)
    env = make_env()
    kwargs = {"policy": "MlpPolicy", **algo_kwargs}
    off_policy = issubclass(cls, OffPolicyAlgorithm)
    if off_policy and "buffer_size" not in kwargs:  # a shorter run never fills SB3's default
        default = inspect.signature(cls).parameters["buffer_size"].default
        kwargs["buffer_size"] = min(default, total_timesteps)
    settings = json.loads(json.dumps(
        {"algo": algo, "total_timesteps": total_timesteps, "seed": seed, "env": describe_env(env),
         "algo_kwargs": {k: v for k, v in kwargs.items() if k not in _NOT_SETTINGS},
         **({"depends_on": depends_on} if depends_on is not None else {})},
        default=str))
    run = CachedRun(checkpoint.with_suffix(""), settings, [__name__, *class_modules(env)])
    device = kwargs.pop("device", "auto")
    kwargs.pop("tensorboard_log", None)  # always <stem>_tb
    with run.locked():
        if run.finished(".zip", MONITOR):
            return cls.load(checkpoint, env=env, device=device)
        run.begin(outputs=(".zip", MONITOR))
        parts = run.parts
        done = sorted(int(m[1]) for p in parts.glob("part_*_steps.zip")
                      if (m := _PART.search(p.name)) and monitor_part(parts, m[1]).exists()
                      and (not off_policy or _buffer(parts, m[1]).exists()))
        resumed_at = done[-1] if done else None
        tensorboard = str(run.path(TENSORBOARD) if done else fresh_tensorboard(run))
        env = monitored(env, run, monitor_part(parts, resumed_at) if done else None)
        if done:  # resume from the latest complete part (model and, off-policy, its buffer)
            model = cls.load(parts / f"part_{resumed_at}_steps.zip", env=env, device=device,
                             tensorboard_log=tensorboard)
            model.set_random_seed(seed + resumed_at)  # reproducible, not identical
            if off_policy:
                model.load_replay_buffer(_buffer(parts, resumed_at))
        else:
            policy = kwargs.pop("policy")
            model = cls(policy, env, seed=seed, device=device, tensorboard_log=tensorboard,
                        **copy.deepcopy(kwargs))
        every = save_every or max(total_timesteps // 10, 1)
        callbacks = [_LatestPart(every, run), ProgressCallback(total_timesteps)]
        t0 = time.perf_counter()
        try:  # a resumed run continues the same TensorBoard log (<algo>_1)
            model.learn(total_timesteps - model.num_timesteps, callback=callbacks,
                        reset_num_timesteps=not done, tb_log_name=algo, progress_bar=progress)
        finally:
            stop_monitor(env)
            close_logger(model)
        seconds = time.perf_counter() - t0
        atomic_write(checkpoint, lambda p: model.save(p))
        run.finish(sb3=sb3.__version__, device=str(model.device), train_seconds=seconds,
                   resumed_at=resumed_at)
    return model
