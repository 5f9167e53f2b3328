"""The chapter-5 world model: the VAE's latent ``z`` and the LSTM that predicts the next
``z`` from ``(z, action)``, trained on random-policy episodes (thesis §5.2).

The VAE is trained first on observations. The LSTM is then trained teacher-forced on
windows of 16 latent steps, where every step's target is the next latent. Latents are
the VAE's means ``μ`` (the author's code sampled ``z``; the mean is the noise-free
reading of the same encoder, so the agents' inputs do not jitter).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor

from thesis_lib.data.socnav_rollouts import Rollouts
from thesis_lib.world_models.rnn import LSTMWorldModel, State
from thesis_lib.world_models.train import LSTMSettings, Trained, train_vae, train_world_model
from thesis_lib.world_models.vae import VAE

WINDOW = 16


@dataclass
class WorldModel:
    vae: VAE
    lstm: LSTMWorldModel
    vae_run: Trained | None = None
    lstm_run: Trained | None = None

    @property
    def latent(self) -> int:
        return self.vae.latent

    @property
    def hidden(self) -> int:
        return self.lstm.hidden

    @torch.no_grad()
    def encode(self, obs: np.ndarray | Tensor) -> Tensor:
        """``μ`` of the VAE for observations ``[..., obs_size]``."""
        x = torch.as_tensor(np.asarray(obs, np.float32))
        return self.vae.encode(x)[0]  # deterministic: no sampling, no dropout

    @torch.no_grad()
    def step(self, z: Tensor, action: Tensor, state: State | None = None
             ) -> tuple[Tensor, State]:
        """Next latent and LSTM state for latents ``[B, latent]`` and one-hot actions."""
        return self.lstm.step(z, action, state)


def fit(data: Rollouts, *, seed: int = 0, vae_settings: Mapping[str, Any] | None = None,
        lstm_settings: Mapping[str, Any] | None = None, window: int = WINDOW,
        checkpoint_dir: Path | None = None, progress=None) -> WorldModel:
    """Train (or load from ``checkpoint_dir``) the VAE, then the LSTM on the training
    episodes of ``data``."""
    train_eps, _ = data.split()
    in_train = np.isin(data.episode, train_eps)
    vae_run = train_vae(data.obs[in_train], seed=seed, settings=vae_settings,
                        checkpoint_dir=checkpoint_dir, progress=progress)
    wm = WorldModel(vae_run.model.eval(), LSTMWorldModel(vae_run.model.latent))
    x, y = data.windows(window, train_eps)
    obs_size = data.obs.shape[1]
    zx = wm.encode(x[..., :obs_size]).numpy()
    zy = wm.encode(y).numpy()
    lstm_run = train_world_model(np.concatenate([zx, x[..., obs_size:]], -1), zy, seed=seed,
                                 settings=LSTMSettings.of(dict(lstm_settings or {}),
                                                          targets="all"),
                                 checkpoint_dir=checkpoint_dir, progress=progress)
    return WorldModel(wm.vae, lstm_run.model.eval(), vae_run, lstm_run)
