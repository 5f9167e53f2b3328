"""The §2.6 experiment: how the sampling timestep and the window size change how well the
LSTM world model predicts the next observation of SocNavGym-v1.

For every timestep ``dt`` the same number of random-policy episodes is simulated; the
robot's and the humans' speeds are per second, and an episode lasts 201 s at every
``dt`` (``max_steps = 201 / dt``, rounded), so only the sampling changes. For a fair comparison
across window sizes, every model is trained and tested on the *same* targets: windows of
the largest size, of which a model with window ``w`` reads the last ``w`` steps.

Errors are in observation units (the models work on the observation, not on a VAE
latent, whose scale would differ between timesteps). Beside each model's error is the
error of the *persistence* guess (next = current), because a smaller timestep makes
consecutive observations closer and the task easier by itself.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from thesis_lib.data.socnav_rollouts import Rollouts, RolloutSpec, load
from thesis_lib.envs.socnav import SOCNAV_V1, SocNavConfig
from thesis_lib.foundation.settings import ExperimentSettings, per_budget
from thesis_lib.world_models.train import LSTMSettings, Trained, VAESettings, train_world_model

TIMESTEPS = (0.25, 0.5, 1.0, 2.0)
WINDOWS = (1, 4, 8, 16)
EPISODE_SECONDS = SOCNAV_V1.max_steps * SOCNAV_V1.dt  # SocNavGym-v1: 201 steps of 1 s


@dataclass(frozen=True, kw_only=True)
class GridTraining(LSTMSettings):
    """The LSTM world model's training in one cell of the grid."""

    max_windows: int | None = None
    """training windows per model, drawn at random (None: all of them)"""


@dataclass(frozen=True, kw_only=True)
class TimestepWindowSettings(ExperimentSettings):
    """The §2.6 grid (and the VAE of Fig 2.4)."""

    episodes: int
    """random-policy episodes simulated per timestep (§2.6: 1,000)"""
    train: GridTraining
    """the LSTM world model of every (timestep, window) cell"""
    vae: VAESettings
    """the VAE of Fig 2.4"""


SETTINGS = per_budget(
    smoke=TimestepWindowSettings(seeds=1, episodes=8,
                                 train=GridTraining(epochs=1, max_windows=256),
                                 vae=VAESettings(epochs=1)),
    small=TimestepWindowSettings(seeds=2, episodes=150,
                                 train=GridTraining(epochs=25, patience=4, max_windows=6_000),
                                 vae=VAESettings(epochs=20, patience=4)),
    full=TimestepWindowSettings(seeds=3, episodes=1_000,
                                train=GridTraining(epochs=100, patience=10),
                                vae=VAESettings(epochs=100, patience=10)),
)


def config(dt: float, base: SocNavConfig = SOCNAV_V1) -> SocNavConfig:
    """SocNavGym-v1 sampled every ``dt`` seconds, episodes of the same duration."""
    return replace(base, dt=dt, max_steps=int(round(EPISODE_SECONDS / dt)))


def rollouts(dt: float, episodes: int, seed: int = 0) -> Rollouts:
    return load(RolloutSpec(config=config(dt).as_dict(), episodes=episodes, seed=seed))


def _subsample(n: int, cap: int | None, seed: int) -> np.ndarray:
    idx = np.arange(n)
    if cap is not None and n > cap:
        idx = np.sort(np.random.default_rng(seed).choice(n, cap, replace=False))
    return idx


def run_cell(data: Rollouts, window: int, seed: int, settings: Mapping[str, Any], *,
             checkpoint_dir: Path | None = None, progress=None
             ) -> tuple[Trained, dict[str, float]]:
    """Train the window-``window`` model on ``data`` and score it on the test episodes."""
    longest = max(WINDOWS)
    train_eps, test_eps = data.split(min_length=longest)
    x, y = data.windows(longest, train_eps)
    keep = _subsample(len(x), settings.get("max_windows"), seed)
    x, y = x[keep, -window:], y[keep, -window:]
    train = {k: v for k, v in settings.items() if k != "max_windows"}
    trained = train_world_model(x, y, seed=seed, settings=train,
                                checkpoint_dir=checkpoint_dir, progress=progress)
    xt, yt = data.windows(longest, test_eps)
    with torch.no_grad():
        trained.model.eval()
        pred = trained.model(torch.from_numpy(xt[:, -window:]))[:, -1].numpy()
    target, current = yt[:, -1], xt[:, -1, :yt.shape[-1]]
    hist = trained.history
    tail = hist.train_loss[-3:]
    return trained, {
        "test_mse": float(((pred - target) ** 2).mean()),
        "test_mae": float(np.abs(pred - target).mean()),
        "persistence_mse": float(((current - target) ** 2).mean()),
        "final_train_l1": float(np.mean(tail)),
        "epochs_run": len(hist.train_loss), "train_seconds": hist.train_seconds,
        "train_windows": len(x), "test_windows": len(xt),
    }


def grid(settings: Mapping[str, Any], seeds: Sequence[int], episodes: int,
         timesteps: Sequence[float] = TIMESTEPS, windows: Sequence[int] = WINDOWS,
         checkpoint_dir: Path | None = None, progress=None) -> pd.DataFrame:
    """One row per (timestep, window, seed)."""
    rows = []
    cells = [(dt, w, s) for dt in timesteps for w in windows for s in seeds]
    data = {}
    for dt, w, s in (progress(cells, desc="grid") if progress else cells):
        if dt not in data:
            data[dt] = rollouts(dt, episodes)
        _, scores = run_cell(data[dt], w, s, settings, checkpoint_dir=checkpoint_dir)
        rows.append({"timestep": dt, "window": w, "seed": s, **scores})
    return pd.DataFrame(rows)
