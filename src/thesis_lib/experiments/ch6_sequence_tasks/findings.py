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

from collections.abc import Mapping, Sequence
from functools import partial

import numpy as np
import pandas as pd

from thesis_lib.experiments.ch6_sequence_tasks import HIGHER_IS_BETTER, METRIC, TASK_DISPLAY
from thesis_lib.models import DISPLAY
from thesis_lib.statistics import evidence, intervals
from thesis_lib.statistics.claims import Claim, Gate

#: "Practically the same accuracy" (§6.4.4, MNIST): the ratio of mean accuracies within ±0.5 %.
ACCURACY_MARGIN = 0.005
#: "Practically the same speed" (§6.4.4): each run's training-time ratio within ±10 %.
TIME_MARGIN = 0.10
#: The workbook's target for the causal CGLSTM cell: at most this × nn.LSTM per training step.
CELL_TARGET = 1.5
#: The causal cell's row of the speed table (:func:`thesis_lib.models.timing.benchmark_models`).
CAUSAL_CELL = "CGLSTM cell (causal)"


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


def matched_two_sided_p(results: pd.DataFrame, task: str) -> float:
    """Table 6.7: the two-sided Welch p-value of the CGLSTM against the capacity-matched LSTM
    on ``task``'s test accuracy (twice the smaller one-sided p, at most 1); NaN with one
    seed."""
    cglstm, lstm = matched_accuracy(results, task)
    one_sided = min(evidence.welch_p(cglstm, lstm), evidence.welch_p(lstm, cglstm))
    return min(1.0, 2 * one_sided) if one_sided == one_sided else float("nan")


def cell_ratio(speed: pd.DataFrame) -> float:
    """The causal CGLSTM cell's time per training step as a multiple of ``nn.LSTM``'s, from
    the speed table (one row per ``model`` with ``x_first``)."""
    return float(speed.set_index("model").loc[CAUSAL_CELL, "x_first"])


def cell_within_target(speed: pd.DataFrame, target: float = CELL_TARGET) -> bool:
    """The workbook's target: the causal cell costs at most ``target`` (1.5) × ``nn.LSTM``
    per training step (:func:`cell_ratio`); exact."""
    return cell_ratio(speed) <= target


def matched_counts_are_ours_minus_a_bias(counts: pd.DataFrame) -> bool:
    """§6.4.4: the thesis' matched-capacity parameter counts are ours minus one LSTM bias
    vector (4H): the notebook's *counts* (one row per model with ``ours − 4H`` and
    ``thesis (§6.4.4)``) agree exactly."""
    return bool((counts["ours − 4H"] == counts["thesis (§6.4.4)"]).all())


def still_improving(rows: pd.DataFrame) -> list[str]:
    """The models of ``rows`` (one per model and seed) some run of which was still improving
    at its last epoch (best epoch not before the last), sorted."""
    return sorted(set(rows.loc[rows["best_epoch"] >= rows["epochs_run"], "model"]))


def table_6_7_claims(results: pd.DataFrame, counts: pd.DataFrame, speed: pd.DataFrame,
                     datasets: Sequence[str]) -> list[Claim]:
    """Table 6.7's claims (§6.4.4) on the matched-capacity *results* (one row per task,
    model and seed), the parameter *counts*, the *speed* table and the notebook's
    ``datasets``; the accuracy claims are gated on every run having stopped improving."""
    trained = Gate("both models' validation accuracy had stopped improving (best epoch before "
                   "the last, or early stopping)",
                   lambda: bool((results["best_epoch"] < results["epochs_run"]).all()),
                   lambda: f"{int((results['best_epoch'] >= results['epochs_run']).sum())} "
                           f"of {len(results)} runs still improving at their last epoch")
    ratio = cell_ratio(speed)
    return [
        Claim("The thesis' matched-capacity counts are ours minus one LSTM bias vector (4H)",
              "§6.4.4", partial(matched_counts_are_ours_minus_a_bias, counts),
              min_budget="smoke", kind="consistency",
              detail=lambda: ", ".join(f"{r['model']}: {r['ours']:,} − {4 * r['hidden']} = "
                                       f"{r['ours − 4H']:,} (thesis {r['thesis (§6.4.4)']:,})"
                                       for _, r in counts.iterrows()),
              tolerance="exact"),
        Claim("With capacity matched, CGLSTM has the higher test accuracy on Fashion-MNIST "
              "(separated over seeds; the thesis: p = 0.0017)", "§6.4.4, Table 6.7",
              partial(more_accurate_at_matched_capacity, results), min_budget="smoke",
              comparable="fashion_mnist" in datasets, gate=trained, kind="finding",
              tolerance="one-sided Welch over seeds at 5 %"),
        Claim("On MNIST the two are practically equal in accuracy (within ±0.5 %; the thesis: "
              "99.1 against 99.0 %, p ≈ 0.18)", "§6.4.4, Table 6.7",
              partial(practically_equal_accuracy, results), min_budget="smoke",
              comparable="mnist" in datasets, gate=trained, kind="finding",
              tolerance=f"ratio within ±{100 * ACCURACY_MARGIN:g} % (TOST at 5 %)"),
        Claim("CGLSTM trains in practically the LSTM's time (within ±10 % per run; the thesis: "
              "1,789 against 1,773 s on MNIST)", "§6.4.4",
              partial(practically_the_same_training_time, results, datasets),
              min_budget="smoke", kind="finding",
              tolerance=f"ratio within ±{100 * TIME_MARGIN:g} % (TOST at 5 %)"),
        Claim("Our causal CGLSTM cell costs at most 1.5 × nn.LSTM per training step",
              "workbook target", partial(cell_within_target, speed), min_budget="small",
              kind="consistency",
              detail=lambda: f"{ratio:.2f} × at batch 128 × 28 × 128, "
                             f"{speed.attrs['threads']} threads",
              tolerance=f"at most {CELL_TARGET:g} ×"),
    ]


def table_6_8_claims(results: pd.DataFrame, tasks: Sequence[str], models: Sequence[str],
                     standin: Mapping[str, bool]) -> list[Claim]:
    """Table 6.8's claims (§6.4.3–6.4.7) on the benchmark *results* of ``tasks`` and
    ``models`` (the notebook's keys): the claimed best model per task, and the CGLSTM within
    a point of the best on IMDB. Each is gated on its task's runs having stopped improving;
    a task trained on stand-in data (``standin``: task display name → bool) is not
    comparable. Without the CGLSTM among ``models`` there is no claim."""

    def trained(task: str) -> Gate:
        still = still_improving(results[results["task"] == TASK_DISPLAY[task]])
        return Gate("every model's validation score had stopped improving (best epoch before "
                    "the last)", lambda: not still,
                    lambda: f"still improving: {', '.join(still)}" if still else "all stopped")

    def means(task: str) -> str:
        return ", ".join(f"{m}: {v:.4g}"
                         for m, v in best_model(results, task)[1].sort_values().items())

    def claim_best(task: str, model: str, section: str) -> Claim:
        return Claim(f"{model} has the best test score on {TASK_DISPLAY[task]} (separated "
                     "from every model over seeds, Holm-corrected)", section,
                     partial(has_the_best_test_score, results, task, model),
                     min_budget="smoke",
                     comparable=not standin.get(TASK_DISPLAY[task], False), gate=trained(task),
                     detail=lambda: means(task), kind="finding",
                     tolerance="one-sided Welch over seeds at 5 %, Holm over the rivals")

    if DISPLAY["cglstm"] not in {DISPLAY[x] for x in models}:
        return []
    checks = [claim_best(t, m, s) for t, m, s in [
        ("mnist", "CGLSTM", "§6.4.4"), ("fashion_mnist", "CGLSTM", "§6.4.5"),
        ("adding", "CGLSTM", "§6.4.3"), ("ptb", "Encoder Transformer", "§6.4.7")]
        if t in tasks]
    if "imdb" in tasks:
        checks.append(Claim("CGLSTM is within one point of the best accuracy on IMDB (the "
                            "interval of the gap over seeds at most 1 point)", "§6.4.6",
                            partial(within_points_of_the_best, results, "imdb"),
                            min_budget="smoke", comparable=not standin.get("IMDB", False),
                            gate=trained("imdb"),
                            detail=lambda: f"best: {best_model(results, 'imdb')[0]}",
                            kind="finding", tolerance="95 % interval of the gap ≤ 1 point"))
    return checks


# ----- Table 6.2: the settings ----------------------------------------------------------
#: Table 6.2's settings per task: hidden size, epochs, batch size and learning rate.
TABLE_6_2_KNOBS = 4


def presets_match_table_6_2(table: pd.DataFrame, published: pd.DataFrame) -> bool:
    """§6.3, Table 6.2: the ``full`` presets train with the table's settings: every one of
    the four settings of every task of the thesis' *published* table agrees (the ``delta``
    of the notebook's :func:`~thesis_lib.workbook.tables.beside_thesis` *table* is 0, and
    the table has all of them); exact."""
    return bool((table["delta"] == 0).all()) and len(table) == TABLE_6_2_KNOBS * len(published)


def table_6_2_claims(table: pd.DataFrame, published: pd.DataFrame) -> list[Claim]:
    """Table 6.2's consistency check on the ``full`` presets beside the thesis' table."""
    return [
        Claim("The full-budget presets train with Table 6.2's settings", "§6.3, Table 6.2",
              partial(presets_match_table_6_2, table, published), min_budget="smoke",
              kind="consistency",
              detail=lambda: f"{int((table['delta'] == 0).sum())} of "
                             f"{TABLE_6_2_KNOBS * len(published)} agree",
              tolerance="exact, every setting"),
    ]
