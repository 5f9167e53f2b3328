"""Tables beside the thesis, claims, metrics and the gradient-descent study."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from thesis_lib.agents import metrics
from thesis_lib.experiments import ch3_gradient_descent as gd
from thesis_lib.foundation.params import ParameterError
from thesis_lib.statistics import claims
from thesis_lib.workbook import tables
from thesis_lib.workbook.budgets import default_seeds, preset


def test_mean_ci95_matches_scipy():
    x = [1.0, 2.0, 4.0, 7.0]
    m, lo, hi = tables.mean_ci95(x)
    ref = stats.t.interval(0.95, len(x) - 1, loc=np.mean(x), scale=stats.sem(x))
    assert m == pytest.approx(3.5)
    assert (lo, hi) == pytest.approx(ref)
    assert np.isnan(tables.mean_ci95([5.0])[1])
    assert np.isnan(tables.mean_ci95([])[0])


def test_summarize_and_beside_thesis():
    results = pd.DataFrame({"model": ["a", "a", "b", "b"], "seed": [0, 1, 0, 1],
                            "acc": [0.9, 0.8, 0.7, 0.5]})
    summary = tables.summarize_seeds(results, by=["model"], metrics=["acc"])
    assert summary["ours"].tolist() == pytest.approx([0.85, 0.6])
    assert summary["seeds"].tolist() == [2, 2]
    published = pd.DataFrame({"model": ["b", "a", "c"], "acc": [0.55, 0.95, 0.1]})
    table = tables.beside_thesis(summary, tables.thesis_long(published, ["model"], ["acc"]),
                                 on=["model", "metric"], budget="smoke")
    assert table["model"].tolist() == ["b", "a", "c"]  # thesis order; its rows all kept
    assert table["delta"].iloc[:2].tolist() == pytest.approx([0.05, -0.1])
    assert np.isnan(table["ours"].iloc[2])
    assert (table["note"] == tables.SMOKE_NOTE).all()
    md = tables.to_markdown(table)
    assert "smoke ⚠" in md and "not comparable" in md
    small = tables.beside_thesis(summary, tables.thesis_long(published, ["model"], ["acc"]),
                                 on=["model", "metric"], budget="small")
    assert "⚠" not in tables.to_markdown(small)
    with pytest.raises(KeyError, match="lack columns"):
        tables.summarize_seeds(results, by=["model"], metrics=["loss"])


def test_compare_text_flags_disagreement():
    ours = pd.DataFrame({"alg": ["x", "y"], "kind": ["A", "B"]})
    published = pd.DataFrame({"alg": ["y", "x"], "kind": ["B", "C"]})
    table = tables.compare_text(ours, published, on="alg", columns=["kind"])
    assert table["alg"].tolist() == ["y", "x"]
    assert table["agrees"].tolist() == [True, False]


def test_claims_verdicts_depend_on_budget():
    cs = [claims.Claim("true claim", "§1", lambda: True, min_budget="small", kind="finding"),
          claims.Claim("false claim", "§1", lambda: False, min_budget="smoke", kind="finding")]
    smoke = claims.evaluate(cs, "smoke")
    assert [v.verdict for v in smoke] == [claims.NOT_COMPARABLE, claims.FAILS]
    assert smoke[0].outcome == claims.HOLDS and smoke[0].why_not == "budget"
    assert [v.verdict for v in claims.evaluate(cs, "full")] == [claims.HOLDS, claims.FAILS]
    assert "not comparable at smoke (holds here)" in claims.to_markdown(smoke)
    with pytest.raises(ValueError):
        claims.Claim("x", "§1", lambda: True, min_budget="huge", kind="finding")
    with pytest.raises(ValueError):
        claims.evaluate(cs, "huge")


def test_chapter_7_metrics():
    assert metrics.success_rate([True, False, True, True]) == 75.0
    assert metrics.average_return([1.0, 3.0]) == 2.0
    assert metrics.average_successful_path_length([10, 99, 20], [True, False, True]) == 15.0
    assert np.isnan(metrics.average_successful_path_length([10], [False]))
    assert metrics.weighted_success_efficiency(100.0, 150.0) == pytest.approx(70.002)
    for bad in (lambda: metrics.success_rate([]),
                lambda: metrics.average_return([np.nan]),
                lambda: metrics.average_successful_path_length([1, 2], [True]),
                lambda: metrics.weighted_success_efficiency(90.0, 0.0)):
        with pytest.raises(ValueError):
            bad()


def test_gradient_descent_study_is_seeded_and_behaves():
    a, _ = gd.study([0.3, 1.05], 0.3, [0, 1], steps=40, grad_noise=0.2)
    b, _ = gd.study([0.3, 1.05], 0.3, [0, 1], steps=40, grad_noise=0.2)
    pd.testing.assert_frame_equal(a, b)
    sgd = a[a["optimizer"] == "sgd"].set_index(["lr", "seed"])
    assert (sgd.loc[0.3, "final_loss"] < 0.1).all()
    assert sgd.loc[1.05, "diverged"].all()
    # Without noise a step of 0.5 lands on the minimum in one step (|1 - 2α| = 0).
    path = gd.descend(5.0, "sgd", 0.5, 3, grad_noise=0.0, generator=None)
    assert path[1] == pytest.approx(gd.W_STAR)


def test_budget_presets():
    assert default_seeds("fig_3_2", "smoke") == [0, 1, 2]
    assert preset("fig_3_2", "full").steps > preset("fig_3_2", "smoke").steps
    with pytest.raises(ParameterError, match="unknown artefact 'nope'"):
        preset("nope", "smoke")
    with pytest.raises(AttributeError):
        _ = preset("fig_3_2", "smoke").no_such_setting


def test_a_number_on_another_basis_gets_no_delta():
    ours = pd.DataFrame({"task": ["MNIST", "FMNIST"], "metric": "train_time_s",
                         "ours": [1700.0, 96.0], "ci95_low": np.nan, "ci95_high": np.nan,
                         "seeds": 1})
    thesis_rows = pd.DataFrame({"task": ["MNIST", "FMNIST"], "metric": "train_time_s",
                                "thesis": [1789.0, 0.59]})
    table = tables.beside_thesis(ours, thesis_rows, on=["task", "metric"], budget="small",
                                 other_basis={("FMNIST", "train_time_s"): "per epoch"})
    assert table["delta"].tolist()[0] == -89.0 and np.isnan(table["delta"].tolist()[1])
    assert table["note"].tolist()[1] == "no Δ: per epoch"
    with pytest.raises(KeyError, match="not in the table"):
        tables.beside_thesis(ours, thesis_rows, on=["task", "metric"], budget="small",
                             other_basis={("PTB", "train_time_s"): "x"})
