"""The Table 6.1 findings (§6 introduction, §6.2 Eq. 6.5–6.8) hold and fail on constructed
parameter counts and future-leak curves, as the notebook's verdict cell reads them."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from thesis_lib.experiments.ch6_parameters import findings as parameters
from thesis_lib.statistics.claims import Claim, evaluate
from thesis_lib.statistics.evidence import FAILS, HOLDS


def verdict(result) -> str:
    """The verdict a notebook's claim gives on ``result`` (a bool or an Outcome)."""
    claim = Claim("c", "§", lambda: result, min_budget="smoke", kind="finding")
    return evaluate([claim], "smoke")[0].verdict


# ----- Table 6.1 -------------------------------------------------------------------------
TABLE_6_1 = {"CGLSTM": 118_794, "GRU": 61_962, "LSTM": 82_186, "RAU": 105_866,
             "Encoder Transformer": 601_638}


def test_the_parameter_saving_is_cglstm_against_the_transformer():
    assert parameters.parameter_saving_pct(TABLE_6_1) == pytest.approx(80.255, abs=1e-3)
    assert parameters.parameter_saving_pct(pd.Series(TABLE_6_1)) == pytest.approx(80.255,
                                                                                 abs=1e-3)


def test_about_80_percent_fewer_parameters_holds_within_one_point():
    assert verdict(parameters.fewer_parameters_than_the_transformer(TABLE_6_1, 80)) == HOLDS
    assert verdict(parameters.fewer_parameters_than_the_transformer(TABLE_6_1, 81.2)) == HOLDS


def test_about_80_percent_fewer_parameters_fails_beyond_one_point():
    assert verdict(parameters.fewer_parameters_than_the_transformer(TABLE_6_1, 70)) == FAILS
    bigger = {**TABLE_6_1, "CGLSTM": 300_000}  # 50 % fewer
    assert verdict(parameters.fewer_parameters_than_the_transformer(bigger, 80)) == FAILS


def test_a_layer_whose_earlier_outputs_never_move_is_a_recurrent_cell():
    leaks = {"CGLSTM (published)": np.array([0.0, 0.0, 0.0, 0.7]),
             "CGLSTM (cell)": np.array([0.0, 0.0, 0.0, 0.4])}
    assert parameters.earliest_leak(leaks["CGLSTM (published)"]) == 0
    assert verdict(parameters.recurrent_cell(leaks)) == HOLDS


def test_a_layer_whose_earlier_outputs_move_is_no_recurrent_cell():
    leaks = {"CGLSTM (published)": np.array([1e-3, 2e-3, 0.0, 0.7]),
             "CGLSTM (cell)": np.array([0.0, 0.0, 0.0, 0.4])}
    assert parameters.earliest_leak(leaks["CGLSTM (published)"]) == pytest.approx(2e-3)
    assert verdict(parameters.recurrent_cell(leaks)) == FAILS
    assert verdict(parameters.recurrent_cell(leaks, "CGLSTM (cell)")) == HOLDS


def test_the_saving_on_counts_pinned_to_table_6_1_is_a_consistency_check():
    table = pd.DataFrame({"model": list(TABLE_6_1), "ours": list(TABLE_6_1.values()),
                          "delta": 0.0})
    leaks = {"CGLSTM (published)": np.zeros(28), "CGLSTM (cell)": np.zeros(28)}
    claims = parameters.table_6_1_claims(table, table, leaks, 80.3)
    assert [c.kind for c in claims] == ["consistency", "consistency", "finding"]
    assert "fewer parameters" in claims[0].text
