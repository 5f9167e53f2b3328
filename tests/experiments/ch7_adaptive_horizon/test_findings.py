"""The claims of Figs 7.7/7.8: each check holds, fails and is inconclusive on constructed
per-seed rows."""

from __future__ import annotations

import pandas as pd
import pytest

from thesis_lib.experiments.ch7_adaptive_horizon import findings as K
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE

FIXED = "fixed 8"


def rows(column: str, **by_variant: list[float]) -> pd.DataFrame:
    names = {"A": "set A", "B": "set B", "fixed": FIXED}
    return pd.DataFrame([{"variant": names[v], "seed": s, column: x}
                         for v, xs in by_variant.items() for s, x in enumerate(xs)])


def test_gate_is_the_best_variants_mean_final_return():
    r = rows("final_return", A=[100.0, 140.0], B=[50.0, 60.0])
    assert K.learned(r, 120) == (True, "best 120.0 ≥ 120")
    assert K.learned(r, 121)[0] is False


def test_set_b_against_set_a():
    assert K.set_b_beats_set_a(rows("final_return", A=[1.0, 1.2, 0.9], B=[5.0, 5.1, 4.8])
                               ).verdict == HOLDS
    assert K.set_b_beats_set_a(rows("final_return", A=[5.0, 5.1, 4.8], B=[1.0, 1.2, 0.9])
                               ).verdict == FAILS
    assert K.set_b_beats_set_a(rows("final_return", A=[1.0], B=[5.0])).verdict == INCONCLUSIVE
    with pytest.raises(KeyError, match="set A"):
        K.set_b_beats_set_a(rows("final_return", B=[5.0]))


def test_set_b_cost_is_read_on_cpu_seconds_where_recorded():
    wall = rows("wall_time_s", B=[10.0, 11.0, 10.5], fixed=[20.0, 21.0, 19.0])
    assert K.set_b_trains_faster(wall, FIXED).verdict == HOLDS  # no CPU seconds: wall time
    assert "wall_time_s" in K.set_b_trains_faster(wall, FIXED).detail
    assert K.set_b_trains_faster(rows("wall_time_s", B=[20.0, 21.0, 19.0],
                                      fixed=[10.0, 11.0, 10.5]), FIXED).verdict == FAILS
    # faster on the wall clock (a quiet machine), not on CPU seconds: the CPU decides
    both = wall.assign(cpu_time_s=rows("cpu_time_s", B=[30.0, 31.0, 29.0],
                                       fixed=[20.0, 21.0, 19.0])["cpu_time_s"])
    out = K.set_b_trains_faster(both, FIXED)
    assert out.verdict == FAILS and out.detail.startswith("cpu_time_s")
    one_missing = both.assign(cpu_time_s=both["cpu_time_s"].where(both.index != 0))
    assert K.set_b_trains_faster(one_missing, FIXED).detail.startswith("wall_time_s")
    # the detail's ratio is of what the verdict read: CPU seconds 30 / 20, not the wall clock
    assert K.time_ratio(both, FIXED) == "CPU-time ratio 1.50"
    assert K.time_ratio(one_missing, FIXED) == "wall-time ratio 0.53"  # 10.5 / 20


def test_predictor_cost_is_one_sided_at_most_about_two_percent():
    cost, check = "predictor_ms_per_step", K.predictor_cost_at_most_about
    assert check(rows(cost, B=[1.02, 1.021, 1.019], fixed=[1.0] * 3), FIXED, 2).verdict == HOLDS
    # a confident policy, far cheaper than the fixed horizon: "at most 2 % more" holds
    assert check(rows(cost, B=[0.5, 0.52, 0.49], fixed=[1.0] * 3), FIXED, 2).verdict == HOLDS
    assert check(rows(cost, B=[1.3, 1.32, 1.29], fixed=[1.0] * 3), FIXED, 2).verdict == FAILS
    assert check(rows(cost, B=[0.9, 1.3, 1.1], fixed=[1.0] * 3), FIXED, 2
                 ).verdict == INCONCLUSIVE
    assert check(rows(cost, B=[0.5], fixed=[1.0]), FIXED, 2
                 ).verdict == INCONCLUSIVE  # one seed: no interval
