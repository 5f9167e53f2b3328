"""The FallingBall findings (§6.3–6.4.2) of :mod:`thesis_lib.experiments.ch6_falling_ball`,
as checks on the results of its notebooks: Fig 6.2 (``ch6_fig_6_2_falling_ball_data``,
§6.3), Figs 6.3–6.8 (``ch6_figs_6_3_6_8_visual_comparison``), Fig 6.9
(``ch6_fig_6_9_training_curves``), Table 6.3 (``ch6_table_6_3_prediction_time``) and
Tables 6.4–6.5 (``ch6_tables_6_4_6_5_k_step_errors``), all §6.4.1, and Table 6.6
(``ch6_table_6_6_long_run``, §6.4.2).

Each function takes the results a notebook already has (the tidy DataFrames its Run cell
builds) and decides one finding with a function of :mod:`thesis_lib.statistics.evidence`, so
the unit tests can make every finding hold, fail and, where the evidence allows it, be
inconclusive on constructed results. One function per notebook (:func:`fig_6_2_claims`,
:func:`figs_6_3_6_8_claims`, :func:`fig_6_9_claims`, :func:`table_6_3_claims`,
:func:`tables_6_4_6_5_claims`, :func:`table_6_6_claims`) states its claims with these checks
and their gates, so its verdict cell only builds and decides them. The model names are the
notebooks' display names (:data:`~thesis_lib.experiments.ch6_falling_ball.DISPLAY`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from thesis_lib.experiments.ch6_falling_ball import DISPLAY, balance_reduction
from thesis_lib.statistics import evidence, intervals, reductions
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.statistics.evidence import Outcome
from thesis_lib.training import stopped_improving

if TYPE_CHECKING:
    from thesis_lib.data.falling_ball import FallingBallData
    from thesis_lib.training import History

__all__ = ["BALANCE_BAND", "TIMING_TOLERANCE", "balanced_kinds", "balanced_set_is_balanced",
           "balancing_lowers_error", "bounces_under_represented",
           "cglstm_lowest_error_at_every_k", "cglstm_lowest_recurrent_final_loss",
           "cglstm_mae_reduction_up_to", "thesis_mae_reduction_up_to",
           "cglstm_lowest_validation_loss", "cglstm_predictions_match_best",
           "cglstm_time_between_gru_and_transformer", "fig_6_2_claims", "fig_6_9_claims",
           "figs_6_3_6_8_claims", "parameter_counts_match", "prediction_time_ranking",
           "table_6_3_claims", "table_6_6_claims", "table_6_6_timing_tolerance",
           "tables_6_4_6_5_claims",
           "transformer_lowest_final_loss"]

#: "About x %" (§6.4.1's balancing gains): within ±10 points of the thesis' reduction.
BALANCE_BAND = 10.0
#: Single timings on a shared CPU move by this much: a step in a ranking must exceed it.
TIMING_TOLERANCE = 0.10
#: The four models of Tables 6.3–6.6, in the order the notebooks list them.
FOUR = tuple(DISPLAY[n] for n in ("lstm", "gru", "transformer", "cglstm"))
RECURRENT = (DISPLAY["gru"], DISPLAY["lstm"], DISPLAY["cglstm"])
CGLSTM, GRU, LSTM, TRANSFORMER = (DISPLAY[n] for n in ("cglstm", "gru", "lstm",
                                                         "transformer"))
#: The baselines the headline's "up to x % lower MAE" names that Table 6.4 has (its RAU
#: is not in the table).
NAMED = (LSTM, GRU)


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
    step at least ``tolerance`` apart (10 % by default; :func:`table_6_6_claims` passes
    :func:`table_6_6_timing_tolerance`, which the thesis' own numbers pass), since single
    wall-clock times cannot be separated otherwise
    (:func:`~thesis_lib.statistics.evidence.ordered`). ``results``: rows with ``model``,
    ``seed`` and ``wall_clock_s``; inconclusive unless GRU, CGLSTM and the Transformer all
    ran."""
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
    auto = _auto(results)
    four = [m for m in FOUR if m in set(auto["model"])]
    if CGLSTM not in four or len(four) < 2:
        return _not_run()
    return evidence.best_at_every(auto[auto["model"].isin(four)], CGLSTM, over="k",
                                  by="model", value=metric, lower=True)


def _auto(results: pd.DataFrame) -> pd.DataFrame:
    return results[(results["mode"] == "autoregressive") & (results["subset"] == "all")]


def cglstm_mae_reduction_up_to(results: pd.DataFrame, stated: float) -> Outcome:
    """Abstract, §1.2.2, §8.1.2 (on Table 6.4's models): CGLSTM's MAE is "up to ``stated``
    % lower" than the LSTM's and the GRU's: against each, its largest reduction over k
    (reduction of the mean over seeds, autoregressive reading on all test windows) has a
    95 % interval within a fifth of ``stated``
    (:func:`~thesis_lib.statistics.reductions.up_to`). ``results``: as for
    :func:`cglstm_lowest_error_at_every_k`."""
    return reductions.up_to(_auto(results), CGLSTM, NAMED, stated)


def thesis_mae_reduction_up_to(published: pd.DataFrame, stated: float) -> bool:
    """Whether the thesis' own Table 6.4 (``published``: ``model``, ``mae_k1`` ...) bears out
    "up to ``stated`` % lower MAE" against the LSTM and the GRU, by the rule of
    :func:`cglstm_mae_reduction_up_to` (:func:`~thesis_lib.statistics.reductions.
    table_up_to`)."""
    return reductions.table_up_to(published, CGLSTM, NAMED, stated)


def balanced_kinds(data: FallingBallData, balance_by: str) -> np.ndarray:
    """Per window of the balanced set, whether it is of the kind its rule balances:
    a bounce window (``balance_by="bounce"``) or one that starts falling
    (``"velocity_sign"``)."""
    kind = data.has_bounce if balance_by == "bounce" else data.windows[:, 0, 2] < 0
    return kind[data.subsets["balanced"]]


def balanced_set_is_balanced(data: FallingBallData, balance_by: str) -> bool:
    """§6.3 (our balanced set): it holds as many windows of each kind as its rule defines
    (:func:`balanced_kinds`); exact."""
    kind = balanced_kinds(data, balance_by)
    return bool(kind.sum() == (~kind).sum())


def parameter_counts_match(results: pd.DataFrame, published: pd.DataFrame,
                           models: Iterable[str]) -> bool:
    """Table 6.3: the trainable-parameter count of each of the four models among
    ``models`` equals the thesis'; exact. ``results`` and ``published``: one row per model
    with ``model`` and ``trainable_params``."""
    ours, theirs = (dict(zip(t["model"], t["trainable_params"], strict=True))
                    for t in (results, published))
    return all(ours[m] == theirs[m] for m in _timed_four(models))


def _timed_four(models: Iterable[str]) -> list[str]:
    models = set(models)
    return [DISPLAY[n] for n in ("gru", "lstm", "transformer", "cglstm") if n in models]


# ----- each notebook's claims ----------------------------------------------------------
def _stopped_gate(still_improving: Sequence[str], what: str, shown_when_all: str) -> Gate:
    return Gate(f"every model's validation loss had stopped improving (early stopping or a "
                f"{what}", lambda: not still_improving,
                lambda: f"still improving: {', '.join(still_improving)}" if still_improving
                else shown_when_all)


def fig_6_2_claims(sizes: pd.DataFrame, data: FallingBallData, balance_by: str
                   ) -> list[Claim]:
    """Fig 6.2's claims (§6.3) on the notebook's *sizes* (one row per dataset with
    ``bounce_share``) and the FallingBall *data* balanced by ``balance_by``."""
    share = dict(zip(sizes["dataset"], sizes["bounce_share"], strict=True))
    kind = balanced_kinds(data, balance_by)
    return [
        Claim("Bounces are under-represented in the raw trajectories: fewer than half of the "
              "full set's windows hold one", "§6.3", partial(bounces_under_represented, sizes),
              min_budget="smoke",
              detail=lambda: f"{100 * share['full']:.1f} % of full-dataset windows hold a "
                             "bounce", kind="finding", tolerance="exact: below 50 %"),
        Claim("Our balanced set holds as many windows of each kind as its rule defines",
              "§6.3", partial(balanced_set_is_balanced, data, balance_by), min_budget="smoke",
              kind="consistency",
              detail=lambda: f"{kind.sum()} of {len(kind)} windows are "
                             f"{'bounce' if balance_by == 'bounce' else 'falling-start'} "
                             f"windows (rule: {balance_by}); {100 * share['balanced']:.1f} % "
                             "hold a bounce", tolerance="exact"),
    ]


def figs_6_3_6_8_claims(panels: pd.DataFrame, share: pd.DataFrame, datasets: Sequence[str]
                        ) -> list[Claim]:
    """Figs 6.3–6.8's claim (§6.4.1, Fig 6.8) on the pictures' *panels* (one row per model,
    training set and seed with ``within_tolerance``) and their *share* table (models ×
    ``datasets``)."""
    s = share[list(datasets)]
    return [
        Claim("CGLSTM's predictions match best, on every training set (separated over seeds; "
              "one test episode per panel)", "§6.4.1, Fig 6.8",
              partial(cglstm_predictions_match_best, panels), min_budget="smoke",
              detail=lambda: "; ".join(f"{d}: best {s[d].idxmax()} ({s[d].max():.2f})"
                                       for d in datasets), kind="finding",
              tolerance="one-sided Welch over seeds at 5 %, Holm, on every set"),
    ]


def fig_6_9_claims(results: pd.DataFrame, histories: Mapping[str, Mapping[str, list[History]]],
                   claimed: Mapping[str, float], datasets: Sequence[str]) -> list[Claim]:
    """Fig 6.9's claims (§6.4.1) on the one-step *results* (one row per set, model and
    seed), gated on every model's training *histories* (set → model → one per seed) having
    stopped improving; ``claimed``: the thesis' MAE and MSE reductions (%, keys ``mae`` and
    ``mse``). The balancing claims need both subsets among ``datasets``."""
    still_improving = [f"{m} on {ds}" for ds, per_model in histories.items()
                       for m, hs in per_model.items() if not all(map(stopped_improving, hs))]
    trained = _stopped_gate(still_improving, "best epoch before the last)",
                            "all stopped improving")
    has_both = {"balanced", "unbalanced"} <= set(datasets)
    about = f"95 % interval within ±{BALANCE_BAND:g} points"
    return [
        Claim(f"Training on the balanced set gives about {claimed['mae']:.0f} % lower MAE "
              f"than the unbalanced one (95 % interval over seeds within ±{BALANCE_BAND:g} "
              "points)", "§6.4.1",
              partial(balancing_lowers_error, results, claimed["mae"], metric="mae",
                      band=BALANCE_BAND),
              min_budget="smoke", gate=trained, comparable=has_both, kind="finding",
              tolerance=about),
        Claim(f"... and about {claimed['mse']:.0f} % lower MSE (same tolerance)", "§6.4.1",
              partial(balancing_lowers_error, results, claimed["mse"], metric="mse",
                      band=BALANCE_BAND),
              min_budget="smoke", gate=trained, comparable=has_both, kind="finding",
              tolerance=about),
        Claim("On the balanced set, CGLSTM ends with the lowest validation loss (separated "
              "from every other model over seeds, Holm-corrected)", "§6.4.1",
              partial(cglstm_lowest_validation_loss, results), min_budget="smoke",
              gate=trained, kind="finding",
              tolerance="one-sided Welch over seeds at 5 %, Holm over the rivals"),
    ]


def table_6_3_claims(results: pd.DataFrame, published: pd.DataFrame, models: Sequence[str]
                     ) -> list[Claim]:
    """Table 6.3's claims (§6.4.1) on the timed *results* (one row per model) beside the
    thesis' *published* table; ``models``: the notebook's model keys."""
    counts = dict(zip(results["model"], results["trainable_params"], strict=True))
    four = _timed_four(models)
    return [
        Claim("Parameter counts are 63,363 / 84,419 / 1,125,059 / 104,771", "Table 6.3",
              partial(parameter_counts_match, results, published, models), min_budget="smoke",
              kind="consistency", detail=lambda: ", ".join(f"{m} {counts[m]:,}" for m in four),
              tolerance="exact"),
        Claim("GRU and LSTM predict faster than CGLSTM, which is faster than the Transformer "
              "(each step at least 10 % apart: single timings on a shared CPU move that much)",
              "§6.4.1", partial(prediction_time_ranking, results), min_budget="smoke",
              kind="finding", tolerance=f"each step ≥ {100 * TIMING_TOLERANCE:g} % apart"),
    ]


def tables_6_4_6_5_claims(results: pd.DataFrame, *, stated: Mapping[str, float],
                          published: pd.DataFrame) -> list[Claim]:
    """Tables 6.4/6.5's claims (§6.4.1) on the k-step *results* (one row per model, seed,
    mode, subset and k), gated on every model having stopped improving at every k (the
    ``stopped_improving`` column of the autoregressive rows on all test windows); and, for
    each of the headline's *stated* "up to x %" figures (section → x,
    :func:`~thesis_lib.statistics.reductions.up_to_figures`), its size on our results and
    on the thesis' *published* Table 6.4."""
    auto = _auto(results)
    mean_mae = auto.groupby(["model", "k"])["mae"].mean().unstack()
    mean_mse = auto.groupby(["model", "k"])["mse"].mean().unstack()
    four = [m for m in FOUR if m in mean_mae.index]

    def ranking(table: pd.DataFrame) -> str:
        return "; ".join(f"k={k}: " + " < ".join(table.loc[four, k].sort_values().index)
                         for k in table.columns)

    still = sorted(set(auto.loc[~auto["stopped_improving"].astype(bool), "model"]))
    trained = _stopped_gate(still, "best epoch before the last), at every k", "all stopped")
    every_k = "one-sided Welch over seeds at 5 %, Holm, at every k"
    return [
        Claim("CGLSTM has the lowest MAE of the four models at every k (separated from each "
              "over seeds, Holm-corrected, at every k)", "§6.4.1, Table 6.4",
              partial(cglstm_lowest_error_at_every_k, results, "mae"), min_budget="smoke",
              gate=trained, detail=lambda: ranking(mean_mae), kind="finding",
              tolerance=every_k),
        Claim("CGLSTM has the lowest MSE of the four models at every k (same test)",
              "§6.4.1, Table 6.5", partial(cglstm_lowest_error_at_every_k, results, "mse"),
              min_budget="smoke", gate=trained, detail=lambda: ranking(mean_mse),
              kind="finding", tolerance=every_k),
        *reductions.up_to_claims(
            partial(cglstm_mae_reduction_up_to, results),
            partial(thesis_mae_reduction_up_to, published), stated, table="Table 6.4",
            baselines="the LSTM's and the GRU's", gate=trained,
            thesis_shown=lambda: reductions.shown_reductions(reductions.table_reductions(
                published, CGLSTM, NAMED))),
    ]


def table_6_6_timing_tolerance(published: pd.DataFrame) -> float:
    """The tolerance of Table 6.6's timing ranking (GRU < CGLSTM < Transformer), derived so
    that the thesis' own wall-clocks pass it: half their smallest step
    (:func:`~thesis_lib.statistics.evidence.smallest_step`; 1.21 × and 1.32 × the GRU's are
    9.4 % apart, so 4.7 %). A fixed 10 % would leave the thesis' own numbers inconclusive.
    ``published``: the thesis' Table 6.6 with ``model`` (our display names) and ``x_gru``."""
    x = published.set_index("model")["x_gru"].astype(float)
    return 0.5 * evidence.smallest_step(x.to_dict(), [[GRU], [CGLSTM], [TRANSFORMER]])


def table_6_6_claims(results: pd.DataFrame, ours: pd.DataFrame, published: pd.DataFrame
                     ) -> list[Claim]:
    """Table 6.6's claims (§6.4.2) on the long run's *results* (one row per model and seed)
    and the notebook's per-model means *ours* (``final_training_loss``, and ``x_gru``, the
    wall-clock as a multiple of the GRU's); the thesis' table *published* (``model``,
    ``x_gru``) sets the timing tolerance (:func:`table_6_6_timing_tolerance`)."""
    loss, ratio = ours["final_training_loss"], ours["x_gru"]
    timing = table_6_6_timing_tolerance(published)
    said = published.set_index("model")["x_gru"].astype(float)
    recurrent_models = [m for m in RECURRENT if m in loss.index]
    return [
        Claim("The Transformer reaches the lowest final training loss (separated over seeds; "
              "the thesis ran one)", "§6.4.2, Table 6.6",
              partial(transformer_lowest_final_loss, results), min_budget="smoke",
              detail=lambda: " < ".join(loss.sort_values().index), kind="finding",
              tolerance="one-sided Welch over seeds at 5 %, Holm over the rivals"),
        Claim("CGLSTM has the lowest final loss of the recurrent models (same test)",
              "§6.4.2", partial(cglstm_lowest_recurrent_final_loss, results),
              min_budget="smoke",
              detail=lambda: ", ".join(f"{m} {loss[m]:.2e}" for m in recurrent_models),
              kind="finding", tolerance="one-sided Welch over seeds at 5 %, Holm"),
        Claim("CGLSTM takes longer than the GRU but less than the Transformer (each step at "
              "least half the thesis' own smallest step apart: single wall-clock times)",
              "§6.4.2", partial(cglstm_time_between_gru_and_transformer, results,
                                tolerance=timing), min_budget="small",
              detail=lambda: f"CGLSTM {ratio.get(CGLSTM, np.nan):.2f} × GRU, Transformer "
                             f"{ratio.get(TRANSFORMER, np.nan):.2f} × GRU (thesis "
                             f"{said[CGLSTM]:.2f} × "
                             f"and {said[TRANSFORMER]:.2f} ×)",
              kind="finding", tolerance=f"each step ≥ {100 * timing:.1f} % apart (half the "
                                        "thesis' smallest step)"),
    ]
