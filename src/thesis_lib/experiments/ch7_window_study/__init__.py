"""The window-slide study of thesis §7.4.1 (Figs 7.5 / 7.6): one predictor per window.

    data = collect(lambda: gym.make("LunarLander-v3", continuous=True), None,
                   train_episodes=40, val_episodes=10, seed=0, context=64)
    hist = train_window(data, 16, updates=500, seed=0)   # one row per update

Decisions, each a named argument:

- **Fixed data.** The thesis trained its predictor online beside SAC. Here the transitions
  are collected once, by a behaviour policy (``policy``: a callable ``obs → action``, or
  ``None`` for uniform random actions), and every window trains on the same transitions:
  the only thing that differs between windows is how much past the predictor reads.
- **Held-out episodes.** Training and validation entries come from different episodes
  (different reset seeds), each stored in its own :class:`SequenceBuffer`.
- **Same targets for every window.** Both buffers are built with ``context`` = the largest
  window studied, so a sampled window of ``context + 1`` entries has at least ``W`` entries
  of past for any ``W ≤ context``; a predictor with window ``W`` reads the last ``W`` of
  them. With the same seed, every window sees the same training batches (the same target
  transitions, in the same order) and is validated on the same windows.
- Episode ends are stored as :class:`~thesis_lib.agents.predictor.PredictorTrainer` stores
  them with ``store_terminal=True``: the final observation as an entry of its own (zero
  action, done = 1), so the last transition of an episode is a training target too.
- Normalisation statistics come from the training buffer only.
- Early stopping (``patience``, in validation rounds) is optional; when it stops a run the
  history simply ends there.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd
import torch

from thesis_lib.agents.predictor import SequenceBuffer, SequencePredictor
from thesis_lib.agents.sb3_runs import train as sb3_train
from thesis_lib.experiments.ch7_adaptive_horizon import SAC_ZOO, SACParams
from thesis_lib.foundation.settings import ExperimentSettings, Settings, per_budget
from thesis_lib.foundation.training_runs import TrainingRun, checkpoint_in

Policy = Callable[[np.ndarray], np.ndarray]
HISTORY_COLUMNS = ("window", "update", "train_loss", "val_loss", "seconds")
BEHAVIOURS = ("random", "sac")


def behaviour_policy(name: str, make_env: Callable[[], gym.Env], *, steps: int = 0,
                     seed: int = 0, checkpoint: Path | None = None, **sac_kwargs
                     ) -> Policy | None:
    """The policy that collects the transitions: ``"random"`` (``None``: uniform actions)
    or ``"sac"``, SB3 SAC trained for ``steps`` (cached at ``checkpoint``) and then acting
    stochastically, so that its episodes are not all alike."""
    if name not in BEHAVIOURS:
        raise ValueError(f"unknown behaviour policy {name!r}; valid: {', '.join(BEHAVIOURS)}")
    if name == "random":
        return None
    if checkpoint is None or steps < 1:
        raise ValueError("the 'sac' behaviour needs steps >= 1 and a checkpoint path")
    model = sb3_train("SAC", make_env, steps, seed, checkpoint=checkpoint, **sac_kwargs)
    return lambda obs: model.predict(obs, deterministic=False)[0]


@dataclass
class WindowData:
    """Training and validation entries of held-out episodes, and which episodes they are."""

    train: SequenceBuffer
    val: SequenceBuffer
    train_seeds: list[int] = field(default_factory=list)
    val_seeds: list[int] = field(default_factory=list)
    train_lengths: list[int] = field(default_factory=list)
    val_lengths: list[int] = field(default_factory=list)

    @property
    def context(self) -> int:
        return self.train.window


def _episode(env: gym.Env, policy: Policy | None, seed: int
             ) -> tuple[list[np.ndarray], list[np.ndarray], list[bool]]:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    states, actions, dones, done = [], [], [], False
    while not done:
        a = env.action_space.sample() if policy is None else policy(obs)
        a = np.asarray(a, dtype=np.float32).reshape(env.action_space.shape)
        states.append(np.asarray(obs, dtype=np.float32))
        actions.append(a)
        dones.append(False)
        obs, _, terminated, truncated, _ = env.step(a)
        done = bool(terminated or truncated)
    states.append(np.asarray(obs, dtype=np.float32))  # the final observation, done = 1
    actions.append(np.zeros(env.action_space.shape, dtype=np.float32))
    dones.append(True)
    return states, actions, dones


def _buffer(episodes: list, context: int) -> SequenceBuffer:
    n = sum(len(s) for s, _, _ in episodes)
    state_dim, action_dim = episodes[0][0][0].size, episodes[0][1][0].size
    buf = SequenceBuffer(state_dim, action_dim, capacity=max(n, context + 1), window=context)
    for states, actions, dones in episodes:
        for s, a, d in zip(states, actions, dones, strict=True):
            buf.add(s, a, d)
    if len(buf.valid_starts()) == 0:
        raise ValueError(f"no episode is long enough for a window of {context + 1} entries")
    return buf


def collect(make_env: Callable[[], gym.Env], policy: Policy | None, train_episodes: int,
            val_episodes: int, seed: int, context: int = 64) -> WindowData:
    """Run ``train_episodes + val_episodes`` episodes of ``policy`` (``None``: random
    actions); episode ``i`` is reset with seed ``1000 * seed + i``. The first
    ``train_episodes`` fill the training buffer, the others the validation buffer."""
    if train_episodes < 1 or val_episodes < 1:
        raise ValueError("need at least one training and one validation episode")
    env = make_env()
    seeds = [1000 * seed + i for i in range(train_episodes + val_episodes)]
    episodes = [_episode(env, policy, s) for s in seeds]
    env.close()
    tr, va = episodes[:train_episodes], episodes[train_episodes:]
    return WindowData(_buffer(tr, context), _buffer(va, context),
                      train_seeds=seeds[:train_episodes], val_seeds=seeds[train_episodes:],
                      train_lengths=[len(e[0]) - 1 for e in tr],
                      val_lengths=[len(e[0]) - 1 for e in va])


@torch.no_grad()
def _val_loss(predictor: SequencePredictor, windows: torch.Tensor) -> float:
    predictor.eval()
    return float(predictor.loss(windows).item())


@dataclass(frozen=True, kw_only=True)
class WindowTraining(Settings):
    """How each window's predictor trains: the same updates and batches for every window."""

    updates: int
    """Adam steps (at most, with ``patience``)"""
    batch_size: int = 64
    """windows sampled per step"""
    learning_rate: float = 1e-3
    """Adam's learning rate"""
    hidden: int = 64
    """hidden units of the CGLSTM predictor"""
    cell: str = "cglstm"
    """the predictor's recurrent cell"""
    eval_every: int = 50
    """steps between validation rounds"""
    val_windows: int = 512
    """fixed validation windows, from held-out episodes"""
    patience: int | None = None
    """validation rounds without a new best before stopping (None: never stop early)"""


@dataclass(frozen=True, kw_only=True)
class WindowStudySettings(ExperimentSettings, WindowTraining):
    """Figs 7.5 / 7.6: LunarLander-v3 (continuous) transitions from a behaviour policy,
    split by episode, then one causal-CGLSTM predictor per window slide."""

    windows: tuple[int, ...] = (16, 32, 64)
    """the window slides compared (§7.4.1)"""
    behaviour: str
    """the policy that collects the transitions: 'random' or 'sac' (SB3 SAC trained first)"""
    sac_steps: int
    """env steps of the behaviour SAC's training (0 with the random policy)"""
    sac: SACParams = SACParams()
    """SB3 SAC's hyper-parameters of the behaviour SAC (its ``sb3_kwargs()``)"""
    train_episodes: int
    """episodes whose transitions train the predictors"""
    val_episodes: int
    """held-out episodes for validation"""


SETTINGS = per_budget(
    smoke=WindowStudySettings(seeds=1, behaviour="random", sac_steps=0,
                              train_episodes=20, val_episodes=5, updates=150, batch_size=32,
                              eval_every=25, val_windows=256),
    small=WindowStudySettings(seeds=2, behaviour="sac", sac_steps=5_000, sac=SAC_ZOO,
                              train_episodes=40, val_episodes=10, updates=1_500, patience=10),
    full=WindowStudySettings(seeds=3, behaviour="sac", sac_steps=200_000,
                             sac=SAC_ZOO.replace(learning_starts=10_000), train_episodes=400,
                             val_episodes=100, updates=20_000, eval_every=100,
                             val_windows=2_048, patience=20),
)


def lunarlander() -> gym.Env:
    """LunarLander-v3, continuous: the environment of Figs 7.5/7.6."""
    return gym.make("LunarLander-v3", continuous=True)


def train_behaviour(steps: int, seed: int, checkpoint: Path, sac: Mapping[str, Any],
                    device: str = "cpu"):
    """Train (or load) the behaviour SAC on LunarLander (what ``behaviour_policy("sac")``
    acts with)."""
    return sb3_train("SAC", lunarlander, steps, seed, checkpoint=checkpoint, device=device,
                     **sac)


def declare_behaviour(preset: WindowStudySettings, store: str | Path) -> TrainingRun | None:
    """The behaviour SAC's training run (None for the random behaviour)."""
    if preset.behaviour != "sac":
        return None
    name = "lunarlander-sac_behaviour-s0"
    sac = preset.sac.sb3_kwargs()
    ckpt = checkpoint_in(store, name, {"steps": preset.sac_steps, "seed": 0, "sac": sac}, ".zip")
    return TrainingRun(name, ckpt, train_behaviour,
                       kwargs={"steps": preset.sac_steps, "seed": 0, "checkpoint": ckpt,
                               "sac": sac},
                       steps=preset.sac_steps, family="sac@LunarLander-v3:[256, 256]")


def training_runs(params: Mapping[str, Any], preset: WindowStudySettings,
                  seeds: Sequence[int], store: Path) -> list[TrainingRun]:
    """Figs 7.5/7.6: the behaviour SAC, when the preset collects with one."""
    run = declare_behaviour(preset, store)
    return [run] if run is not None else []


def train_window(data: WindowData, window: int,
                 training: WindowTraining | Mapping[str, Any] | None = None, *, seed: int = 0,
                 **changes: Any) -> pd.DataFrame:
    """Train one :class:`SequencePredictor` with ``window`` for up to ``updates`` Adam steps
    (``training``, or its fields as keyword arguments: ``updates=200, hidden=16``).

    One row per update: ``window, update, train_loss, val_loss, seconds``. ``val_loss`` is
    the loss on ``val_windows`` fixed validation windows, every ``eval_every`` updates and
    after the last one (NaN elsewhere); ``seconds`` is the cumulative training wall-clock,
    validation excluded. With ``patience``, training stops after that many validation rounds
    without a new best."""
    t = WindowTraining.of(training, **changes)
    if not 1 <= window <= data.context:
        raise ValueError(f"window {window} must be in [1, {data.context}] (the data's context)")
    torch.manual_seed(seed)
    predictor = SequencePredictor(data.train.state_dim, data.train.action_dim, window=window,
                                  hidden=t.hidden, cell=t.cell)
    predictor.set_normalisation(*data.train.transitions())
    optimizer = torch.optim.Adam(predictor.parameters(), lr=t.learning_rate)
    rng = np.random.default_rng(seed)
    val = torch.as_tensor(data.val.sample(t.val_windows, np.random.default_rng(seed + 1)))
    val = val[:, -(window + 1):]
    rows, seconds, best, stale = [], 0.0, np.inf, 0
    for u in range(1, t.updates + 1):
        batch = data.train.sample(t.batch_size, rng)[:, -(window + 1):]
        t0 = time.perf_counter()
        loss = _train_step(predictor, optimizer, batch)
        seconds += time.perf_counter() - t0
        v = _val_loss(predictor, val) if u % t.eval_every == 0 or u == t.updates else np.nan
        rows.append((window, u, loss, v, seconds))
        if t.patience is not None and not np.isnan(v):
            best, stale = (v, 0) if v < best else (best, stale + 1)
            if stale >= t.patience:
                break
    return pd.DataFrame(rows, columns=list(HISTORY_COLUMNS))


def _train_step(predictor: SequencePredictor, optimizer: torch.optim.Optimizer,
                batch: np.ndarray) -> float:
    predictor.train()
    loss = predictor.loss(torch.as_tensor(batch))
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    optimizer.step()
    predictor.n_updates += 1
    return float(loss.item())


def summary(history: pd.DataFrame, tail: float = 0.1) -> pd.DataFrame:
    """Per window: updates run, final train loss (mean over the last ``tail`` of the
    updates), last and best validation loss, training seconds and ms per update."""
    rows = []
    for w, g in history.groupby("window"):
        n = len(g)
        v = g["val_loss"].dropna()
        rows.append({"window": int(w), "updates": n,
                     "final_train_loss": g["train_loss"].tail(max(1, int(n * tail))).mean(),
                     "final_val_loss": v.iloc[-1], "best_val_loss": v.min(),
                     "seconds": g["seconds"].iloc[-1],
                     "ms_per_update": 1e3 * g["seconds"].iloc[-1] / n})
    return pd.DataFrame(rows)
