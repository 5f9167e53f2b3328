"""Supervised training for the chapter-6 benchmarks: one loop, read top to bottom.

:func:`fit` trains with Adam (optionally on a learning-rate schedule stepped after every
batch), evaluates on the validation set after every epoch, keeps the best weights (early
stopping with ``patience``, or none), saves a checkpoint after every epoch (the model, the
optimiser and the schedule) and resumes from it, so a killed long run loses at most one
epoch. :func:`evaluate`
returns the mean loss, the task metric and the wall time.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from torch import Tensor, nn
from torch.optim import Optimizer
from torch.optim.lr_scheduler import LRScheduler

from thesis_lib.foundation.cache import CachedRun
from thesis_lib.foundation.outputs import atomic_write
from thesis_lib.foundation.settings import Settings

LossFn = Callable[[Tensor, Tensor], Tensor]
Batches = Callable[[], Iterator[tuple[Tensor, Tensor]]]
#: Training batches for an epoch: shuffled from a seed derived from the epoch, so a resumed
#: run sees exactly the batches an uninterrupted one would.
EpochBatches = Callable[[int], Iterator[tuple[Tensor, Tensor]]]
#: A learning-rate schedule built on the run's optimiser (e.g. ``StepLR``), stepped after
#: every batch.
Schedule = Callable[[Optimizer], LRScheduler]


@dataclass(frozen=True, kw_only=True)
class AdamTraining(Settings):
    """Training by :func:`fit`: Adam, epochs, early stopping."""

    epochs: int
    """passes over the training data (at most, with ``patience``)"""
    batch_size: int = 128
    """examples per Adam step"""
    lr: float = 1e-3
    """Adam's learning rate"""
    patience: int | None = None
    """epochs without a better validation metric before stopping (None: never stop early)"""


@dataclass(frozen=True, kw_only=True)
class FitSettings(AdamTraining):
    """Training on one data set split for validation (the next-state predictors of
    :func:`fit_regression`; the world models extend it)."""

    val_fraction: float = 0.1
    """share of the training data held out for validation"""


@dataclass
class History:
    train_loss: list[float] = field(default_factory=list)
    val_loss: list[float] = field(default_factory=list)
    val_metric: list[float] = field(default_factory=list)
    best_epoch: int = -1
    train_seconds: float = 0.0
    stopped_early: bool = False
    lr: list[float] = field(default_factory=list)  # the learning rate after each epoch
    #: training seconds (validation excluded) up to the end of each epoch
    epoch_end_seconds: list[float] = field(default_factory=list)


def stopped_improving(history: History) -> bool:
    """Whether a run's validation loss had stopped improving by its end: early stopping
    ended it, or its best epoch came before the last one. The competence gate of claims
    that compare supervised models: a model still improving may yet change the ranking."""
    return history.stopped_early or 0 <= history.best_epoch < len(history.val_loss) - 1


def batches(x: Tensor, y: Tensor, batch_size: int, shuffle: bool = False,
            generator: torch.Generator | None = None) -> Iterator[tuple[Tensor, Tensor]]:
    """Mini-batches of ``(x, y)`` along the first axis."""
    n = x.shape[0]
    order = torch.randperm(n, generator=generator) if shuffle else torch.arange(n)
    for i in range(0, n, batch_size):
        idx = order[i:i + batch_size]
        yield x[idx], y[idx]


def seeded_batches(x: Tensor, y: Tensor, batch_size: int, seed: int) -> EpochBatches:
    """Training batches of ``(x, y)``, reshuffled every epoch from ``seed`` and the epoch
    number, so a resumed run sees the batches an uninterrupted one would."""
    def make(epoch: int) -> Iterator[tuple[Tensor, Tensor]]:
        g = torch.Generator().manual_seed(10_000 + 1_000 * seed + epoch)
        return batches(x, y, batch_size, shuffle=True, generator=g)
    return make


def keep_trained(run: CachedRun, model: nn.Module, history: History, **meta: Any) -> None:
    """Store a finished model as ``<stem>.pt`` (weights and history) and mark its
    :class:`~thesis_lib.foundation.cache.CachedRun` finished, with the training time, the epochs run
    and ``meta``; its resume checkpoint goes with its parts."""
    state = {"model": model.state_dict(), "history": history}
    atomic_write(run.path(".pt"), lambda p: torch.save(state, p))
    run.finish(train_seconds=history.train_seconds, epochs_run=len(history.train_loss), **meta)


def train_once(run: CachedRun | None, model: nn.Module,
               train: Callable[[Path | None], History]) -> History:
    """``train(checkpoint)`` once per key: without a ``run``, train now (no checkpoint);
    with one, under its lock, load the finished model into ``model``, or train it
    (resuming from ``<stem>_parts/fit.ckpt``) and keep it (:func:`keep_trained`)."""
    if run is None:
        return train(None)
    with run.locked():
        if not run.finished(".pt"):
            run.begin(outputs=(".pt",))
            run.parts.mkdir(parents=True, exist_ok=True)
            keep_trained(run, model, train(run.parts / "fit.ckpt"))
    saved = torch.load(run.path(".pt"), weights_only=False)
    model.load_state_dict(saved["model"])
    return saved["history"]


@torch.no_grad()
def evaluate(model: nn.Module, data: Batches, loss_fn: LossFn,
             metric: Callable[[Tensor, Tensor], Tensor], device: str = "cpu"
             ) -> tuple[float, float, float]:
    """Mean loss, mean metric (both weighted by batch size) and seconds taken."""
    model.eval()
    t0 = time.perf_counter()
    total_loss = total_metric = count = 0.0
    for xb, yb in data():
        xb, yb = xb.to(device), yb.to(device)
        out = model(xb)
        n = yb.shape[0]
        total_loss += float(loss_fn(out, yb)) * n
        total_metric += float(metric(out, yb)) * n
        count += n
    return total_loss / count, total_metric / count, time.perf_counter() - t0


def fit(model: nn.Module, train: EpochBatches, val: Batches, loss_fn: LossFn,
        metric: Callable[[Tensor, Tensor], Tensor], *, epochs: int, lr: float = 1e-3,
        higher_is_better: bool = True, patience: int | None = None, device: str = "cpu",
        checkpoint: Path | None = None, clip_grad: float | None = None,
        schedule: Schedule | None = None, progress: Callable | None = None) -> History:
    """Train ``model`` in place; leave it holding the weights of its best validation epoch.

    ``schedule`` builds a learning-rate scheduler on the optimiser; it is stepped after
    every batch, and its state is checkpointed and restored with the optimiser's."""
    model.to(device)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    sched = schedule(opt) if schedule is not None else None
    hist, start = History(), 0
    best_state, best = copy.deepcopy(model.state_dict()), None
    if checkpoint is not None and checkpoint.exists():
        ck = torch.load(checkpoint, weights_only=False)
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["opt"])
        if sched is not None:
            sched.load_state_dict(ck["schedule"])
        hist, best_state, best, start = ck["history"], ck["best_state"], ck["best"], ck["epoch"]
    epochs_iter = range(start, epochs)
    for epoch in progress(epochs_iter, desc="epochs") if progress else epochs_iter:
        model.train()
        t0 = time.perf_counter()
        total = n_seen = 0.0
        for xb, yb in train(epoch):
            xb, yb = xb.to(device), yb.to(device)
            opt.zero_grad(set_to_none=True)
            loss = loss_fn(model(xb), yb)
            if not torch.isfinite(loss):
                raise FloatingPointError(f"loss became {loss.item()} at epoch {epoch}; lower "
                                         "the learning rate or enable clip_grad")
            loss.backward()
            if clip_grad is not None:
                nn.utils.clip_grad_norm_(model.parameters(), clip_grad)
            opt.step()
            if sched is not None:
                sched.step()
            total += float(loss.detach()) * yb.shape[0]
            n_seen += yb.shape[0]
        hist.train_seconds += time.perf_counter() - t0
        hist.epoch_end_seconds.append(hist.train_seconds)
        hist.train_loss.append(total / n_seen)
        hist.lr.append(opt.param_groups[0]["lr"])
        vloss, vmetric, _ = evaluate(model, val, loss_fn, metric, device)
        hist.val_loss.append(vloss)
        hist.val_metric.append(vmetric)
        improved = best is None or (vmetric > best if higher_is_better else vmetric < best)
        if improved:
            best, hist.best_epoch = vmetric, epoch
            best_state = copy.deepcopy(model.state_dict())
        if checkpoint is not None:
            state = {"model": model.state_dict(), "opt": opt.state_dict(), "history": hist,
                     "best_state": best_state, "best": best, "epoch": epoch + 1,
                     "schedule": sched.state_dict() if sched is not None else None}
            atomic_write(checkpoint, lambda p, s=state: torch.save(s, p))
        if patience is not None and epoch - hist.best_epoch >= patience:
            hist.stopped_early = True
            break
    model.load_state_dict(best_state)
    return hist


def _mae(pred: Tensor, target: Tensor) -> Tensor:
    return (pred - target).abs().mean()


def fit_regression(model: nn.Module, xt: Tensor, yt: Tensor, xv: Tensor, yv: Tensor,
                   settings: Mapping[str, Any], seed: int, checkpoint: Path | None,
                   device: str = "cpu", progress: Callable | None = None) -> History:
    """The next-state predictors' training (FallingBall, Table 6.9): MSE loss, validation
    MAE (lower is better), seeded epoch shuffles, ``settings`` giving ``batch_size``,
    ``epochs``, ``lr`` and ``patience``; resumable from ``checkpoint``."""
    return fit(model, seeded_batches(xt, yt, settings["batch_size"], seed),
               lambda: batches(xv, yv, 1024), nn.functional.mse_loss, _mae,
               epochs=settings["epochs"], lr=settings["lr"], higher_is_better=False,
               patience=settings["patience"], device=device, checkpoint=checkpoint,
               progress=progress)
