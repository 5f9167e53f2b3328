"""Training the world models on random-policy episodes, with a shared on-disk cache.

Both trainers use the chapter-6 loop (:func:`thesis_lib.training.fit`: Adam, the best
validation epoch kept, a checkpoint every epoch so a killed run resumes). A trained model
is stored under ``checkpoint_dir`` by a key that hashes its training data, its settings
and the library modules it depends on, behind a file lock, so notebooks that need the
same model (the §2.6 grid, Fig 2.5, chapter 5's agents) train it once.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from thesis_lib.foundation.cache import CachedRun
from thesis_lib.training import FitSettings, History, batches, fit, seeded_batches, train_once
from thesis_lib.world_models.rnn import LSTMWorldModel
from thesis_lib.world_models.vae import VAE, vae_loss


@dataclass(frozen=True, kw_only=True)
class VAESettings(FitSettings):
    """The VAE's size and training (thesis §2.6, §5.2)."""

    latent: int = 16
    """size of the latent code z"""
    beta: float = 1.0
    """weight of the KL term against the reconstruction term"""


TARGETS = ("last", "all")


@dataclass(frozen=True, kw_only=True)
class LSTMSettings(FitSettings):
    """The LSTM world model's size and training (thesis §2.6: L1 loss, Adam 6e-4)."""

    hidden: int = 256
    """hidden units of the LSTM"""
    lr: float = 6e-4
    """Adam's learning rate (§2.6)"""
    targets: str = "last"
    """'last': predict the state after the window from the whole window (§2.6); 'all':
    teacher-forced at every step (chapter 5's world model)"""

    def __post_init__(self) -> None:
        if self.targets not in TARGETS:
            raise ValueError(f"targets must be one of {TARGETS}, got {self.targets!r}")


@dataclass
class Trained:
    model: nn.Module
    history: History
    key: str


def _digest(arrays: tuple[np.ndarray, ...]) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
        h.update(str(a.shape).encode())
    return h.hexdigest()


def _cached(kind: str, model: nn.Module, arrays: tuple[np.ndarray, ...], s: dict, seed: int,
            checkpoint_dir: Path | None, train: Callable[[Path | None], History]) -> Trained:
    """``train`` once per key: the training data's bytes, the settings, the seed and the
    sources this module imports (the data's bytes cover the env that made them)."""
    run = CachedRun.keyed(checkpoint_dir or Path("."), f"{kind}-s{seed}",
                          {"kind": kind, "data": _digest(arrays), "settings": s, "seed": seed},
                          [__name__])
    hist = train_once(run if checkpoint_dir is not None else None, model, train)
    return Trained(model, hist, run.key)


def _split(n: int, val_fraction: float, seed: int) -> tuple[Tensor, Tensor]:
    order = torch.randperm(n, generator=torch.Generator().manual_seed(seed))
    n_val = max(1, int(round(val_fraction * n)))
    return order[n_val:], order[:n_val]


def train_vae(obs: np.ndarray, *, seed: int = 0,
              settings: VAESettings | Mapping[str, Any] | None = None,
              checkpoint_dir: Path | None = None, progress=None, device: str = "cpu"
              ) -> Trained:
    """A :class:`VAE` on observations ``[n, obs_size]``; the validation metric is the
    reconstruction MSE per component (from ``μ``)."""
    s = VAESettings.of(settings)
    torch.manual_seed(seed)
    model = VAE(obs.shape[1], s["latent"])
    x = torch.from_numpy(np.asarray(obs, np.float32))
    tr, va = _split(len(x), s["val_fraction"], seed)

    def loss(out, target):
        return vae_loss(out, target, s["beta"])

    def mse(out, target):
        return ((out[0] - target) ** 2).mean()

    def train(ckpt: Path | None) -> History:
        return fit(model, seeded_batches(x[tr], x[tr], s["batch_size"], seed),
                   lambda: batches(x[va], x[va], 1024), loss, mse, epochs=s["epochs"],
                   lr=s["lr"], higher_is_better=False, patience=s["patience"],
                   device=device, checkpoint=ckpt, progress=progress)

    return _cached("vae", model, (obs,), s, seed, checkpoint_dir, train)


class _LastStep(nn.Module):
    """Reads a world model at the last step of its window: the next-state prediction."""

    def __init__(self, wm: LSTMWorldModel):
        super().__init__()
        self.wm = wm

    def forward(self, x: Tensor) -> Tensor:
        return self.wm(x)[:, -1]


def train_world_model(x: np.ndarray, y: np.ndarray, *, seed: int = 0,
                      settings: LSTMSettings | Mapping[str, Any] | None = None,
                      checkpoint_dir: Path | None = None, progress=None, device: str = "cpu"
                      ) -> Trained:
    """An :class:`LSTMWorldModel` on windows ``x`` ``[m, w, state + action]`` with targets
    ``y`` ``[m, w, state]`` (the state after each step). With ``targets="last"`` it
    learns the state after the window's last step from the whole window (so ``w`` is the
    context, as in §2.6); with ``"all"`` it is teacher-forced at every step (chapter 5's
    world model, stepped through whole episodes). The loss is L1 (the author's), the
    validation metric MSE."""
    s = LSTMSettings.of(settings)
    torch.manual_seed(seed)
    state_size = y.shape[-1]
    model = LSTMWorldModel(state_size, x.shape[-1] - state_size, s["hidden"])
    xt = torch.from_numpy(np.asarray(x, np.float32))
    last = s["targets"] == "last"
    yt = torch.from_numpy(np.asarray(y[:, -1] if last else y, np.float32))
    tr, va = _split(len(xt), s["val_fraction"], seed)
    net = _LastStep(model) if last else model

    def mse(out, target):
        return ((out - target) ** 2).mean()

    def train(ckpt: Path | None) -> History:
        return fit(net, seeded_batches(xt[tr], yt[tr], s["batch_size"], seed),
                   lambda: batches(xt[va], yt[va], 1024), nn.functional.l1_loss, mse,
                   epochs=s["epochs"], lr=s["lr"], higher_is_better=False,
                   patience=s["patience"], device=device, checkpoint=ckpt, progress=progress)

    return _cached("lstm_wm", model, (x, y), s, seed, checkpoint_dir, train)
