"""Figures of the chapter-2 SocNav notebooks: the world snapshots (Figs 2.1, 7.10) and the
joystick reward (Fig 2.3), drawn with matplotlib.

The snapshots are :func:`thesis_lib.envs.socnav.render.draw` frames, used as they are (the
renderer is science and keyed): this module places a frame on axes in metres, crops the
renderer's margin (where its ``t = …`` label sits, half cut off) and adds the legend the
frame lacks.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

#: The renderer draws the map ``[-half, half]²`` with this margin (m) on every side.
RENDER_MARGIN_M = 0.3
#: How much of that margin a snapshot keeps (m): the map's edge, not the label above it.
KEPT_MARGIN_M = 0.04


def snapshot(ax: plt.Axes, frame: np.ndarray, half_size: float, title: str, *, t: int,
             dt: float) -> None:
    """One rendered frame on ``ax`` in world coordinates (m), its margin cropped, titled
    with the step ``t`` and the time it stands for."""
    edge = half_size + RENDER_MARGIN_M
    ax.imshow(frame, extent=(-edge, edge, -edge, edge), interpolation="antialiased")
    kept = half_size + KEPT_MARGIN_M
    ax.set(xlim=(-kept, kept), ylim=(-kept, kept), xlabel="x (m)", ylabel="y (m)")
    ax.set_title(f"{title}\nstep t = {t} ({t * dt:g} s)", fontsize=9)
    ax.tick_params(labelsize=7)


def snapshot_handles() -> list[Line2D]:
    """Legend entries for what the renderer draws, in its colours."""
    dot = {"ls": "", "marker": "o", "ms": 9}
    return [
        Line2D([], [], color="tab:blue", label="robot (line: heading)", **dot),
        Line2D([], [], color="tab:green", alpha=0.35, label="robot's goal", **dot),
        Line2D([], [], color="tab:orange", label="human (line: heading)", **dot),
        Line2D([], [], color="tab:orange", ls="", marker="x", ms=7, label="human's goal"),
        Line2D([], [], color="0.6", ls="", marker="s", ms=9, label="table / plant"),
        Line2D([], [], color="k", lw=1.5, label="map edge"),
    ]


def snapshot_legend(fig: plt.Figure) -> None:
    """One legend for every panel, below them (it covers none)."""
    fig.legend(handles=snapshot_handles(), loc="lower center", ncol=6, fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, -0.02))


def joystick(axes: Sequence[plt.Axes], trace: pd.DataFrame, rewards: Sequence[str]) -> None:
    """Fig 2.3, one panel per reward function: the cumulative reward against the distance
    the robot has covered toward its goal (so the approach reads left to right), one line
    per seed. ``trace`` has one row per step: seed, reward_fn, goal_distance (before the
    step), reward."""
    for ax, name in zip(axes, rewards, strict=True):
        for seed, g in trace[trace["reward_fn"] == name].groupby("seed"):
            covered = g["goal_distance"].iloc[0] - g["goal_distance"]
            ax.plot(covered, g["reward"].cumsum(), lw=1.2, label=f"seed {seed}")
        ax.set(title=f"reward {name!r}", xlabel="distance covered toward the goal (m)",
               ylabel="cumulative reward")


def seed_legend(fig: plt.Figure, ax: plt.Axes, title: str = "episode") -> None:
    """The seeds' legend once, below every panel."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
               ncol=min(len(labels), 8), fontsize=8, frameon=False, title=title,
               title_fontsize=8)
