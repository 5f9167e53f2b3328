"""Figures 5.6 and 5.7: the nine test metrics of §5.3.2 as histograms, one panel a metric,
drawn with matplotlib."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

from thesis_lib.envs.socnav.metrics import NINE_METRICS

#: Each metric's x-axis label: what it measures and its unit (see ``envs.socnav.metrics``).
METRIC_LABELS: dict[str, str] = {
    "discomfort_rate": "discomfort rate (share of steps)",
    "distance_travelled": "distance travelled (m)",
    "simulation_time": "simulation time (s)",
    "human_collision": "collided with a human",
    "max_steps_reached": "timed out (maximum steps reached)",
    "cumulative_reward": "cumulative reward",
    "success": "reached the goal",
    "idle_time": "idle time (s)",
    "personal_space_compliance": "personal-space compliance (share of steps)",
}
#: The metrics that are yes/no per episode: their axis reads "no" and "yes".
YES_NO = ("human_collision", "max_steps_reached", "success")


def metric_histograms(episodes: pd.DataFrame, methods: Sequence[str], title: str,
                      bins: int = 12) -> plt.Figure:
    """A 3 × 3 grid, one histogram of every method's test episodes per metric of
    :data:`NINE_METRICS` (``episodes``: one row per episode, an ``agent`` column and the
    nine metrics), with one legend for the methods below the grid."""
    fig, axes = plt.subplots(3, 3, figsize=(11, 8.4))
    for ax, metric in zip(axes.flat, NINE_METRICS, strict=True):
        values = [episodes.loc[episodes["agent"] == m, metric].astype(float).to_numpy()
                  for m in methods]
        # one set of bin edges for all methods, so their bars line up
        edges = np.histogram_bin_edges(np.concatenate(values), bins=bins)
        ax.hist(values, bins=edges, label=list(methods), alpha=0.8)
        better = "higher" if NINE_METRICS[metric] > 0 else "lower"
        ax.set_title(f"{metric.replace('_', ' ')} ({better} is better)", fontsize=9)
        ax.set(xlabel=METRIC_LABELS[metric], ylabel="test episodes")
        ax.xaxis.label.set_fontsize(8)
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # counts
        if metric in YES_NO:
            ax.set_xticks([0, 1], ["no", "yes"])
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8,
               frameon=False)
    return fig
