"""The size of a reduction ("up to x % lower"): the rule, on constructed means and seeds."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from thesis_lib.statistics import reductions
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE
from thesis_lib.workbook import thesis


def test_the_band_is_a_fifth_either_way_and_the_figures_come_from_the_prose():
    assert reductions.up_to_band(50.0) == pytest.approx((40.0, 60.0))
    assert reductions.up_to_band(5.0) == pytest.approx((4.0, 6.0))
    assert reductions.up_to_figures(thesis.load("prose_headline_claims")) == {
        "abstract": 30.0, "1.2.2": 50.0, "8.1.2": 5.0}


def test_reduction_pct_is_one_minus_the_ratio_of_means_with_an_interval():
    est, lo, hi = reductions.reduction_pct([0.7, 0.71, 0.69], [1.0, 1.01, 0.99])
    assert est == pytest.approx(30.0) and lo < est < hi
    est, lo, hi = reductions.reduction_pct([0.7], [1.0])
    assert est == pytest.approx(30.0) and math.isnan(lo) and math.isnan(hi)


def rows(mae: dict[int, dict[str, list[float]]]) -> pd.DataFrame:
    return pd.DataFrame([{"model": m, "seed": s, "k": k, "mae": v}
                         for k, per in mae.items() for m, vs in per.items()
                         for s, v in enumerate(vs)])


def test_up_to_takes_the_largest_reduction_over_k_against_each_baseline():
    seeds = [0.99, 1.0, 1.01]
    at = {1: {"A": [0.9 * x for x in seeds], "B": seeds, "C": seeds},
          3: {"A": [0.7 * x for x in seeds], "B": seeds, "C": seeds}}
    assert reductions.largest_reduction(rows(at), "A", "B")[:2] == (3, pytest.approx(30.0))
    assert reductions.up_to(rows(at), "A", ["B", "C"], 30.0).verdict == HOLDS
    assert reductions.up_to(rows(at), "A", ["B", "C"], 10.0).verdict == FAILS
    wide = {3: {"A": [0.5, 0.7, 0.9], "B": seeds, "C": seeds}}
    assert reductions.up_to(rows(wide), "A", ["B"], 30.0).verdict == INCONCLUSIVE
    assert reductions.up_to(rows(at), "A", ["B", "D"], 30.0).detail == "not run: D"


def test_a_table_of_means_is_read_by_the_same_rule():
    table = pd.DataFrame({"model": ["A", "B"], "mae_k1": [0.9, 1.0], "mae_k3": [0.7, 1.0],
                          "note": ["x", "y"]})
    assert reductions.table_reductions(table, "A", ["B"]) == {"B": ("mae_k3",
                                                                    pytest.approx(30.0))}
    assert reductions.table_up_to(table, "A", ["B"], 30.0)
    assert not reductions.table_up_to(table, "A", ["B"], 50.0)
    assert reductions.shown_reductions({"B": ("mae_k3", 30.0)}) == "B 30.0 % (mae_k3)"
