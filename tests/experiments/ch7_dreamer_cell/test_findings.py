"""§7.3.4's findings (:mod:`thesis_lib.experiments.ch7_dreamer_cell.findings`: DreamerV3's RSSM
cell): each check holds, fails and is inconclusive on small constructed results."""

from __future__ import annotations

import pandas as pd
from constructed import spread, tidy

from thesis_lib.experiments.ch7_dreamer_cell import CELLS
from thesis_lib.experiments.ch7_dreamer_cell import findings as DC
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE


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
    edge = cells({"gru": [100.0, 100.0, 100.0], "cglstm": [110.0, 111.0, 112.0]})
    assert DC.reward_gain_about(edge, 5.0).verdict == INCONCLUSIVE  # across the band's end
    one = cells({"gru": [100.0], "cglstm": [105.0]})
    assert DC.reward_gain_about(one, 5.0).verdict == INCONCLUSIVE
