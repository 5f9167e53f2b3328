"""The chapter-6 sequence claims (Tables 6.1, 6.7, 6.8 and 6.9) as named checks: each one
holds, fails and, where its statistics allow it, is inconclusive on constructed results."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from thesis_lib.experiments import ch6_parameters as parameters
from thesis_lib.experiments import ch6_sequence_tasks_claims as sequence_claims
from thesis_lib.experiments import ch6_socnav_prediction_claims as socnav_claims
from thesis_lib.workbook.claims import Claim, evaluate
from thesis_lib.workbook.evidence import FAILS, HOLDS, INCONCLUSIVE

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


# ----- Table 6.7 -------------------------------------------------------------------------
def matched(task: str, cglstm: list[float], lstm: list[float], column="test_accuracy_pct"
            ) -> pd.DataFrame:
    return seed_rows({"CGLSTM": cglstm, "LSTM": lstm}, column, task=task)


def test_per_seed_selects_the_task_and_the_model_in_seed_order():
    rows = pd.concat([matched("MNIST", [99.0, 99.2], [98.0, 98.1]),
                      matched("Fashion-MNIST", [90.0, 91.0], [89.0, 89.5])])
    rows = rows.iloc[::-1]  # seeds out of order
    np.testing.assert_array_equal(
        sequence_claims.per_seed(rows, "fashion_mnist", "CGLSTM", "test_accuracy_pct"),
        [90.0, 91.0])
    assert sequence_claims.per_seed(rows, "imdb", "CGLSTM", "test_accuracy_pct").size == 0


def test_more_accurate_at_matched_capacity_holds_when_the_seeds_separate_the_cglstm():
    rows = matched("Fashion-MNIST", spread(90.2, 0.1), spread(89.3, 0.1))
    outcome = sequence_claims.more_accurate_at_matched_capacity(rows)
    assert outcome.verdict == HOLDS


def test_more_accurate_at_matched_capacity_fails_when_the_lstm_is_separated_ahead():
    rows = matched("Fashion-MNIST", spread(89.3, 0.1), spread(90.2, 0.1))
    assert sequence_claims.more_accurate_at_matched_capacity(rows).verdict == FAILS


@pytest.mark.parametrize("cglstm, lstm", [([90.2], [89.3]),  # one seed
                                          (spread(90.2, 2.0), spread(89.3, 2.0))])  # noise
def test_more_accurate_at_matched_capacity_is_inconclusive_inside_the_noise(cglstm, lstm):
    rows = matched("Fashion-MNIST", cglstm, lstm)
    assert sequence_claims.more_accurate_at_matched_capacity(rows).verdict == INCONCLUSIVE


def test_more_accurate_at_matched_capacity_reads_only_its_task():
    rows = pd.concat([matched("Fashion-MNIST", spread(90.2, 0.1), spread(89.3, 0.1)),
                      matched("MNIST", spread(90.0, 0.1), spread(99.0, 0.1))])
    assert sequence_claims.more_accurate_at_matched_capacity(rows).verdict == HOLDS
    assert sequence_claims.more_accurate_at_matched_capacity(rows, "mnist").verdict == FAILS


def test_practically_equal_accuracy_holds_within_half_a_percent():
    rows = matched("MNIST", spread(99.1, 0.05), spread(99.0, 0.05))
    outcome = sequence_claims.practically_equal_accuracy(rows)
    assert outcome.verdict == HOLDS
    assert "margin ±0.5 %" in outcome.detail


def test_practically_equal_accuracy_fails_far_outside_the_margin():
    rows = matched("MNIST", spread(95.0, 0.05), spread(99.0, 0.05))
    assert sequence_claims.practically_equal_accuracy(rows).verdict == FAILS


@pytest.mark.parametrize("cglstm, lstm", [([99.1], [99.0]),  # one seed: no interval
                                          (spread(99.1, 1.0), spread(99.0, 1.0))])  # wide
def test_practically_equal_accuracy_is_inconclusive_without_a_tight_interval(cglstm, lstm):
    rows = matched("MNIST", cglstm, lstm)
    assert sequence_claims.practically_equal_accuracy(rows).verdict == INCONCLUSIVE


def timed(cglstm: list[float], lstm: list[float]) -> pd.DataFrame:
    return pd.concat([matched(t, cglstm, lstm, column="train_time_s")
                      for t in ("MNIST", "Fashion-MNIST")])


TABLE_6_7_TASKS = ["mnist", "fashion_mnist"]


def test_practically_the_same_training_time_holds_with_ratios_near_one():
    rows = timed([1789.0, 1801.0, 1770.0], [1773.0, 1790.0, 1765.0])
    outcome = sequence_claims.practically_the_same_training_time(rows, TABLE_6_7_TASKS)
    assert outcome.verdict == HOLDS
    assert "geometric mean of 6" in outcome.detail


def test_practically_the_same_training_time_fails_at_twice_the_time():
    rows = timed([3500.0, 3600.0, 3550.0], [1773.0, 1790.0, 1765.0])
    outcome = sequence_claims.practically_the_same_training_time(rows, TABLE_6_7_TASKS)
    assert outcome.verdict == FAILS


def test_practically_the_same_training_time_is_inconclusive_with_one_pair_or_spread():
    one = timed([1789.0], [1773.0])
    assert sequence_claims.practically_the_same_training_time(
        one, ["mnist"]).verdict == INCONCLUSIVE
    spread_out = timed([1000.0, 1800.0, 2500.0], [1773.0, 1790.0, 1765.0])
    assert sequence_claims.practically_the_same_training_time(
        spread_out, TABLE_6_7_TASKS).verdict == INCONCLUSIVE


# ----- Table 6.8 -------------------------------------------------------------------------
FIVE = ("Vanilla LSTM", "GRU", "RAU", "Encoder Transformer", "CGLSTM")


def benchmark(task: str, column: str, means: dict[str, float], sd: float = 0.05,
              seeds: int = 3) -> pd.DataFrame:
    offsets = THREE[:seeds] if seeds <= 3 else np.linspace(-1, 1, seeds)
    return seed_rows({m: spread(v, sd, offsets) for m, v in means.items()}, column,
                     task=task)


def test_best_model_is_the_highest_accuracy_or_the_lowest_error():
    accuracy = benchmark("MNIST", "test_accuracy_pct",
                         dict(zip(FIVE, (98.9, 98.8, 98.7, 98.0, 99.1), strict=True)))
    mae = benchmark("Adding Problem", "test_mae",
                    dict(zip(FIVE, (0.03, 0.04, 0.05, 0.2, 0.02), strict=True)))
    assert sequence_claims.best_model(accuracy, "mnist")[0] == "CGLSTM"
    assert sequence_claims.best_model(pd.concat([accuracy, mae]), "adding")[0] == "CGLSTM"
    worst = benchmark("Adding Problem", "test_mae", {"CGLSTM": 0.5, "GRU": 0.1})
    assert sequence_claims.best_model(worst, "adding")[0] == "GRU"


def test_the_best_test_score_holds_when_separated_from_every_model():
    rows = benchmark("MNIST", "test_accuracy_pct",
                     dict(zip(FIVE, (98.9, 98.8, 98.7, 98.0, 99.1), strict=True)))
    assert sequence_claims.has_the_best_test_score(rows, "mnist", "CGLSTM").verdict == HOLDS


def test_the_best_test_score_reads_lower_as_better_for_mae_and_perplexity():
    mae = benchmark("Adding Problem", "test_mae",
                    dict(zip(FIVE, (0.03, 0.04, 0.05, 0.2, 0.0225), strict=True)), sd=0.001)
    assert sequence_claims.has_the_best_test_score(mae, "adding", "CGLSTM").verdict == HOLDS
    ppl = benchmark("PTB", "test_perplexity",
                    dict(zip(FIVE, (110.0, 108.0, 112.0, 103.4, 104.4), strict=True)),
                    sd=0.1, seeds=5)
    assert sequence_claims.has_the_best_test_score(
        ppl, "ptb", "Encoder Transformer").verdict == HOLDS
    assert sequence_claims.has_the_best_test_score(ppl, "ptb", "CGLSTM").verdict == FAILS


def test_the_best_test_score_fails_when_a_rival_is_separated_ahead():
    rows = benchmark("Fashion-MNIST", "test_accuracy_pct",
                     dict(zip(FIVE, (89.9, 91.0, 89.5, 88.0, 90.1), strict=True)))
    outcome = sequence_claims.has_the_best_test_score(rows, "fashion_mnist", "CGLSTM")
    assert outcome.verdict == FAILS
    assert "GRU separated ahead of CGLSTM" in outcome.detail


@pytest.mark.parametrize("sd, seeds", [(0.05, 1), (1.0, 3)])  # one seed; inside the noise
def test_the_best_test_score_is_inconclusive_when_the_seeds_do_not_separate(sd, seeds):
    rows = benchmark("MNIST", "test_accuracy_pct",
                     dict(zip(FIVE, (98.9, 98.8, 98.7, 98.0, 99.1), strict=True)),
                     sd=sd, seeds=seeds)
    outcome = sequence_claims.has_the_best_test_score(rows, "mnist", "CGLSTM")
    assert outcome.verdict == INCONCLUSIVE


def imdb(cglstm: list[float], gru: list[float]) -> pd.DataFrame:
    return seed_rows({"Vanilla LSTM": [85.0] * len(gru), "GRU": gru, "CGLSTM": cglstm},
                     "test_accuracy_pct", task="IMDB")


def test_within_one_point_of_the_best_holds_when_the_whole_gap_is_under_a_point():
    rows = imdb([86.30, 86.25, 86.40], [86.48, 86.50, 86.45])
    outcome = sequence_claims.within_points_of_the_best(rows)
    assert outcome.verdict == HOLDS
    assert "the best (GRU)" in outcome.detail
    best_itself = imdb([87.0, 87.1, 86.9], [86.48, 86.50, 86.45])
    assert sequence_claims.within_points_of_the_best(best_itself).verdict == HOLDS


def test_within_one_point_of_the_best_fails_when_the_whole_gap_is_beyond_a_point():
    rows = imdb([84.0, 84.1, 83.9], [86.48, 86.50, 86.45])
    assert sequence_claims.within_points_of_the_best(rows).verdict == FAILS


def test_within_one_point_of_the_best_is_inconclusive_with_one_seed_or_a_wide_gap():
    assert sequence_claims.within_points_of_the_best(
        imdb([86.3], [86.48])).verdict == INCONCLUSIVE
    straddling = imdb([86.0, 85.6, 84.7], [86.5, 86.5, 86.5])  # gaps 0.5, 0.9, 1.8
    assert sequence_claims.within_points_of_the_best(straddling).verdict == INCONCLUSIVE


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
    assert socnav_claims.prediction_time_about(wide, 2.0).verdict == HOLDS  # covers 1.02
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
