"""Figures of the chapter-7 comparison notebooks (Tables 7.3/7.4 on LunarLander, 7.5/7.6
on LiteSocNavGym), drawn with matplotlib: the training curves (Figs 7.11, 7.12), success
by policy entropy, and each table as bars beside the thesis' values. Legends sit outside
the axes, so they cover no data."""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.transforms import blended_transform_factory

#: Each column of Tables 7.3–7.6 as an axis label, with its unit.
METRIC_LABELS: dict[str, str] = {
    "success_rate_pct": "success rate (%)",
    "avg_return": "average test return",
    "avg_path_length": "average path length of successful episodes (steps)",
    "weighted_success_efficiency": "Eq. 7.6 weighted score (0–100)",
    "avg_inference_time_ms": "inference time per step (ms)",
    "avg_simulation_time_ms": "simulation time per step (ms)",
    "computational_efficiency_h": "evaluation time (h)",
}
BAR, THESIS = "C0", "k"


def training_curves(ax: plt.Axes, bands: Mapping[str, pd.DataFrame], smooth: int,
                    title: str) -> None:
    """Figs 7.11/7.12: per model (``bands``: display name → ``curve_band`` output), the
    mean over seeds as a line and the seeds' span as a band; the legend below the axes."""
    for i, (name, band) in enumerate(bands.items()):
        ax.plot(band["step"], band["mean"], color=f"C{i}", label=name)
        ax.fill_between(band["step"], band["min"], band["max"], color=f"C{i}", alpha=0.15)
    ax.set(xlabel="env step", ylabel=f"episode return, rolling mean of {smooth}", title=title)
    ax.legend(fontsize=7, ncol=2, frameon=False, loc="upper center",
              bbox_to_anchor=(0.5, -0.15), title="line: mean over seeds; band: their span",
              title_fontsize=7)


def success_by_entropy(ax: plt.Axes, by_entropy: pd.DataFrame, ylabel: str,
                       title: str) -> None:
    """Success (%) per entropy quarter of the test scenarios, one line per model with its
    Wilson 95 % interval (``by_entropy``: ``findings_entropy.success_by_entropy``, in %);
    the legend below the axes."""
    groups = by_entropy.groupby("model", sort=False)
    for i, (model, rows) in enumerate(groups):
        x = rows["entropy group"] + (i - (groups.ngroups - 1) / 2) * 0.08  # side by side
        share = rows["success_rate_pct"]
        ax.errorbar(x, share, capsize=3, fmt="o-", color=f"C{i}", label=model,
                    yerr=[share - rows["success_rate_pct_ci95_low"],
                          rows["success_rate_pct_ci95_high"] - share])
    ax.set(xlabel="entropy quarter of the test scenarios (1 = most confident)",
           ylabel=ylabel, xticks=sorted(by_entropy["entropy group"].unique()), title=title)
    ax.legend(fontsize=7, frameon=False, loc="upper center", bbox_to_anchor=(0.5, -0.18),
              title="bars: Wilson 95 % intervals", title_fontsize=7)


def metric_bars(table: pd.DataFrame, title: str) -> plt.Figure:
    """A table of :func:`thesis_lib.workbook.tables.beside_thesis` (``model``, ``metric``,
    ``thesis``, ``ours``, ``ci95_low``, ``ci95_high``) as one panel per metric: a bar per
    model for our mean over seeds, its 95 % interval as an error bar where there is one,
    and the thesis' value as a black diamond. A model with no result of ours is marked
    "(not run)" in its label, greyed, outside the data (a thesis diamond hides nothing);
    one with results but none for this metric "no value", above the diamonds. The legend
    sits above the panels."""
    metrics = list(dict.fromkeys(table["metric"]))
    models = list(dict.fromkeys(table["model"]))
    y = np.arange(len(models))
    # a model run but without a value here (e.g. no path length without a success)
    run = set(table.loc[table["ours"].notna(), "model"])
    height = (0.32 * len(models) + 1.1) * len(metrics) + 0.8  # inches
    fig, axes = plt.subplots(len(metrics), 1, figsize=(7.5, height), squeeze=False)
    for ax, metric in zip(axes[:, 0], metrics, strict=True):
        rows = (table[table["metric"] == metric].set_index("model").reindex(models))
        ours = rows["ours"].astype(float).to_numpy()
        ax.barh(y, np.nan_to_num(ours), color=BAR, alpha=0.75, height=0.6)
        lo, hi = rows["ci95_low"].astype(float), rows["ci95_high"].astype(float)
        has_ci = (lo.notna() & hi.notna()).to_numpy()
        below = np.maximum(ours - lo.to_numpy(), 0)  # >= 0 even for a mean at a clipped end
        above = np.maximum(hi.to_numpy() - ours, 0)
        ax.errorbar(ours[has_ci], y[has_ci], fmt="none", ecolor="0.2", capsize=3,
                    xerr=[below[has_ci], above[has_ci]])
        ax.plot(rows["thesis"].astype(float), y, ls="", marker="D", ms=5, color=THESIS)
        at_left = blended_transform_factory(ax.transAxes, ax.transData)
        for yi in y[np.isnan(ours) & np.isin(models, list(run))]:  # run, but no value here
            ax.text(0.01, yi, "no value", transform=at_left, va="center", fontsize=7,
                    color="0.3", zorder=5, bbox={"fc": "white", "ec": "none", "pad": 1})
        ax.axvline(0, color="0.5", lw=0.6)
        # a model not run is said in its label, outside the data, where no diamond lies
        ax.set_yticks(y, [m if m in run else f"{m} (not run)" for m in models], fontsize=7)
        for label, m in zip(ax.get_yticklabels(), models, strict=True):
            if m not in run:
                label.set_color("0.45")
        ax.invert_yaxis()  # the table's order, top to bottom
        ax.set(xlabel=METRIC_LABELS.get(metric, metric), ylabel="model")
        ax.tick_params(axis="x", labelsize=7)
    handles = [Patch(color=BAR, alpha=0.75, label="ours: mean over seeds"),
               Line2D([], [], color="0.2", marker="|", ms=8, ls="-",
                      label="ours: 95 % interval over seeds"),
               Line2D([], [], ls="", marker="D", ms=5, color=THESIS, label="thesis")]
    fig.suptitle(title, fontsize=10, y=1 - 0.1 / height, va="top")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.75 / height))  # the top 0.75 in: title, legend
    fig.legend(handles=handles, loc="upper center", ncol=3, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 1 - 0.35 / height))
    return fig

