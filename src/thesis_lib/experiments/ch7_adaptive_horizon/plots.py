"""The horizon-usage figure of the Figs 7.7/7.8 notebook: which horizons the adaptive
rules chose over training, and the horizon and policy entropy along it (matplotlib).
Legends sit outside the axes, so they cover no bar or line."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import FuncFormatter, MaxNLocator

#: The legends' font size (points): readable beside 7-point tick labels.
LEGEND_PT = 8.5
#: The most x ticks of a panel along training (its step counts run to six digits).
STEP_TICKS = 5


def thousands(value: float, _pos: int | None = None) -> str:
    """An env step as a tick label: ``150k``, ``12.5k``, ``800``."""
    return f"{value / 1000:g}k" if abs(value) >= 1000 else f"{value:g}"


def horizon_shares(steps: pd.DataFrame, horizons: Sequence[int], total_steps: int,
                   phases: int) -> pd.DataFrame:
    """The share of each horizon among the steps of each of ``phases`` equal step ranges
    of training (rows: phase 1 … ``phases``, columns: ``horizons``). ``steps``: one row per
    env step, ``step`` and ``horizon``; steps with no prediction yet (horizon 0) are left
    out."""
    st = steps[steps["horizon"] > 0]
    phase = np.minimum((st["step"] - 1) * phases // total_steps, phases - 1) + 1
    share = pd.crosstab(phase.rename("phase"), st["horizon"], normalize="index")
    # every phase keeps its place: one with no prediction yet shows an empty bar
    return share.reindex(index=range(1, phases + 1), columns=list(horizons), fill_value=0.0)


def shares_bars(ax: plt.Axes, share: pd.DataFrame, title: str) -> None:
    """Stacked bars, one a phase, one segment a horizon; the legend right of the axes."""
    bottom = np.zeros(len(share))
    for h in share.columns:
        ax.bar(share.index, share[h], bottom=bottom, label=f"T = {h}")
        bottom += share[h].to_numpy()
    ax.set(xlabel=f"training phase (1 … {len(share)}, equal step ranges)",
           ylabel="share of steps", ylim=(0, 1), xticks=list(share.index), title=title)
    handles, labels = ax.get_legend_handles_labels()  # top to bottom, as stacked
    ax.legend(handles[::-1], labels[::-1], fontsize=LEGEND_PT, loc="upper left",
              bbox_to_anchor=(1.01, 1.0), title="horizon", title_fontsize=7, frameon=False)


def horizon_and_entropy(ax: plt.Axes, runs: Mapping[str, pd.DataFrame], window: int,
                        title: str) -> plt.Axes:
    """The horizon (solid, left axis) and the policy entropy (dotted, right axis) along
    training, rolling means over ``window`` steps, one colour per rule (``runs``: label →
    the steps of one run). One legend for both axes, below them. Returns the right axis."""
    right = ax.twinx()
    for i, (label, st) in enumerate(runs.items()):
        ax.plot(st["step"], st["horizon"].where(st["horizon"] > 0)
                .rolling(window, min_periods=1).mean(), color=f"C{i}",
                label=f"horizon, {label}")
        right.plot(st["step"], st["entropy"].rolling(window, min_periods=1).mean(),
                   color=f"C{i}", ls=":", label=f"entropy, {label}")
    ax.set(xlabel="env step", ylabel=f"horizon (steps), rolling mean of {window}", title=title)
    right.set(xlabel="env step", ylabel="policy entropy (nats)")
    ax.xaxis.set_major_locator(MaxNLocator(STEP_TICKS))  # six-digit steps: few, short ticks
    ax.xaxis.set_major_formatter(FuncFormatter(thousands))
    lines = ax.get_legend_handles_labels()
    more = right.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=LEGEND_PT, ncol=2, frameon=False,
              loc="upper center", bbox_to_anchor=(0.5, -0.2))
    return right


def horizon_usage(runs: Mapping[str, pd.DataFrame], horizons: Mapping[str, Sequence[int]],
                  first_seed: Mapping[str, pd.DataFrame], total_steps: int, phases: int,
                  seed: int) -> plt.Figure:
    """The figure: one bar panel per adaptive rule (``runs``: label → the steps of all its
    seeds; ``horizons``: label → its candidate horizons), then the horizon and entropy of
    the runs of ``seed`` (``first_seed``: label → its steps)."""
    fig, axes = plt.subplots(1, len(runs) + 1, figsize=(4.6 * (len(runs) + 1), 3.9))
    for ax, (label, steps) in zip(axes, runs.items(), strict=False):
        shares_bars(ax, horizon_shares(steps, horizons[label], total_steps, phases),
                    f"horizons used, adaptive {label}")
    horizon_and_entropy(axes[-1], first_seed, max(1, total_steps // 50),
                        f"horizon (solid) and entropy (dotted), seed {seed}")
    fig.tight_layout()
    return fig
