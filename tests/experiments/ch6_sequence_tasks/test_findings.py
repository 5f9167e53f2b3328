"""The chapter-6 benchmark findings (Tables 6.7 and 6.8, §6.4.3–6.4.7) hold, fail and, where
the seeds allow it, are inconclusive on constructed result rows."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from constructed import THREE, seed_rows
from constructed import spread_sd as spread

from thesis_lib.experiments.ch6_sequence_tasks import findings as sequence_claims
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE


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
