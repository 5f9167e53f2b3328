"""§7.3.4's findings (:mod:`thesis_lib.experiments.ch7_dreamer_cell.findings`: DreamerV3's RSSM
cell): each check holds, fails and is inconclusive on small constructed results."""

from __future__ import annotations

import pandas as pd
import pytest
from constructed import spread, tidy

from thesis_lib.experiments.ch7_dreamer_cell import CELLS
from thesis_lib.experiments.ch7_dreamer_cell import findings as DC
from thesis_lib.statistics.claims import NOT_COMPARABLE, evaluate
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE
from thesis_lib.workbook import thesis


def cells(test_return: dict, mse: dict | None = None) -> pd.DataFrame:
    named = {CELLS[c]: v for c, v in test_return.items()}
    mse = {CELLS[c]: v for c, v in (mse or {c: [1.0] * len(v)
                                             for c, v in test_return.items()}).items()}
    return tidy("model", named, "test_return", open_loop_mse_mean=mse)


def test_predicts_better_open_loop():
    ret = {"gru": [100.0] * 3, "cglstm": [100.0] * 3}
    better = cells(ret, {"gru": spread(0.5), "cglstm": spread(0.1)})
    outcome = DC.predicts_better_open_loop(better)
    assert outcome.verdict == HOLDS and outcome.detail.startswith("CGLSTM")
    worse = cells(ret, {"gru": spread(0.1), "cglstm": spread(0.5)})
    assert DC.predicts_better_open_loop(worse).verdict == FAILS
    one = cells({"gru": [100.0], "cglstm": [100.0]}, {"gru": [0.5], "cglstm": [0.1]})
    assert DC.predicts_better_open_loop(one).verdict == INCONCLUSIVE


def test_reward_gain_about_5_percent_pairs_the_seeds():
    near = cells({"gru": [100.0, 200.0, 300.0], "cglstm": [105.0, 210.0, 315.0]})
    assert DC.reward_gain_about(near, 5.0).verdict == HOLDS
    far = cells({"gru": [100.0, 200.0, 300.0], "cglstm": [150.0, 302.0, 450.0]})
    assert DC.reward_gain_about(far, 5.0).verdict == FAILS
    edge = cells({"gru": [100.0, 100.0, 100.0], "cglstm": [106.0, 107.5, 109.0]})
    assert DC.reward_gain_about(edge, 5.0).verdict == INCONCLUSIVE  # across the band's end
    one = cells({"gru": [100.0], "cglstm": [105.0]})
    assert DC.reward_gain_about(one, 5.0).verdict == INCONCLUSIVE


def test_the_band_of_about_5_percent_excludes_no_gain():
    assert DC.gain_band(5.0) == (2.5, 7.5)
    level = cells({"gru": [100.0, 200.0, 300.0], "cglstm": [100.0, 200.0, 300.0]})
    assert DC.reward_gain_about(level, 5.0).verdict == FAILS  # 0 % is not "about 5 % more"


def test_the_pure_gain_pairs_seeds_and_refuses_a_return_at_or_below_zero():
    gru = pd.Series({0: 100.0, 1: 200.0, 2: 300.0, 7: 50.0})  # seed 7: GRU only, left out
    cg = {0: 105.0, 1: 210.0, 2: 315.0}
    assert DC.dreamer_reward_gain_about(gru, cg, 5.0).verdict == HOLDS
    assert DC.dreamer_reward_gain_about(gru, {0: 150.0, 1: 300.0, 2: 450.0}, 5.0
                                        ).verdict == FAILS
    assert DC.dreamer_reward_gain_about({0: 100.0}, {0: 105.0}, 5.0).verdict == INCONCLUSIVE
    below = DC.dreamer_reward_gain_about({0: -20.0, 1: 100.0}, {0: 10.0, 1: 105.0}, 5.0)
    assert below.verdict == INCONCLUSIVE and "≤ 0" in below.detail


def test_the_thesis_own_dreamer_rows_do_not_give_about_5_percent():
    t73, t75 = thesis.load("table_7_3"), thesis.load("table_7_5")
    assert DC.thesis_reward_gain_pct(t73) == pytest.approx(-12.5, abs=0.05)
    assert DC.thesis_reward_gain_pct(t75) == pytest.approx(54.0)
    assert not DC.thesis_gain_is_about(t73, 5.0) and not DC.thesis_gain_is_about(t75, 5.0)
    near = t75.assign(avg_return=t75["avg_return"].where(t75["model"] != "DreamerV3 + CGLSTM",
                                                         0.525))
    assert DC.thesis_gain_is_about(near, 5.0)  # +5 % holds


def _claims(test_return: dict, env_id: str = "CartPole-v1"):
    per_seed = cells(test_return)
    table = pd.DataFrame({"final_training_return": [400.0, 400.0]},
                         index=[CELLS["gru"], CELLS["cglstm"]])
    return DC.sec_7_3_4_claims(per_seed, table, 20.0, 5.0, steps=8000, env_id=env_id,
                               thesis_tables={"Table 7.3": thesis.load("table_7_3"),
                                              "Table 7.5": thesis.load("table_7_5")})


def test_a_return_at_the_cap_is_not_comparable_and_says_so():
    capped = evaluate(_claims({"gru": [479.1, 470.0], "cglstm": [500.0, 490.0]}), "small")
    gain = next(v for v in capped if "more test reward" in v.claim)
    assert gain.claim.startswith("On CartPole-v1,")
    assert gain.verdict == NOT_COMPARABLE and gain.why_not == "gate"
    assert "at the cap: DreamerV3 + CGLSTM seed 0 (500)" in gain.gate
    free = evaluate(_claims({"gru": [100.0, 200.0], "cglstm": [105.0, 210.0]}), "small")
    assert next(v for v in free if "more test reward" in v.claim).verdict == HOLDS
    thesis_rows = [v for v in free if v.kind == "consistency"]
    assert [(v.verdict, v.detail) for v in thesis_rows] == [
        (FAILS, "Table 7.3 gives -12.5 %"), (FAILS, "Table 7.5 gives +54.0 %")]
    elsewhere = evaluate(_claims({"gru": [500.0, 510.0], "cglstm": [525.0, 535.5]},
                                 "LunarLander-v3"), "small")
    assert next(v for v in elsewhere if "more test reward" in v.claim).verdict == HOLDS
