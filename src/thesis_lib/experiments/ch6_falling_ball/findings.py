"""The FallingBall findings (§6.3–6.4.2) of :mod:`thesis_lib.experiments.ch6_falling_ball`,
as checks on the results of its notebooks: Fig 6.2 (``ch6_fig_6_2_falling_ball_data``,
§6.3), Figs 6.3–6.8 (``ch6_figs_6_3_6_8_visual_comparison``), Fig 6.9
(``ch6_fig_6_9_training_curves``), Table 6.3 (``ch6_table_6_3_prediction_time``) and
Tables 6.4–6.5 (``ch6_tables_6_4_6_5_k_step_errors``), all §6.4.1, and Table 6.6
(``ch6_table_6_6_long_run``, §6.4.2).

Each function takes the results a notebook already has (the tidy DataFrames its Run cell
builds) and decides one finding with a function of :mod:`thesis_lib.statistics.evidence`,
so a notebook's verdict cell reads ``lambda: claims.cglstm_lowest_validation_loss(results)``
and the unit tests can make every finding hold, fail and, where the evidence allows it, be
inconclusive on constructed results. The model names are the notebooks' display names
(:data:`~thesis_lib.experiments.ch6_falling_ball.DISPLAY`).
"""

from __future__ import annotations

import pandas as pd

from thesis_lib.experiments.ch6_falling_ball import DISPLAY, balance_reduction
from thesis_lib.statistics import evidence, intervals
from thesis_lib.statistics.evidence import Outcome

__all__ = ["BALANCE_BAND", "TIMING_TOLERANCE", "balancing_lowers_error",
           "bounces_under_represented", "cglstm_lowest_error_at_every_k",
           "cglstm_lowest_recurrent_final_loss", "cglstm_lowest_validation_loss",
           "cglstm_predictions_match_best", "cglstm_time_between_gru_and_transformer",
           "prediction_time_ranking", "transformer_lowest_final_loss"]

#: "About x %" (§6.4.1's balancing gains): within ±10 points of the thesis' reduction.
BALANCE_BAND = 10.0
#: Single timings on a shared CPU move by this much: a step in a ranking must exceed it.
TIMING_TOLERANCE = 0.10
#: The four models of Tables 6.3–6.6, in the order the notebooks list them.
FOUR = tuple(DISPLAY[n] for n in ("lstm", "gru", "transformer", "cglstm"))
RECURRENT = (DISPLAY["gru"], DISPLAY["lstm"], DISPLAY["cglstm"])
CGLSTM, GRU, LSTM, TRANSFORMER = (DISPLAY[n] for n in ("cglstm", "gru", "lstm",
                                                         "transformer"))


def _not_run(what: str = "CGLSTM or its rivals") -> Outcome:
    return Outcome(evidence.INCONCLUSIVE, f"{what} not run")


# ----- the thesis' claims, as checks on results ----

def bounces_under_represented(sizes: pd.DataFrame) -> bool:
    """§6.3 (Fig 6.2): bounces are under-represented in the raw trajectories, i.e. fewer
    than half (< 0.5, exact) of the full set's windows hold one. ``sizes``: one row per
    dataset with ``dataset`` and ``bounce_share`` (the Fig 6.2 notebook's table)."""
    share = dict(zip(sizes["dataset"], sizes["bounce_share"], strict=True))
    return bool(share["full"] < 0.5)


def balancing_lowers_error(results: pd.DataFrame, claimed: float, *, metric: str = "mae",
                           band: float = BALANCE_BAND) -> Outcome:
    """§6.4.1 (Fig 6.9): training on the balanced set gives about ``claimed`` % lower
    one-step test ``metric`` ("mae" or "mse") than training on the unbalanced one.

    The reduction is :func:`~thesis_lib.experiments.ch6_falling_ball.balance_reduction`
    per seed (the mean over models), its 95 % interval over seeds (clipped at 100 %); it is
    "about" the claim (:func:`~thesis_lib.statistics.evidence.about`) when the interval lies
    within ``±band`` points of ``claimed`` (10 by default), fails when it lies
    entirely outside that band, and is inconclusive otherwise or with one seed. ``results``:
    rows with ``dataset``, ``model``, ``seed`` and ``test_<metric>_k1``; without both the
    balanced and the unbalanced set there is no interval (inconclusive)."""
    if {"balanced", "unbalanced"} <= set(results["dataset"]):
        cut = intervals.mean_interval(balance_reduction(results, f"test_{metric}_k1"),
                                      high=100.0)
    else:
        cut = (float("nan"),) * 3
    return evidence.about(*cut, claimed, what=f"{metric.upper()} reduction %",
                          band=(claimed - band, claimed + band))


def cglstm_lowest_validation_loss(results: pd.DataFrame) -> Outcome:
    """§6.4.1 (Fig 6.9): on the balanced set, CGLSTM ends with the lowest (best-epoch)
    validation loss, separated from every other model over seeds (one-sided Welch at 5 %,
    Holm-corrected; :func:`~thesis_lib.statistics.evidence.best`). ``results``: rows with
    ``dataset``, ``model`` and ``final_val_loss``, one per model, set and seed."""
    balanced = results[results["dataset"] == "balanced"]
    per_model = {m: g["final_val_loss"].to_numpy() for m, g in balanced.groupby("model")}
    if CGLSTM not in per_model or len(per_model) < 2:
        return _not_run()
    return evidence.best(per_model, CGLSTM, lower=True)


def cglstm_predictions_match_best(panels: pd.DataFrame) -> Outcome:
    """§6.4.1 (Fig 6.8): CGLSTM's predictions match best on every training set: the highest
    share of 10-step predictions within the tolerance, separated from every rival over
    seeds (Holm-corrected) on each set
    (:func:`~thesis_lib.statistics.evidence.best_at_every`). ``panels``: one row per panel,
    with ``model``, ``dataset``, ``seed`` and ``within_tolerance``. One seed cannot
    separate anything (inconclusive)."""
    if CGLSTM not in set(panels["model"]) or panels["model"].nunique() < 2:
        return _not_run()
    return evidence.best_at_every(panels, CGLSTM, over="dataset", by="model",
                                  value="within_tolerance")


def prediction_time_ranking(results: pd.DataFrame, *,
                            tolerance: float = TIMING_TOLERANCE) -> Outcome:
    """§6.4.1 (Table 6.3): GRU and LSTM predict faster than CGLSTM, which is faster than the
    Transformer, each step at least ``tolerance`` (10 %) apart, since single timings cannot
    be separated otherwise (:func:`~thesis_lib.statistics.evidence.ordered`). ``results``:
    one row per model with ``model`` and ``prediction_time_s``; inconclusive unless all
    four models were timed."""
    t = dict(zip(results["model"], results["prediction_time_s"], strict=True))
    four = [m for m in (GRU, LSTM, TRANSFORMER, CGLSTM) if m in t]
    if len(four) < 4:
        return Outcome(evidence.INCONCLUSIVE, "not every model timed")
    return evidence.ordered({m: 1e3 * t[m] for m in four},
                            [[GRU, LSTM], [CGLSTM], [TRANSFORMER]], tolerance=tolerance,
                            what="ms per prediction")


def _lowest_final_loss(results: pd.DataFrame, claimed: str, among: tuple[str, ...] | None
                       ) -> Outcome:
    final_losses = evidence.per_seed_groups(results, "model", "final_training_loss")
    groups = {m: v for m, v in final_losses.items() if among is None or m in among}
    if claimed not in groups or len(groups) < 2:
        return _not_run(f"{claimed} or its rivals")
    return evidence.best(groups, claimed, lower=True)


def transformer_lowest_final_loss(results: pd.DataFrame) -> Outcome:
    """§6.4.2 (Table 6.6): the Transformer reaches the lowest final training loss of all
    models, separated from each over seeds (one-sided Welch at 5 %, Holm-corrected;
    :func:`~thesis_lib.statistics.evidence.best`; the thesis ran one seed, and one seed is
    inconclusive). ``results``: rows with ``model``, ``seed`` and ``final_training_loss``."""
    return _lowest_final_loss(results, TRANSFORMER, None)


def cglstm_lowest_recurrent_final_loss(results: pd.DataFrame) -> Outcome:
    """§6.4.2 (Table 6.6): among the recurrent models (GRU, LSTM, CGLSTM), CGLSTM reaches
    the lowest final training loss, by the same test as
    :func:`transformer_lowest_final_loss`."""
    return _lowest_final_loss(results, CGLSTM, RECURRENT)


def cglstm_time_between_gru_and_transformer(results: pd.DataFrame, *,
                                            tolerance: float = TIMING_TOLERANCE) -> Outcome:
    """§6.4.2 (Table 6.6): CGLSTM takes longer to train than the GRU but less than the
    Transformer: each model's mean wall-clock over seeds as a multiple of the GRU's, each
    step at least ``tolerance`` (10 %) apart, since single wall-clock times cannot be
    separated otherwise (:func:`~thesis_lib.statistics.evidence.ordered`). ``results``: rows
    with ``model``, ``seed`` and ``wall_clock_s``; inconclusive unless GRU, CGLSTM and the
    Transformer all ran."""
    seconds = results.groupby("model")["wall_clock_s"].mean()
    if not {GRU, CGLSTM, TRANSFORMER} <= set(seconds.index):
        return Outcome(evidence.INCONCLUSIVE, "not every model run")
    ratio = seconds / seconds[GRU]
    return evidence.ordered(ratio.to_dict(), [[GRU], [CGLSTM], [TRANSFORMER]],
                            tolerance=tolerance, what="× the GRU's wall-clock")


def cglstm_lowest_error_at_every_k(results: pd.DataFrame, metric: str = "mae") -> Outcome:
    """§6.4.1 (Tables 6.4 and 6.5): CGLSTM has the lowest ``metric`` ("mae": Table 6.4,
    "mse": Table 6.5) of the four models at every k, separated from each over seeds
    (one-sided Welch at 5 %, Holm-corrected, at every k;
    :func:`~thesis_lib.statistics.evidence.best_at_every`): it fails when beaten at one k.
    The autoregressive reading on all test windows decides; the causal-cell row and the
    bounce-ahead subset do not count. ``results``: rows with ``model``, ``seed``, ``mode``,
    ``subset``, ``k`` and ``metric``."""
    auto = results[(results["mode"] == "autoregressive") & (results["subset"] == "all")]
    four = [m for m in FOUR if m in set(auto["model"])]
    if CGLSTM not in four or len(four) < 2:
        return _not_run()
    return evidence.best_at_every(auto[auto["model"].isin(four)], CGLSTM, over="k",
                                  by="model", value=metric, lower=True)
