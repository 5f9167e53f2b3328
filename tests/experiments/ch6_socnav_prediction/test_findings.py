"""The SocNavGym prediction findings (Table 6.9 and Fig 6.14, §6.4.9) hold, fail and, where
the seeds allow it, are inconclusive on constructed results; the extra rows never count."""

from __future__ import annotations

import numpy as np
import pandas as pd
from constructed import THREE, seed_rows
from constructed import spread_sd as spread

from thesis_lib.experiments.ch6_socnav_prediction import findings as socnav_claims
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE
from thesis_lib.workbook import thesis

# ----- Table 6.9 and Fig 6.14 ----------------------------------------------------------
KS = (1, 3, 5, 10)
EXTRAS = ("CGLSTM (causal cell)", "no change (persistence)")


def per_k(column: str, means: dict[str, float], sd: float = 1e-3, seeds: int = 3,
          at_k10: dict[str, float] | None = None) -> pd.DataFrame:
    """Rows per model, seed and k: ``means`` at every k (``at_k10`` overrides k = 10)."""
    parts = []
    for k in KS:
        at = {**means, **(at_k10 or {})} if k == 10 else means
        parts.append(seed_rows({m: spread(v, sd, THREE[:seeds]) for m, v in at.items()},
                               column, k=k))
    return pd.concat(parts, ignore_index=True)


MAE = {"Vanilla LSTM": 0.040, "GRU": 0.035, "Encoder Transformer": 0.030, "CGLSTM": 0.020,
       "CGLSTM (causal cell)": 0.010, "no change (persistence)": 0.050}
IOU = {"Vanilla LSTM": 0.40, "GRU": 0.50, "Encoder Transformer": 0.60, "CGLSTM": 0.70,
       "CGLSTM (causal cell)": 0.90, "no change (persistence)": 0.20}


def test_the_four_models_are_table_6_9s_where_they_were_run():
    assert socnav_claims.four_models(per_k("mae", MAE)) == list(socnav_claims.FOUR)
    no_gru = per_k("mae", {m: v for m, v in MAE.items() if m != "GRU"})
    assert socnav_claims.four_models(no_gru) == ["Vanilla LSTM", "Encoder Transformer",
                                                 "CGLSTM"]


def test_lowest_mae_at_every_k_holds_among_the_four_only():
    # the causal cell (an extra row) is lower still: it is not one of the thesis' models
    outcome = socnav_claims.lowest_mae_at_every_k(per_k("mae", MAE))
    assert outcome.verdict == HOLDS
    assert "k=10: holds" in outcome.detail


def test_lowest_mae_at_every_k_fails_when_beaten_at_one_k():
    errors = per_k("mae", MAE, at_k10={"GRU": 0.010})
    outcome = socnav_claims.lowest_mae_at_every_k(errors)
    assert outcome.verdict == FAILS
    assert "k=1: holds" in outcome.detail and "k=10: fails" in outcome.detail


def test_lowest_mae_at_every_k_is_inconclusive_with_one_seed_or_without_cglstm():
    assert socnav_claims.lowest_mae_at_every_k(
        per_k("mae", MAE, seeds=1)).verdict == INCONCLUSIVE
    no_cglstm = socnav_claims.lowest_mae_at_every_k(
        per_k("mae", {m: v for m, v in MAE.items() if m != "CGLSTM"}))
    assert no_cglstm.verdict == INCONCLUSIVE
    assert no_cglstm.detail == "a model the claim names was not run"
    alone = socnav_claims.lowest_mae_at_every_k(per_k("mae", {"CGLSTM": 0.02}))
    assert alone.verdict == INCONCLUSIVE  # no rival among the four


def times(seconds: dict[str, list[float]]) -> pd.DataFrame:
    return seed_rows(seconds, "prediction_time_s")


THESIS_TIMES = {"Vanilla LSTM": 1.37e-3, "GRU": 1.26e-3, "Encoder Transformer": 27.93e-3,
                "CGLSTM": 7.38e-3, "CGLSTM (causal cell)": 0.5e-3}


def test_the_fastest_predictor_holds_when_gru_is_separated_below_the_other_three():
    rows = times({m: spread(v, 0.01e-3) for m, v in THESIS_TIMES.items()})
    assert socnav_claims.fastest_predictor(rows).verdict == HOLDS  # the cell is left out


def test_the_fastest_predictor_fails_when_a_rival_is_separated_below_gru():
    rows = times({m: spread(v, 0.01e-3) for m, v in {**THESIS_TIMES, "CGLSTM": 1e-3}.items()})
    outcome = socnav_claims.fastest_predictor(rows)
    assert outcome.verdict == FAILS
    assert "CGLSTM separated ahead of GRU" in outcome.detail


def test_the_fastest_predictor_is_inconclusive_with_one_seed_or_without_gru():
    one = times({m: [v] for m, v in THESIS_TIMES.items()})
    assert socnav_claims.fastest_predictor(one).verdict == INCONCLUSIVE
    no_gru = times({m: spread(v, 0.01e-3) for m, v in THESIS_TIMES.items() if m != "GRU"})
    assert socnav_claims.fastest_predictor(no_gru).verdict == INCONCLUSIVE


def test_the_time_ratio_pairs_cglstm_and_gru_by_seed():
    rows = times({"GRU": [1.0, 2.0, 4.0], "CGLSTM": [1.5, 2.0, 2.0]}).iloc[::-1]
    np.testing.assert_allclose(socnav_claims.time_ratios(rows).sort_index(), [1.5, 1.0, 0.5])
    assert socnav_claims.time_ratios(times({"GRU": [1.0], "Vanilla LSTM": [1.0]})).empty


def test_about_two_percent_above_gru_holds_when_the_ratio_is_near_1_02():
    rows = times({"GRU": [1.00e-3, 1.01e-3, 0.99e-3], "CGLSTM": [1.02e-3, 1.03e-3, 1.01e-3]})
    assert socnav_claims.prediction_time_about(rows, 2.0).verdict == HOLDS


def test_about_two_percent_above_gru_fails_at_the_tables_six_times():
    rows = times({"GRU": spread(1.26e-3, 0.01e-3), "CGLSTM": spread(7.38e-3, 0.01e-3)})
    outcome = socnav_claims.prediction_time_about(rows, 2.0)
    assert outcome.verdict == FAILS
    assert "band 0.97–1.07" in outcome.detail


def test_about_two_percent_above_gru_is_inconclusive_with_one_seed_or_at_the_bands_edge():
    one = times({"GRU": [1.0e-3], "CGLSTM": [1.02e-3]})
    assert socnav_claims.prediction_time_about(one, 2.0).verdict == INCONCLUSIVE
    # ratios 1.06, 1.075, 1.09: the interval misses 1.02 but reaches into the band
    edge = times({"GRU": [1.0e-3] * 3, "CGLSTM": [1.06e-3, 1.075e-3, 1.09e-3]})
    assert socnav_claims.prediction_time_about(edge, 2.0).verdict == INCONCLUSIVE
    wide = times({"GRU": [1.0e-3] * 3, "CGLSTM": [1.0e-3, 1.1e-3, 1.25e-3]})
    # covers 1.02 but reaches far beyond the band: too wide to call it "about 2 %"
    assert socnav_claims.prediction_time_about(wide, 2.0).verdict == INCONCLUSIVE
    no_gru = times({"CGLSTM": [1.0e-3, 1.1e-3]})
    assert socnav_claims.prediction_time_about(no_gru, 2.0).verdict == INCONCLUSIVE


def test_highest_overlap_at_every_k_holds_fails_and_is_inconclusive():
    assert socnav_claims.highest_overlap_at_every_k(per_k("iou", IOU)).verdict == HOLDS
    beaten = per_k("iou", IOU, at_k10={"Encoder Transformer": 0.80})
    assert socnav_claims.highest_overlap_at_every_k(beaten).verdict == FAILS
    assert socnav_claims.highest_overlap_at_every_k(
        per_k("iou", IOU, seeds=1)).verdict == INCONCLUSIVE


def test_lowest_overlap_at_every_k_holds_fails_and_is_inconclusive():
    assert socnav_claims.lowest_overlap_at_every_k(per_k("iou", IOU)).verdict == HOLDS
    beaten = per_k("iou", IOU, at_k10={"GRU": 0.30})
    assert socnav_claims.lowest_overlap_at_every_k(beaten).verdict == FAILS
    no_lstm = per_k("iou", {m: v for m, v in IOU.items() if m != "Vanilla LSTM"})
    assert socnav_claims.lowest_overlap_at_every_k(no_lstm).verdict == INCONCLUSIVE
    assert socnav_claims.lowest_overlap_at_every_k(
        per_k("iou", IOU, sd=0.2)).verdict == INCONCLUSIVE


def test_the_extra_rows_never_enter_a_claim():
    # the persistence row has one seed and the causal cell beats everything: neither counts
    errors = per_k("mae", MAE)
    assert set(EXTRAS) <= set(errors["model"])
    assert socnav_claims.lowest_mae_at_every_k(errors).verdict == HOLDS
    assert socnav_claims.highest_overlap_at_every_k(per_k("iou", IOU)).verdict == HOLDS


# ----- the headline's "up to x % lower MAE", on Table 6.9's models --------------------------
def test_mae_reduction_up_to_holds_fails_and_is_inconclusive():
    half = {**MAE, "Vanilla LSTM": 0.040, "GRU": 0.040, "CGLSTM": 0.020}  # 50 % at every k
    assert socnav_claims.mae_reduction_up_to(per_k("mae", half), 50.0).verdict == HOLDS
    assert socnav_claims.mae_reduction_up_to(per_k("mae", half), 30.0).verdict == FAILS
    noisy = per_k("mae", half, sd=6e-3)
    assert socnav_claims.mae_reduction_up_to(noisy, 50.0).verdict == INCONCLUSIVE
    assert socnav_claims.mae_reduction_up_to(per_k("mae", half, seeds=1), 50.0
                                             ).verdict == INCONCLUSIVE
    # the largest reduction decides: 50 % at k = 10 against 20 % elsewhere
    mostly = per_k("mae", {**half, "CGLSTM": 0.032}, at_k10={"CGLSTM": 0.020})
    outcome = socnav_claims.mae_reduction_up_to(mostly, 50.0)
    assert outcome.verdict == HOLDS and "at k=10" in outcome.detail


def test_the_thesis_own_table_6_9_bears_out_50_percent_only():
    published = thesis.load("table_6_9")  # largest: 49.1 % (LSTM) and 55.3 % (GRU), k = 1
    assert socnav_claims.thesis_mae_reduction_up_to(published, 50.0)
    assert not socnav_claims.thesis_mae_reduction_up_to(published, 30.0)
    assert not socnav_claims.thesis_mae_reduction_up_to(published, 5.0)
