"""Train, checkpoint, resume and evaluate Stable-Baselines3 agents (§2.5.1, chapter 7).

    model = train("SAC", lambda: SocNavEnv(cfg), 20_000, seed=0,
                  checkpoint=run.checkpoints / "sac_seed0.zip", learning_starts=100)
    table = evaluate(model, SocNavEnv(cfg), episodes=50, seed=10_000, frame="robot")

A run is a :class:`~thesis_lib.cache.CachedRun` at the checkpoint's stem: beside
``<name>.zip`` live ``<name>.json`` (its key: the settings the model was trained with and
the sources of this module and of the env's classes; any difference retrains from
scratch), ``<name>_curve.csv`` (one row per training episode) and, while training,
``<name>_parts/`` (the latest intermediate model and, for off-policy algorithms, its
replay buffer). A run killed mid-way resumes from the latest part; it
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
from thesis_lib.cache import CachedRun, class_modules
from thesis_lib.envs.socnav.recorder import EpisodeRecorder
from thesis_lib.outputs import atomic_write, write_text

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
    """Every ``every`` steps the model (and replay buffer), written at the end of a rollout
    so that the buffer holds every counted step; only the latest pair is kept."""

    def __init__(self, every: int, folder: Path):
        super().__init__()
        self.every, self.folder, self.last = every, folder, 0

    def _on_training_start(self) -> None:
        self.last = self.model.num_timesteps

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        steps = self.model.num_timesteps
        if steps - self.last < self.every:
            return
        self.last, tag = steps, f"{steps}_steps"
        keep = (f"part_{tag}.zip", f"part_replay_buffer_{tag}.pkl")
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write(self.folder / keep[0], self.model.save)
        if isinstance(self.model, OffPolicyAlgorithm):
            atomic_write(self.folder / keep[1], self.model.save_replay_buffer)
        for old in self.folder.iterdir():
            if old.name not in keep:
                old.unlink()


class _Curve(BaseCallback):
    """Appends ``step,return,length,outcome`` to a CSV at every finished training episode."""

    def __init__(self, path: Path):
        super().__init__()
        self.path = path

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info:
                ep = info["episode"]
                with self.path.open("a") as f:
                    f.write(f"{self.num_timesteps},{ep['r']},{ep['l']},"
                            f"{info.get('outcome') or ''}\n")
        return True


def start_curve(run: CachedRun, resumed_at: int | None) -> None:
    """The training curve ``<stem>_curve.csv`` of a run that starts now: empty, or cut back
    to the part it resumes from (shared with :func:`thesis_lib.agents.dreamer.train_dreamer`)."""
    curve = run.path("_curve.csv")
    if resumed_at is None or not curve.exists():
        write_text(curve, "step,return,length,outcome\n")
        return
    rows = pd.read_csv(curve, keep_default_na=False)
    atomic_write(curve, lambda p: rows[rows["step"] <= resumed_at].to_csv(p, index=False))


def _buffer(parts: Path, steps: int | str) -> Path:
    return parts / f"part_replay_buffer_{steps}_steps.pkl"


def training_curve(checkpoint: Path) -> pd.DataFrame:
    """The training episodes of ``checkpoint``'s run: step, return, length, outcome."""
    path = Path(checkpoint).with_name(Path(checkpoint).stem + "_curve.csv")
    return pd.read_csv(path, keep_default_na=False)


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
    with run.locked():
        if run.finished(".zip"):
            return cls.load(checkpoint, env=env, device=device)
        run.begin(outputs=(".zip", "_curve.csv"))
        parts = run.parts
        done = sorted(int(m[1]) for p in parts.glob("part_*_steps.zip")
                      if (m := _PART.search(p.name))
                      and (not off_policy or _buffer(parts, m[1]).exists()))
        if done:  # resume from the latest complete part (model and, off-policy, its buffer)
            model = cls.load(parts / f"part_{done[-1]}_steps.zip", env=env, device=device)
            model.set_random_seed(seed + done[-1])  # a resumed run is reproducible, not identical
            if off_policy:
                model.load_replay_buffer(_buffer(parts, done[-1]))
        else:
            policy = kwargs.pop("policy")
            model = cls(policy, env, seed=seed, device=device, **copy.deepcopy(kwargs))
        start_curve(run, done[-1] if done else None)
        every = save_every or max(total_timesteps // 10, 1)
        callbacks = [_LatestPart(every, parts), _Curve(run.path("_curve.csv"))]
        t0 = time.perf_counter()
        model.learn(total_timesteps - model.num_timesteps, callback=callbacks,
                    reset_num_timesteps=not done, progress_bar=progress)
        seconds = time.perf_counter() - t0
        atomic_write(checkpoint, lambda p: model.save(p))
        run.finish(sb3=sb3.__version__, device=str(model.device), train_seconds=seconds,
                   resumed_at=done[-1] if done else None)
    return model


def evaluate(model: BaseAlgorithm, env: gym.Env, episodes: int, seed: int,
             deterministic: bool = True, **labels: Any) -> pd.DataFrame:
    """``episodes`` test episodes (episode ``i`` reset with seed ``seed + i``), one row
    each: ``labels``, episode, seed, the env's ``info["metrics"]`` when it reports them
    (SocNav envs), and always ``return`` and ``length``."""
    recorder, rows = EpisodeRecorder(env, **labels), []
    for i in range(episodes):
        obs, _ = recorder.reset(seed=seed + i)
        ret, length, done, info = 0.0, 0, False, {}
        while not done:
            action, _ = model.predict(obs, deterministic=deterministic)
            obs, r, terminated, truncated, info = recorder.step(action)
            ret, length, done = ret + float(r), length + 1, terminated or truncated
        row = dict(recorder.rows[-1]) if "metrics" in info else {**labels, "seed": seed + i}
        rows.append({**row, "episode": i, "return": ret, "length": length})
    return pd.DataFrame(rows)
