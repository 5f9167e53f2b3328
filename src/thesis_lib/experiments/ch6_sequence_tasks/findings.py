"""The chapter-6 benchmark findings (§6.4.3–6.4.7) of
:mod:`thesis_lib.experiments.ch6_sequence_tasks`, as checks on the result rows of its
:func:`~thesis_lib.experiments.ch6_sequence_tasks.run` in its notebooks: Table 6.7
(``ch6_table_6_7_equal_capacity``, §6.4.4: matched-capacity accuracy and training time)
and Table 6.8 (``ch6_table_6_8_benchmarks``, §6.4.3–6.4.7: the best test score per task,
IMDB within a point).

Every function takes the rows the notebook already has (a DataFrame with one row per task,
model and seed: ``task`` as the thesis' tables name it, ``model``, ``seed`` and the metric
columns) and returns an :class:`~thesis_lib.statistics.evidence.Outcome`: *holds*, *fails*,
or *inconclusive* when the seeds do not separate what the claim compares. The statistics
are :mod:`thesis_lib.statistics.evidence`'s. This module is on the workbook floor, apart from
the trainer's, so an edit here keeps every cached run (a trainer's key covers the modules
it imports).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from thesis_lib.experiments.ch6_sequence_tasks import HIGHER_IS_BETTER, METRIC, TASK_DISPLAY
from thesis_lib.statistics import evidence, intervals

#: "Practically the same accuracy" (§6.4.4, MNIST): the ratio of mean accuracies within ±0.5 %.
ACCURACY_MARGIN = 0.005
#: "Practically the same speed" (§6.4.4): each run's training-time ratio within ±10 %.
TIME_MARGIN = 0.10


def per_seed(results: pd.DataFrame, task: str, model: str, metric: str) -> np.ndarray:
    """``model``'s ``metric`` on ``task`` (a key of ``TASK_DISPLAY``), one value per seed in
    seed order (empty when the task or the model was not run)."""
    rows = results[(results["task"] == TASK_DISPLAY[task]) & (results["model"] == model)]
    return rows.sort_values("seed")[metric].to_numpy(float)


def matched_accuracy(results: pd.DataFrame, task: str) -> tuple[np.ndarray, np.ndarray]:
    """Table 6.7's per-seed test accuracies on ``task``: the CGLSTM's, then the LSTM's."""
    return (per_seed(results, task, "CGLSTM", "test_accuracy_pct"),
            per_seed(results, task, "LSTM", "test_accuracy_pct"))


def best_model(results: pd.DataFrame, task: str) -> tuple[str, pd.Series]:
    """The model with the best mean test score on ``task`` (highest accuracy, lowest MAE or
    perplexity) and every model's mean."""
    metric = METRIC[task]
    means = results[results["task"] == TASK_DISPLAY[task]].groupby("model")[metric].mean()
    return (means.idxmax() if HIGHER_IS_BETTER[metric] else means.idxmin()), means


def score_groups(results: pd.DataFrame, task: str) -> dict[str, np.ndarray]:
    """``{model: per-seed test scores}`` on ``task``."""
    rows = results[results["task"] == TASK_DISPLAY[task]]
    return evidence.per_seed_groups(rows, "model", METRIC[task])


# ----- the thesis' claims, as checks on results ----
def more_accurate_at_matched_capacity(results: pd.DataFrame, task: str = "fashion_mnist"
                                      ) -> evidence.Outcome:
    """§6.4.4, Table 6.7: with capacity matched (CGLSTM at hidden 128, LSTM at 160), the
    CGLSTM has the higher test accuracy on ``task`` (Fashion-MNIST). Holds when the seeds
    separate it ahead (one-sided Welch at 5 %), fails when they separate the LSTM ahead,
    inconclusive otherwise (and with fewer than two seeds a side)."""
    return evidence.better(*matched_accuracy(results, task), names=("CGLSTM", "LSTM"))


def practically_equal_accuracy(results: pd.DataFrame, task: str = "mnist",
                               margin: float = ACCURACY_MARGIN) -> evidence.Outcome:
    """§6.4.4, Table 6.7: on ``task`` (MNIST) the CGLSTM and the capacity-matched LSTM are
    practically equal in accuracy: the ratio of their mean accuracies within ``1 ± margin``
    (±0.5 %; TOST at 5 %, :func:`~thesis_lib.statistics.evidence.equivalent`)."""
    return evidence.equivalent(*matched_accuracy(results, task), margin=margin,
                               names=("CGLSTM", "LSTM"))


def practically_the_same_training_time(results: pd.DataFrame, tasks: Sequence[str],
                                       margin: float = TIME_MARGIN) -> evidence.Outcome:
    """§6.4.4: the CGLSTM trains in practically the capacity-matched LSTM's time. The ratios
    CGLSTM / LSTM of the training seconds, one per task of ``tasks`` and seed (paired by
    seed), lie within ``1 ± margin`` (±10 %; TOST on their logarithms,
    :func:`~thesis_lib.statistics.evidence.equivalent_ratios`)."""
    ratios = [r for t in tasks
              for r in per_seed(results, t, "CGLSTM", "train_time_s")
              / per_seed(results, t, "LSTM", "train_time_s")]
    return evidence.equivalent_ratios(ratios, margin=margin,
                                      what="training time CGLSTM / LSTM")


def has_the_best_test_score(results: pd.DataFrame, task: str, model: str
                            ) -> evidence.Outcome:
    """Table 6.8 (§6.4.3–6.4.7): ``model`` has the best test score on ``task`` (accuracy
    higher, MAE and perplexity lower). Holds when the seeds separate it from every other
    model (one-sided Welch at 5 %, Holm-corrected over the rivals), fails when a rival is
    separated ahead of it, inconclusive otherwise."""
    return evidence.best(score_groups(results, task), model,
                         lower=not HIGHER_IS_BETTER[METRIC[task]])


def within_points_of_the_best(results: pd.DataFrame, task: str = "imdb",
                              points: float = 1.0) -> evidence.Outcome:
    """§6.4.6, Table 6.8: the CGLSTM is within ``points`` (one point) of the best mean test
    accuracy on ``task`` (IMDB). The gap, the best model's accuracy minus the CGLSTM's paired
    by seed, has a t-based 95 % interval over seeds: at most ``points`` in all of it holds,
    beyond ``points`` in all of it fails, straddling it (or one seed) is inconclusive."""
    winner, _ = best_model(results, task)
    g = score_groups(results, task)
    gap = intervals.mean_interval(g[winner] - g["CGLSTM"])  # paired by seed
    return evidence.at_least(-gap[0], -gap[2], -gap[1], -points,
                             what=f"CGLSTM minus the best ({winner}), points")
