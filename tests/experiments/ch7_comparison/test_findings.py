"""The claims of Tables 7.3–7.6: each check holds, fails and is inconclusive on constructed
results (per-seed rows, test episodes, training curves)."""

from __future__ import annotations

import pandas as pd

from thesis_lib.experiments.ch7_comparison import findings as K
from thesis_lib.experiments.ch7_comparison import findings_entropy as entropy
from thesis_lib.statistics import evidence
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE

SAC, PPO = "SAC", "PPO"


def per_seed(values: dict[str, list[float]], column: str = "avg_return") -> pd.DataFrame:
    """Per-seed rows with ``column`` (and the other Table columns set to the same value)."""
    rows = [{"model": m, "seed": s, "avg_return": v, "success_rate_pct": v,
             "avg_inference_time_ms": v} for m, vs in values.items() for s, v in enumerate(vs)]
    return pd.DataFrame(rows)


HIGH, LOW, NOISY = [10.0, 10.5, 11.0], [1.0, 1.5, 2.0], [0.0, 12.0, 6.0]


def test_highest_return_and_adaptive_against_fixed():
    assert K.highest_return(per_seed({K.ADAPTIVE: HIGH, SAC: LOW, K.FIXED: LOW})).verdict == HOLDS
    assert K.highest_return(per_seed({K.ADAPTIVE: LOW, SAC: HIGH})).verdict == FAILS
    assert K.highest_return(per_seed({K.ADAPTIVE: NOISY, SAC: [5.0, 6.0, 7.0]})
                            ).verdict == INCONCLUSIVE
    assert K.highest_return(per_seed({SAC: HIGH})).detail.startswith("not run")
    assert K.adaptive_beats_fixed_on_return(per_seed({K.ADAPTIVE: HIGH, K.FIXED: LOW})
                                            ).verdict == HOLDS
    assert K.adaptive_beats_fixed_on_return(per_seed({K.ADAPTIVE: LOW, K.FIXED: HIGH})
                                            ).verdict == FAILS
    absent = K.adaptive_beats_fixed_on_return(per_seed({K.ADAPTIVE: HIGH}))
    assert absent.verdict == INCONCLUSIVE and K.FIXED in absent.detail


def test_adaptive_against_plain_sac():
    assert K.adaptive_beats_sac_on_return(per_seed({K.ADAPTIVE: HIGH, SAC: LOW})
                                          ).verdict == HOLDS
    assert K.adaptive_beats_sac_on_return(per_seed({K.ADAPTIVE: LOW, SAC: HIGH})
                                          ).verdict == FAILS
    assert K.adaptive_beats_sac_on_return(per_seed({K.ADAPTIVE: NOISY, SAC: [5.0, 6.0, 7.0]})
                                          ).verdict == INCONCLUSIVE
    assert K.adaptive_beats_sac_on_return(per_seed({K.ADAPTIVE: HIGH})).detail == "not run: SAC"


def clean_episodes(landed: dict[int, int], n: int = 20, model: str = SAC) -> pd.DataFrame:
    """``n`` test episodes per seed, ``landed[seed]`` of them successful."""
    return pd.DataFrame([{"model": model, "train_seed": s, "episode": i, "success": i < k}
                         for s, k in landed.items() for i in range(n)])


def test_the_gate_needs_plain_sac_to_have_learned_on_every_seed():
    ok, shown = K.learned_every_seed(clean_episodes({0: 20, 1: 12}))
    assert ok and "seed 0: 100 % of 20, seed 1: 60 % of 20" in shown
    ok, shown = K.learned_every_seed(clean_episodes({0: 20, 1: 9}))  # one seed below half
    assert not ok and "seed 1: 45 %" in shown
    assert not K.learned_every_seed(clean_episodes({0: 10}, n=10))[0]  # too few episodes
    assert not K.learned_every_seed(clean_episodes({0: 20}, model=PPO))[0]  # SAC not run
    assert not K.learned_every_seed(pd.DataFrame())[0]


def test_success_claims():
    rows = per_seed({K.ADAPTIVE: HIGH, SAC: LOW, PPO: LOW, K.FIXED: LOW, K.GRU: HIGH})
    assert K.adaptive_most_successful(rows).verdict == HOLDS  # DreamerV3 is not a rival
    assert K.adaptive_most_successful(per_seed({K.ADAPTIVE: LOW, K.FIXED: HIGH})
                                      ).verdict == FAILS
    assert K.succeeds_at_least_as_often(rows, K.ADAPTIVE).verdict == INCONCLUSIVE  # GRU ties
    assert K.succeeds_at_least_as_often(per_seed({K.ADAPTIVE: HIGH, SAC: LOW}), K.ADAPTIVE
                                        ).verdict == HOLDS
    assert K.succeeds_at_least_as_often(per_seed({K.ADAPTIVE: LOW, SAC: HIGH}), K.ADAPTIVE
                                        ).verdict == FAILS
    pair = per_seed({K.CGLSTM: LOW, K.GRU: HIGH, SAC: HIGH})
    assert K.succeeds_at_least_as_often(pair, K.CGLSTM, [K.GRU]).verdict == FAILS
    assert K.succeeds_at_least_as_often(per_seed({K.CGLSTM: HIGH}), K.CGLSTM, [K.GRU]
                                        ).detail == f"not run: {K.GRU}"
    dreamers = per_seed({K.GRU: HIGH, K.CGLSTM: [9.5, 10.0, 10.5], SAC: LOW, K.ADAPTIVE: LOW})
    assert K.dreamers_most_successful(dreamers).verdict == HOLDS
    dreamers = per_seed({K.GRU: HIGH, K.CGLSTM: LOW, SAC: HIGH})
    assert K.dreamers_most_successful(dreamers).verdict == FAILS


def test_final_returns_and_the_dreamers_training_ends():
    curve = lambda *r: pd.DataFrame({"step": range(len(r)), "return": r})  # noqa: E731
    curves = {("dreamer_gru", 0): curve(0, 10, 12), ("dreamer_gru", 1): curve(0, 11, 11),
              ("sac", 0): curve(5, 1, 1), ("sac", 1): curve(5, 2, 0)}
    final = K.final_returns(curves, smooth=2)
    assert final == {K.GRU: [11.0, 11.0], "SAC": [1.0, 1.0]}
    final[K.CGLSTM] = [10.5, 11.5]
    assert K.dreamers_end_above_baselines(final).verdict == HOLDS
    behind = {K.GRU: [11.0, 11.2, 10.8], K.CGLSTM: [0.0, 0.2, 0.1], "SAC": [5.0, 5.2, 4.9]}
    assert K.dreamers_end_above_baselines(behind).verdict == FAILS
    assert K.dreamers_end_above_baselines({K.GRU: [1.0, 2.0]}).verdict == INCONCLUSIVE


def test_inference_cost_is_one_sided_at_most_about_two_percent():
    def rows(adaptive, fixed):
        return per_seed({K.ADAPTIVE: adaptive, K.FIXED: fixed})

    check = K.inference_cost_at_most_about
    assert check(rows([1.02, 1.021, 1.019], [1.0] * 3), 2).verdict == HOLDS
    assert check(rows([0.9, 0.91, 0.89], [1.0] * 3), 2).verdict == HOLDS  # cheaper: holds
    assert check(rows([1.5, 1.52, 1.49], [1.0] * 3), 2).verdict == FAILS
    wide = check(rows([0.8, 1.3, 1.05], [1.0] * 3), 2)
    assert wide.verdict == INCONCLUSIVE  # could be 0.7, could be 1.3
    assert check(rows([1.0], [1.0]), 2).verdict == INCONCLUSIVE  # one seed: no interval
    assert K.inference_ratio(rows([2.0, 3.0], [1.0, 2.0])).tolist() == [2.0, 1.5]
    assert check(per_seed({K.ADAPTIVE: [1.0]}), 2).detail == f"not run: {K.ADAPTIVE}, {K.FIXED}"


def test_the_thesis_own_inference_ratios_hold_at_most_about_two_percent():
    """Tables 7.4 and 7.6: adaptive 7.6639 / fixed 8.5650 ms and 1.51 / 1.64 ms; a table
    cell has no spread, so it is its own interval."""
    from thesis_lib.workbook import thesis

    for table in ("table_7_4", "table_7_6"):
        ms = thesis.load(table).set_index("model")["avg_inference_time_ms"]
        ratio = ms[K.ADAPTIVE] / ms[K.FIXED]
        assert evidence.at_most(ratio, ratio, ratio, entropy.cost_bound(2)).verdict == HOLDS
        assert ratio < 0.93, table  # 0.895 and 0.921: far from "about 2 % more"


def test_the_dreamer_reward_gain_is_tested_on_the_comparisons_own_runs():
    """The abstract's "about 5 % more reward" on LunarLander / LiteSocNavGym (the thesis'
    own Tables 7.3/7.5 give -12.5 % and +54 %, which fail it)."""
    import pandas as pd

    def verdict(gru, cglstm):
        rows = per_seed({K.GRU: gru, K.CGLSTM: cglstm, SAC: [1.0, 1.0, 1.0]})
        episodes = pd.DataFrame({"model": SAC, "train_seed": 0, "success": [True] * 20})
        claims = K.tables_7_3_7_4_claims(rows, episodes, pd.DataFrame(), {}, 2, 15,
                                         dreamer_gain_pct=5)
        claim = next(c for c in claims if "more average test return" in c.text)
        return claim.check().verdict

    assert verdict([100.0, 110.0, 90.0], [105.0, 115.5, 94.5]) == HOLDS  # +5 % each seed
    assert verdict([100.0, 110.0, 90.0], [87.5, 96.3, 78.8]) == FAILS  # Table 7.3's -12.5 %
    assert verdict([100.0, 110.0, 90.0], [100.0, 130.0, 80.0]) == INCONCLUSIVE


def test_a_claim_on_models_not_run_says_which():
    from thesis_lib.statistics.claims import NOT_COMPARABLE, evaluate

    rows = per_seed({SAC: HIGH, K.ADAPTIVE: HIGH})
    episodes = pd.DataFrame({"model": SAC, "train_seed": 0, "success": [True] * 20})
    verdicts = evaluate(K.tables_7_3_7_4_claims(rows, episodes, pd.DataFrame(), {}, 2, 15,
                                                dreamer_gain_pct=5), "medium")
    fixed = next(v for v in verdicts if "beats the fixed horizon" in v.claim)
    assert fixed.verdict == NOT_COMPARABLE and fixed.not_run == (K.FIXED,)
    dreamer = next(v for v in verdicts if "more average test return" in v.claim)
    assert set(dreamer.not_run) == {K.GRU, K.CGLSTM}
    sac = next(v for v in verdicts if "beats plain SAC" in v.claim)
    assert sac.not_run == () and sac.verdict != NOT_COMPARABLE
