"""The chapter-6 sequence claims (Tables 6.1, 6.7, 6.8 and 6.9) as named checks: each one
holds, fails and, where its statistics allow it, is inconclusive on constructed results."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from thesis_lib.experiments import ch6_parameters as parameters
from thesis_lib.workbook.claims import Claim, evaluate
from thesis_lib.workbook.evidence import FAILS, HOLDS

THREE = (-1.0, 0.0, 1.0)  # a seed's offset from the mean, in units of the spread


def verdict(result) -> str:
    """The verdict a notebook's claim gives on ``result`` (a bool or an Outcome)."""
    claim = Claim("c", "§", lambda: result, min_budget="smoke", kind="finding")
    return evaluate([claim], "smoke")[0].verdict


def spread(mean: float, sd: float, offsets=THREE) -> list[float]:
    return [mean + sd * o for o in offsets]


def seed_rows(values: dict[str, list[float]], column: str, **fixed) -> pd.DataFrame:
    """One row per model and seed: ``values`` maps a model to its per-seed ``column``."""
    return pd.DataFrame([{**fixed, "model": m, "seed": s, column: v}
                         for m, vs in values.items() for s, v in enumerate(vs)])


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
