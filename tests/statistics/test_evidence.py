"""Verdicts that can go either way: separation, equivalence, "about", gates, intervals."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from thesis_lib.statistics import claims, evidence, intervals
from thesis_lib.statistics.claims import Claim, Gate

SEPARATED_HIGH, SEPARATED_LOW = [0.90, 0.91, 0.92, 0.93], [0.50, 0.51, 0.52, 0.53]
NOISY_A, NOISY_B = [0.5, 0.9, 0.1, 0.7], [0.6, 0.2, 0.8, 0.4]


def test_better_holds_fails_or_is_inconclusive():
    assert evidence.better(SEPARATED_HIGH, SEPARATED_LOW).verdict == evidence.HOLDS
    assert evidence.better(SEPARATED_LOW, SEPARATED_HIGH).verdict == evidence.FAILS
    assert evidence.better(NOISY_A, NOISY_B).verdict == evidence.INCONCLUSIVE
    # lower is better: the low values win
    assert evidence.better(SEPARATED_LOW, SEPARATED_HIGH, lower=True).verdict == evidence.HOLDS
    one = evidence.better([0.9], [0.1])  # one seed: a big gap, but no spread to judge it by
    assert one.verdict == evidence.INCONCLUSIVE and "fewer than 2" in one.detail


def test_best_needs_every_rival_separated_and_fails_when_one_is_ahead():
    groups = {"CGLSTM": SEPARATED_HIGH, "LSTM": SEPARATED_LOW, "GRU": [0.6, 0.61, 0.62, 0.6]}
    assert evidence.best(groups, "CGLSTM").verdict == evidence.HOLDS
    assert evidence.best(groups, "LSTM").verdict == evidence.FAILS
    close = {**groups, "GRU": [0.89, 0.93, 0.91, 0.94]}  # a rival inside the noise
    out = evidence.best(close, "CGLSTM")
    assert out.verdict == evidence.INCONCLUSIVE and "GRU" in out.detail
    with pytest.raises(KeyError):
        evidence.best(groups, "RAU")


def test_best_and_at_least_as_good_name_non_string_groups_in_their_detail():
    # float names (timesteps): a rival separated ahead, or one inside the noise, is named
    ahead = {0.25: SEPARATED_LOW, 0.5: SEPARATED_HIGH, 1.0: [0.1, 0.12, 0.11, 0.1]}
    out = evidence.best(ahead, 0.25)
    assert out.verdict == evidence.FAILS and out.detail.startswith("0.5 separated ahead")
    close = evidence.best({0.25: SEPARATED_HIGH, 0.5: [0.89, 0.93, 0.91, 0.94]}, 0.25)
    assert close.verdict == evidence.INCONCLUSIVE and "not separated from 0.5" in close.detail
    behind = evidence.at_least_as_good(ahead, 0.25)
    assert behind.verdict == evidence.FAILS and "0.5 separated ahead of 0.25" in behind.detail


def test_holm_is_stricter_than_uncorrected_tests():
    assert evidence.holm([0.01, 0.04, 0.03]) == [True, False, False]  # 0.03 > 0.05 / 2
    assert evidence.holm([0.01, 0.02, 0.03]) == [True, True, True]
    assert evidence.holm([float("nan"), 0.001]) == [False, True]


def test_equivalence_within_a_margin():
    a = [1.00, 1.01, 0.99, 1.00]
    assert evidence.equivalent(a, [1.0, 1.0, 1.01, 0.99], margin=0.10).verdict == evidence.HOLDS
    assert evidence.equivalent(a, [0.5, 0.51, 0.5, 0.49], margin=0.10).verdict == evidence.FAILS
    wide = evidence.equivalent([1.0, 1.5, 0.6, 1.2], [1.0, 0.7, 1.4, 0.9], margin=0.10)
    assert wide.verdict == evidence.INCONCLUSIVE
    assert evidence.equivalent([1.0], [1.0], margin=0.1).verdict == evidence.INCONCLUSIVE


def test_about_and_at_least():
    assert evidence.about(5.2, 4.0, 6.0, 5.0, band=(3.5, 6.5)).verdict == evidence.HOLDS
    wide = evidence.about(5.2, 0.0, 12.0, 5.0, band=(3.5, 6.5))  # covers 5, and 0 and 12
    assert wide.verdict == evidence.INCONCLUSIVE
    with pytest.raises(ValueError, match="must contain the target"):
        evidence.about(5.0, 4.0, 6.0, 5.0, band=(6.0, 7.0))
    assert evidence.about(-1.0, -3.0, 1.0, 5.0, band=(2.5, 7.5)).verdict == evidence.FAILS
    assert evidence.about(2.0, 1.0, 3.0, 5.0, band=(2.5, 7.5)).verdict == evidence.INCONCLUSIVE
    assert evidence.about(5.0, np.nan, np.nan, 5.0, band=(4.0, 6.0)
                          ).verdict == evidence.INCONCLUSIVE
    assert evidence.at_least(0.8, 0.6, 0.9, 0.5).verdict == evidence.HOLDS
    assert evidence.at_least(0.2, 0.1, 0.3, 0.5).verdict == evidence.FAILS
    assert evidence.at_least(0.5, 0.3, 0.7, 0.5).verdict == evidence.INCONCLUSIVE


def test_at_most_is_one_sided():
    assert evidence.at_most(0.9, 0.85, 0.95, 1.04).verdict == evidence.HOLDS  # far below
    assert evidence.at_most(0.895, 0.895, 0.895, 1.04).verdict == evidence.HOLDS  # one cell
    assert evidence.at_most(1.2, 1.1, 1.3, 1.04).verdict == evidence.FAILS
    assert evidence.at_most(1.0, 0.9, 1.1, 1.04).verdict == evidence.INCONCLUSIVE
    assert evidence.at_most(1.0, np.nan, np.nan, 1.04).verdict == evidence.INCONCLUSIVE


def test_outcome_rejects_unknown_verdicts():
    with pytest.raises(ValueError, match="holds, fails or inconclusive"):
        evidence.Outcome("maybe")


def test_a_gate_not_met_makes_a_claim_not_comparable_whatever_the_budget():
    landed = {"SAC": 0.0}
    gate = Gate("the best baseline lands in at least 50 % of test episodes",
                lambda: landed["SAC"] >= 0.5, lambda: f"SAC lands {100 * landed['SAC']:.0f} %")
    c = Claim("adaptive beats fixed", "§7.4", lambda: False, min_budget="smoke", gate=gate,
              kind=claims.FINDING)
    (v,) = claims.evaluate([c], "full")
    assert v.verdict == claims.NOT_COMPARABLE and v.why_not == "gate"
    assert v.outcome == claims.FAILS and "SAC lands 0 %" in v.gate
    assert "not comparable: gate not met (fails here)" in claims.to_markdown([v])
    landed["SAC"] = 0.9
    (v,) = claims.evaluate([c], "smoke")
    assert v.verdict == claims.FAILS and ": met (SAC lands 90 %)" in v.gate


def test_outcomes_and_kinds_reach_the_verdicts():
    cs = [Claim("A beats B", "§1", lambda: evidence.better(NOISY_A, NOISY_B), "smoke",
                kind=claims.FINDING),
          Claim("our config equals Table 7.1", "§7", lambda: True, "smoke",
                kind=claims.CONSISTENCY)]
    finding, check = claims.evaluate(cs, "smoke")
    assert finding.verdict == claims.INCONCLUSIVE and "noise" in finding.detail
    assert check.kind == claims.CONSISTENCY
    md = claims.to_markdown([finding, check])
    assert md.index("A beats B") < md.index("Consistency checks") < md.index("Table 7.1")
    with pytest.raises(ValueError, match="kind"):
        Claim("x", "§1", lambda: True, kind="fact")
    with pytest.raises(TypeError, match="kind"):
        Claim("x", "§1", lambda: True)  # every claim states its kind


def test_mean_interval_respects_the_range():
    m, lo, hi = intervals.mean_interval([0.01, 0.5, 0.02], low=0.0)
    assert lo == 0.0 and hi > m  # the t-interval would reach below 0
    m, lo, hi = intervals.mean_interval([99.0, 100.0, 100.0], low=0.0, high=100.0)
    assert hi == 100.0 and lo < m
    assert np.isnan(intervals.mean_interval([0.3])[1])  # one seed: no interval
    with pytest.raises(ValueError, match="leave the range"):  # a wrong range, not clipped
        intervals.mean_interval([2.8, 2.8, 14.0], low=0.0, high=1.0)


def test_wilson_interval_stays_in_zero_one():
    p, lo, hi = intervals.proportion_interval(0, 30)
    assert p == 0.0 and lo == 0.0 and 0.05 < hi < 0.15
    p, lo, hi = intervals.proportion_interval(30, 30)
    assert hi == 1.0 and 0.85 < lo < 0.95
    with pytest.raises(ValueError):
        intervals.proportion_interval(31, 30)


def test_newcombe_difference_interval_matches_his_worked_example():
    # Newcombe (1998), Stat. Med. 17:873, example (a): 56/70 vs 48/80 → 0.0524 to 0.3339
    d, lo, hi = intervals.proportion_difference_interval(56, 70, 48, 80)
    assert d == pytest.approx(0.2) and lo == pytest.approx(0.0524, abs=5e-4)
    assert hi == pytest.approx(0.3339, abs=5e-4)
    d, lo, hi = intervals.proportion_difference_interval(10, 10, 0, 10)
    assert d == 1.0 and hi == pytest.approx(1.0) and 0.5 < lo < 1.0  # never beyond ±1
    assert np.isnan(intervals.proportion_difference_interval(1, 0, 1, 3)[0])


def test_iqm_ignores_the_tails_and_the_bootstrap_needs_two_seeds():
    assert intervals.iqm([0, 1, 1, 1, 1, 1, 1, 100]) == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    episodes = pd.DataFrame({"seed": np.repeat([0, 1, 2], 20),
                             "return": rng.normal(10, 1, 60)})
    s = intervals.rl_summary(episodes)
    row = s.iloc[0]
    assert row["iqm_ci95_low"] < row["iqm"] < row["iqm_ci95_high"]
    assert row["seeds"] == 3 and row["episodes"] == 60
    one = intervals.rl_summary(episodes[episodes["seed"] == 0])
    assert np.isnan(one.iloc[0]["iqm_ci95_low"])
    assert intervals.rl_summary(episodes, by=["seed"])["seeds"].tolist() == [1, 1, 1]


def test_tables_keep_every_interval_inside_its_quantitys_range():
    from thesis_lib.workbook import tables

    assert tables.value_range("test_accuracy_pct") == (0.0, 100.0)
    assert tables.value_range("success") == (0.0, 1.0)
    assert tables.value_range("mae_k1") == (0.0, None)
    assert tables.value_range("avg_return") == (None, None)
    # Eq. 7.6's score is out of 100, though its name holds "success" (a share of episodes)
    assert tables.value_range("weighted_success_efficiency") == (0.0, 100.0)
    results = pd.DataFrame({"model": "m", "seed": [0, 1, 2], "val_loss": [0.01, 0.5, 0.02],
                            "success_rate_pct": [99.0, 100.0, 100.0],
                            "avg_return": [-50.0, 10.0, 40.0]})
    s = tables.summarize_seeds(results, by=["model"],
                               metrics=["val_loss", "success_rate_pct", "avg_return"])
    s = s.set_index("metric")
    assert s.loc["val_loss", "ci95_low"] == 0.0  # the plain t-interval reaches below 0
    assert s.loc["success_rate_pct", "ci95_high"] == 100.0
    assert s.loc["avg_return", "ci95_low"] < -50.0  # a return has no range: not clipped


def test_at_least_as_good_allows_ties_and_fails_on_a_rival_ahead():
    perfect = [100.0, 100.0, 100.0]
    groups = {"adaptive": perfect, "fixed": [40.0, 50.0, 45.0], "SAC": perfect}
    assert evidence.at_least_as_good(groups, "adaptive").verdict == evidence.HOLDS
    assert evidence.at_least_as_good(groups, "fixed").verdict == evidence.FAILS
    noisy = {"adaptive": [90.0, 100.0, 80.0], "SAC": [100.0, 90.0, 95.0]}
    assert evidence.at_least_as_good(noisy, "adaptive").verdict == evidence.INCONCLUSIVE


def test_all_of_needs_every_part():
    h, f, i = (evidence.Outcome(v, v) for v in (evidence.HOLDS, evidence.FAILS,
                                                  evidence.INCONCLUSIVE))
    assert evidence.all_of([h, h]).verdict == evidence.HOLDS
    assert evidence.all_of([h, i]).verdict == evidence.INCONCLUSIVE
    assert evidence.all_of([i, f, h]).verdict == evidence.FAILS


def test_higher_share_needs_the_wilson_intervals_apart():
    assert evidence.higher_share(45, 50, 5, 50).verdict == evidence.HOLDS
    assert evidence.higher_share(5, 50, 45, 50).verdict == evidence.FAILS
    assert evidence.higher_share(1, 30, 0, 30).verdict == evidence.INCONCLUSIVE  # 3 % vs 0 %


def test_paired_ratios_within_a_margin():
    assert evidence.equivalent_ratios([1.01, 0.99, 1.02, 1.0], margin=0.1).verdict == \
        evidence.HOLDS
    assert evidence.equivalent_ratios([1.7, 1.8, 1.75], margin=0.1).verdict == evidence.FAILS
    assert evidence.equivalent_ratios([0.8, 1.3, 1.05], margin=0.1).verdict == \
        evidence.INCONCLUSIVE
    assert evidence.equivalent_ratios([1.0], margin=0.1).verdict == evidence.INCONCLUSIVE


def test_best_at_every_k_and_ordered_timings():
    rows = pd.DataFrame([{"model": m, "seed": s, "k": k, "mae": base + 0.01 * s + k}
                         for k in (1, 3) for s in range(3)
                         for m, base in (("CGLSTM", 0.1), ("GRU", 0.5))])
    assert evidence.best_at_every(rows, "CGLSTM", over="k", by="model", value="mae",
                                  lower=True).verdict == evidence.HOLDS
    assert evidence.best_at_every(rows, "GRU", over="k", by="model", value="mae",
                                  lower=True).verdict == evidence.FAILS
    t = {"GRU": 1.0, "LSTM": 1.05, "CGLSTM": 2.0, "Transformer": 5.0}
    ranks = [["GRU", "LSTM"], ["CGLSTM"], ["Transformer"]]
    assert evidence.ordered(t, ranks).verdict == evidence.HOLDS
    assert evidence.ordered({**t, "CGLSTM": 0.5}, ranks).verdict == evidence.FAILS
    assert evidence.ordered({**t, "CGLSTM": 1.1}, ranks).verdict == evidence.INCONCLUSIVE


def test_holm_adjusted_p_values_agree_with_the_step_down():
    p = [0.01, 0.04, 0.03, float("nan")]
    adj = evidence.holm_adjusted(p)
    assert adj[:3] == pytest.approx([0.03, 0.06, 0.06]) and np.isnan(adj[3])
    assert [a <= 0.05 for a in adj[:3]] == evidence.holm(p[:3])
