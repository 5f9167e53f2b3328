"""The figure functions of the plotting modules (issue 21): every axes labelled on x and y,
no legend over an axes, and the Tables 7.3–7.6 bars and the Tables 6.4/6.5 grid hold
what they show."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from thesis_lib.envs.socnav import LITE, SocNavEnv  # noqa: E402
from thesis_lib.envs.socnav.metrics import NINE_METRICS  # noqa: E402
from thesis_lib.experiments.ch5_world_model_agents import plots as F  # noqa: E402
from thesis_lib.experiments.ch7_adaptive_horizon import plots as HP  # noqa: E402
from thesis_lib.experiments.ch7_comparison import plots as CP  # noqa: E402
from thesis_lib.experiments.tabulations import plots as S  # noqa: E402
from thesis_lib.workbook import tables  # noqa: E402

MODELS = ["SAC", "PPO", "SAC + CGLSTM (Adaptive Prediction Horizon)"]


def _snapshot() -> plt.Figure:
    env = SocNavEnv(LITE, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    fig, ax = plt.subplots()
    S.snapshot(ax, env.render(), LITE.half_size, "LiteSocNavGym", t=env.t, dt=LITE.dt)
    fig.tight_layout()
    S.snapshot_legend(fig)
    return fig


def _joystick() -> plt.Figure:
    trace = pd.DataFrame([{"seed": s, "reward_fn": r, "goal_distance": 5.0 - 0.5 * t,
                           "reward": 0.1} for s in (0, 1) for r in ("a", "b")
                          for t in range(10)])
    fig, axes = plt.subplots(1, 2)
    S.joystick(axes, trace, ["a", "b"])
    fig.tight_layout()
    S.seed_legend(fig, axes[0])
    return fig


def _histograms() -> plt.Figure:
    rng = np.random.default_rng(0)
    episodes = pd.DataFrame([{"agent": a, **{m: rng.random() for m in NINE_METRICS}}
                             for a in ("A", "B") for _ in range(10)])
    return F.metric_histograms(episodes, ["A", "B"], "test")


def _steps(horizons, n=200) -> pd.DataFrame:
    rng = np.random.default_rng(1)
    return pd.DataFrame({"step": np.arange(1, n + 1), "horizon": rng.choice(horizons, n),
                         "entropy": rng.random(n)})


def _horizon_usage() -> plt.Figure:
    runs = {"set A": _steps([1, 2, 3]), "set B": _steps([1, 2, 4, 8])}
    return HP.horizon_usage(runs, {"set A": [1, 2, 3], "set B": [1, 2, 4, 8]}, runs, 200, 5, 0)


def _curves() -> plt.Figure:
    band = pd.DataFrame({"step": [10, 20], "mean": [0.0, 1.0], "min": [-1.0, 0.0],
                         "max": [1.0, 2.0]})
    fig, ax = plt.subplots(figsize=(7, 5))
    CP.training_curves(ax, {"SAC": band, "PPO": band}, 5, "curves")
    fig.tight_layout()
    return fig


def _by_entropy() -> plt.Figure:
    rows = pd.DataFrame([{"model": m, "entropy group": g, "success_rate_pct": 50.0,
                          "success_rate_pct_ci95_low": 30.0,
                          "success_rate_pct_ci95_high": 70.0}
                         for m in ("fixed", "adaptive") for g in (1, 2, 3, 4)])
    fig, ax = plt.subplots(figsize=(6, 4.4))
    CP.success_by_entropy(ax, rows, "success rate (%)", "by entropy")
    fig.tight_layout()
    return fig


def _beside(seeds: int = 3) -> pd.DataFrame:
    """A Tables 7.3-shaped comparison: the last model has no result of ours."""
    thesis = pd.DataFrame({"model": MODELS, "success_rate_pct": [98.0, 82.0, 100.0],
                           "avg_return": [169.0, 71.0, 175.0]})
    cols = ["success_rate_pct", "avg_return"]
    per_seed = pd.DataFrame([{"model": m, "seed": s, "success_rate_pct": 50.0 + 10 * s + i,
                              "avg_return": 100.0 - 5 * s - i}
                             for i, m in enumerate(MODELS[:2]) for s in range(seeds)])
    ours = tables.summarize_seeds(per_seed, by=["model"], metrics=cols)
    return tables.beside_thesis(ours, tables.thesis_long(thesis, ["model"], cols),
                                on=["model", "metric"], budget="small")


FIGURES = {"snapshot": _snapshot, "joystick": _joystick, "histograms": _histograms,
           "horizon_usage": _horizon_usage, "training_curves": _curves,
           "success_by_entropy": _by_entropy, "metric_bars": lambda: CP.metric_bars(
               _beside(), "Table 7.3")}


@pytest.fixture(params=list(FIGURES), ids=list(FIGURES))
def figure(request):
    fig = FIGURES[request.param]()
    fig.canvas.draw()
    yield fig
    plt.close(fig)


def test_every_axes_has_x_and_y_labels(figure):
    for ax in figure.axes:
        assert ax.get_xlabel().strip() and ax.get_ylabel().strip(), ax.get_title()


def test_no_legend_covers_an_axes(figure):
    legends = [*figure.legends, *(ax.get_legend() for ax in figure.axes if ax.get_legend())]
    assert legends, "every figure here has a legend"
    for legend in legends:
        box = legend.get_window_extent()
        for ax in figure.axes:
            assert not box.overlaps(ax.get_window_extent()), (
                [t.get_text() for t in legend.get_texts()], ax.get_title())


def test_snapshot_names_what_it_draws_and_crops_the_clipped_label():
    fig = _snapshot()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    for thing in ("robot", "goal", "human", "table"):
        assert any(thing in label for label in labels), (thing, labels)
    ax = fig.axes[0]
    # the renderer writes "t = …" 0.05 m above the map's top edge: cropped away
    assert ax.get_ylim()[1] < LITE.half_size + 0.05
    assert "t = 5" in ax.get_title()
    plt.close(fig)


def test_joystick_reads_left_to_right():
    fig = _joystick()
    for ax in fig.axes:
        lo, hi = ax.get_xlim()
        assert lo < hi  # not inverted
        x = ax.get_lines()[0].get_xdata()
        assert x[0] == 0 and np.all(np.diff(x) > 0)  # distance covered grows along the run
    plt.close(fig)


def test_horizon_shares_keep_every_phase():
    """A phase before the predictor's first prediction keeps its (empty) bar."""
    steps = pd.DataFrame({"step": np.arange(1, 301), "horizon": [0] * 100 + [5] * 200})
    share = HP.horizon_shares(steps, [1, 5], 300, 5)
    assert share.index.tolist() == [1, 2, 3, 4, 5] and share.columns.tolist() == [1, 5]
    assert share.loc[1].sum() == 0 and share.loc[2:, 5].tolist() == [1.0] * 4


def test_metric_bars_one_bar_per_model_and_metric_with_intervals_and_thesis():
    table = _beside()
    fig = CP.metric_bars(table, "Table 7.3")
    assert len(fig.axes) == 2  # one panel per metric
    for ax, metric in zip(fig.axes, ["success_rate_pct", "avg_return"], strict=True):
        rows = table[table["metric"] == metric].set_index("model").reindex(MODELS)
        bars = [p for p in ax.patches if isinstance(p, Rectangle)]
        assert len(bars) == len(MODELS)
        assert [b.get_width() for b in bars] == pytest.approx(
            np.nan_to_num(rows["ours"].to_numpy()))
        assert [t.get_text() for t in ax.get_yticklabels()] == [*MODELS[:2],
                                                                f"{MODELS[2]} (not run)"]
        (thesis,) = [ln for ln in ax.get_lines() if ln.get_marker() == "D"]
        assert list(thesis.get_xdata()) == pytest.approx(rows["thesis"].tolist())
        # error bars for the two models run (the third has no result, hence "not run")
        (errors,) = ax.collections
        spans = np.sort([sorted(seg[:, 0]) for seg in errors.get_segments()], axis=0)
        expected = np.sort(rows[["ci95_low", "ci95_high"]].dropna().to_numpy(), axis=0)
        np.testing.assert_allclose(spans, expected)
        assert ax.get_xlabel() == CP.METRIC_LABELS[metric]
    plt.close(fig)


def test_metric_bars_tell_not_run_from_no_value():
    """A model run but without a value for one metric (no success, so no path length) is
    not marked "not run" there."""
    table = _beside()
    table.loc[(table["model"] == "PPO") & (table["metric"] == "avg_return"), "ours"] = np.nan
    fig = CP.metric_bars(table, "Table 7.3")
    success, ret = ([t.get_text() for t in ax.texts] for ax in fig.axes)
    assert success == [] and ret == ["no value"]  # "not run" is in the label, not the data
    assert [t.get_text() for t in fig.axes[1].get_yticklabels()][1] == "PPO"
    plt.close(fig)


def test_metric_bars_one_seed_draws_no_interval():
    fig = CP.metric_bars(_beside(seeds=1), "Table 7.3")
    for ax in fig.axes:
        assert all(len(c.get_segments()) == 0 for c in ax.collections)
    plt.close(fig)


def test_grid_has_models_as_rows_and_k_as_columns():
    long = pd.DataFrame([{"model": m, "metric": f"mae_k{k}", "thesis": 10 * i + k,
                          "ours": 100 * i + k} for i, m in enumerate(["LSTM", "CGLSTM"])
                         for k in (1, 3, 5, 10)])
    g = tables.grid(long, "model", {f"mae_k{k}": f"k = {k}" for k in (1, 3, 5, 10)})
    assert g["model"].tolist() == ["LSTM", "CGLSTM"]
    assert list(g.columns[1:]) == [f"k = {k} {side}" for k in (1, 3, 5, 10)
                                   for side in ("thesis", "ours")]
    assert g.loc[1, "k = 5 thesis"] == 15 and g.loc[1, "k = 10 ours"] == 110
    assert g.loc[0, "k = 3 ours"] == 3


def test_grid_names_a_missing_metric():
    long = pd.DataFrame([{"model": "LSTM", "metric": "mae_k1", "thesis": 1.0, "ours": 2.0}])
    with pytest.raises(KeyError, match="mae_k3.*name those"):
        tables.grid(long, "model", {"mae_k3": "k = 3"})


# ----- what a reader sees of a published run (issue 35) -----------------------------------
def _overlapping(labels) -> list[tuple[str, str]]:
    shown = [t for t in labels if t.get_text() and t.get_visible()]
    boxes = [t.get_window_extent() for t in shown]
    return [(shown[i].get_text(), shown[j].get_text()) for i in range(len(shown))
            for j in range(i + 1, len(shown)) if boxes[i].overlaps(boxes[j])]


def test_the_horizon_panel_of_a_150k_step_run_has_readable_ticks_and_legends():
    """Figs 7.7/7.8 at today's 150,000 steps: no x tick labels run into each other
    (``75000100000125000150000``), and every legend is at least 8 pt."""
    n = 150_000
    runs = {"set A": _steps([1, 2, 3], n), "set B": _steps([1, 2, 4, 8], n)}
    fig = HP.horizon_usage(runs, {"set A": [1, 2, 3], "set B": [1, 2, 4, 8]}, runs, n, 5, 0)
    fig.canvas.draw()
    panel = fig.axes[len(runs)]
    ticks = panel.get_xticklabels()
    assert _overlapping(ticks) == [] and len([t for t in ticks if t.get_text()]) <= 6
    assert any(t.get_text().endswith("k") for t in ticks)
    for ax in fig.axes:
        if (legend := ax.get_legend()) is not None:
            assert min(t.get_fontsize() for t in legend.get_texts()) >= 8
    plt.close(fig)
    assert HP.thousands(150_000) == "150k" and HP.thousands(12_500) == "12.5k"
    assert HP.thousands(800) == "800"


def test_a_model_not_run_is_said_outside_the_data_where_no_diamond_hides_it():
    fig = CP.metric_bars(_beside(), "Table 7.3")
    fig.canvas.draw()
    for ax in fig.axes:
        labels = [t.get_text() for t in ax.get_yticklabels()]
        assert labels[-1] == f"{MODELS[-1]} (not run)" and labels[0] == MODELS[0]
        assert all(t.get_text() != "not run" for t in ax.texts)  # none under a diamond
    plt.close(fig)
