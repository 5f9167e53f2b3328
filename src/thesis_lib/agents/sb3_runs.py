"""Train, checkpoint, resume and evaluate Stable-Baselines3 agents (§2.5.1, chapter 7).

    model = train("SAC", lambda: SocNavEnv(cfg), 20_000, seed=0,
                  checkpoint=run.checkpoints / "sac_seed0.zip", learning_starts=100)
    table = evaluate(model, SocNavEnv(cfg), episodes=50, seed=10_000, frame="robot")

The plumbing is :func:`thesis_lib.agents.resumable.train_resumable`'s; this module holds
the method. A run is a :class:`~thesis_lib.foundation.cache.CachedRun` at the checkpoint's
stem: beside ``<name>.zip`` live ``<name>.json`` (its key: the settings the model was trained with
and the sources of this module and of the env's classes; any difference retrains from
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
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, is_dataclass
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import pandas as pd
import stable_baselines3 as sb3
from stable_baselines3 import DDPG, DQN, PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from thesis_lib.agents.dueling_dqn import DuelingDoubleDQN
from thesis_lib.agents.resumable import Method, Session, Writer, train_resumable
from thesis_lib.agents.training_logs import MONITOR, read_monitor
from thesis_lib.foundation.cache import CachedRun, class_modules

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"SAC": SAC, "PPO": PPO, "TD3": TD3,
                                              "DDPG": DDPG, "DQN": DQN,
                                              "DuelingDoubleDQN": DuelingDoubleDQN}
#: Keyword arguments that change where or how loudly a model trains, not what it learns.
_NOT_SETTINGS = ("device", "verbose", "tensorboard_log")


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
    if issubclass(cls, OffPolicyAlgorithm) and "buffer_size" not in kwargs:
        default = inspect.signature(cls).parameters["buffer_size"].default
        kwargs["buffer_size"] = min(default, total_timesteps)  # a shorter run never fills it
    settings = json.loads(json.dumps(
        {"algo": algo, "total_timesteps": total_timesteps, "seed": seed, "env": describe_env(env),
         "algo_kwargs": {k: v for k, v in kwargs.items() if k not in _NOT_SETTINGS},
         **({"depends_on": depends_on} if depends_on is not None else {})},
        default=str))
    device = kwargs.pop("device", "auto")
    kwargs.pop("tensorboard_log", None)  # always <stem>_tb
    method = _SB3(cls=cls, env=env, seed=seed, device=device, kwargs=kwargs,
                  tb_log_name=algo, progress_bar=progress)
    return train_resumable(method, stem=checkpoint.with_suffix(""), settings=settings,
                           modules=[__name__, *class_modules(env)],
                           total_timesteps=total_timesteps, save_every=save_every)


@dataclass(kw_only=True)
class _SB3(Method[BaseAlgorithm, BaseAlgorithm]):
    """SB3's ``cls`` on ``env``, ``kwargs`` its constructor's (``policy`` included); a part
    is the model and, off-policy, its replay buffer."""

    cls: type[BaseAlgorithm]
    env: gym.Env
    seed: int
    device: str
    kwargs: dict[str, Any]
    tb_log_name: str
    progress_bar: bool
    outputs: ClassVar[tuple[str, ...]] = (".zip",)
    part: Mapping[str, str] = field(init=False)

    def __post_init__(self) -> None:
        self.off_policy = issubclass(self.cls, OffPolicyAlgorithm)
        self.part = {"model": "part_{steps}_steps.zip",
                     **({"buffer": "part_replay_buffer_{steps}_steps.pkl"}
                        if self.off_policy else {})}

    def load(self, run: CachedRun) -> BaseAlgorithm:
        return self.cls.load(run.path(".zip"), env=self.env, device=self.device)

    def build(self, session: Session) -> BaseAlgorithm:
        env, tensorboard = session.monitored(self.env), str(session.tensorboard)
        if session.part is None:
            kwargs = dict(self.kwargs)
            policy = kwargs.pop("policy")
            return self.cls(policy, env, seed=self.seed, device=self.device,
                            tensorboard_log=tensorboard, **copy.deepcopy(kwargs))
        model = self.cls.load(session.part["model"], env=env, device=self.device,
                              tensorboard_log=tensorboard)
        model.set_random_seed(self.seed + session.resumed_at)  # reproducible, not identical
        if self.off_policy:
            model.load_replay_buffer(session.part["buffer"])
        return model

    def learn(self, model: BaseAlgorithm, steps: int, session: Session) -> None:
        # a resumed run continues the same TensorBoard log (<algo>_1)
        model.learn(steps, callback=session.callback(),
                    reset_num_timesteps=session.resumed_at is None,
                    tb_log_name=self.tb_log_name, progress_bar=self.progress_bar)

    def save_part(self, model: BaseAlgorithm) -> dict[str, Writer]:
        return {"model": model.save, **({"buffer": model.save_replay_buffer}
                                        if self.off_policy else {})}

    def save(self, model: BaseAlgorithm) -> dict[str, Writer]:
        return {".zip": model.save}

    def meta(self, model: BaseAlgorithm, seconds: float) -> dict[str, Any]:
        return {"sb3": sb3.__version__, "device": str(model.device), "train_seconds": seconds}
