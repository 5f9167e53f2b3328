"""Figures of the FallingBall study (thesis Fig 6.2–6.9), drawn with matplotlib."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import torch
from matplotlib.ticker import MaxNLocator
from torch import nn

from thesis_lib.experiments.ch6_falling_ball import rollout
from thesis_lib.training import History

CURRENT, TRUE_FUTURE, PREDICTED, WRONG = "#f2c300", "#87ceeb", "#1f4e9c", "#d62728"


def trajectories(ax: plt.Axes, obs: np.ndarray, title: str) -> None:
    """``y`` (solid) and ``vy`` (dashed) of each episode or window in ``obs`` ``[n, T, 3]``."""
    for i, ep in enumerate(obs):
        (line,) = ax.plot(ep[:, 1], lw=1.4, label=f"y, #{i + 1}")
        ax.plot(ep[:, 2], lw=1.0, ls="--", color=line.get_color(), label=f"vy, #{i + 1}")
    ax.set(title=title, xlabel="step", ylabel="value")
    ax.legend(fontsize=7, ncol=2)


@torch.no_grad()
def future_predictions(model: nn.Module, episode: np.ndarray, context: int = 16,
                       k: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """For every start ``t`` of an episode: the predicted and the true observation ``k``
    steps after the context ``[t, t + context)``."""
    ep = torch.from_numpy(episode)
    starts = range(0, len(ep) - context - k + 1)
    ctx = torch.stack([ep[s:s + context] for s in starts])
    pred = rollout(model, ctx, k)[:, -1].numpy()
    true = np.stack([episode[s + context + k - 1] for s in starts])
    return pred, true


def visual_comparison(ax: plt.Axes, model: nn.Module, episode: np.ndarray, *,
                      context: int = 16, k: int = 10, tolerance: float = 0.05,
                      marks: int = 6) -> float:
    """One panel of Figs 6.3–6.8: the true height over time (grey), the height predicted
    ``k`` steps ahead from each context (blue; red where off by more than ``tolerance``),
    and at a few moments the current state (yellow) with its true future (sky blue).
    Returns the share of predictions within ``tolerance``."""
    pred, true = future_predictions(model, episode, context, k)
    t_future = np.arange(context + k - 1, context + k - 1 + len(pred))
    ax.plot(episode[:, 1], color="0.75", lw=2, zorder=1)
    ok = np.abs(pred[:, 1] - true[:, 1]) <= tolerance
    ax.scatter(t_future[ok], pred[ok, 1], s=5, color=PREDICTED, zorder=3)
    ax.scatter(t_future[~ok], pred[~ok, 1], s=7, color=WRONG, zorder=4)
    for i in np.linspace(0, len(pred) - 1, marks).astype(int):
        now = t_future[i] - k
        ax.scatter([now], [episode[now, 1]], s=40, color=CURRENT, edgecolor="k", lw=0.4,
                   zorder=5)
        ax.scatter([t_future[i]], [true[i, 1]], s=40, color=TRUE_FUTURE, edgecolor="k",
                   lw=0.4, zorder=5)
    ax.set_ylim(-1.0, 1.05)
    return float(ok.mean())


def visual_legend(fig: plt.Figure, k: int, tolerance: float) -> None:
    handles = [plt.Line2D([], [], color="0.75", lw=2, label="true height"),
               plt.Line2D([], [], ls="", marker="o", color=CURRENT, mec="k", label="current"),
               plt.Line2D([], [], ls="", marker="o", color=TRUE_FUTURE, mec="k",
                          label=f"true, {k} steps on"),
               plt.Line2D([], [], ls="", marker="o", color=PREDICTED,
                          label=f"predicted, within {tolerance}"),
               plt.Line2D([], [], ls="", marker="o", color=WRONG, label="predicted, off")]
    fig.legend(handles=handles, loc="lower center", ncol=5, fontsize=8, frameon=False)


def loss_curves(ax: plt.Axes, histories: Mapping[str, Sequence[History]], title: str) -> None:
    """Training (solid) and validation (dashed) loss per model, mean over seeds, log y."""
    for name, hists in histories.items():
        n = min(len(h.train_loss) for h in hists)
        train = np.mean([h.train_loss[:n] for h in hists], axis=0)
        val = np.mean([h.val_loss[:n] for h in hists], axis=0)
        (line,) = ax.plot(range(1, n + 1), train, lw=1.4, label=f"{name} train")
        ax.plot(range(1, n + 1), val, lw=1.2, ls="--", color=line.get_color(),
                label=f"{name} val")
    ax.set(title=title, xlabel="epoch", ylabel="MSE", yscale="log")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
