"""The SocNavGym prediction findings (§6.4.9) of
:mod:`thesis_lib.experiments.ch6_socnav_prediction`, as checks on the results of its
notebook ``ch6_table_6_9_socnav_prediction``: Table 6.9 (MAE at every horizon k, time per
prediction) and Fig 6.14 (the overlap of predicted and actual futures).

The results are tidy rows, one per model, seed (and horizon ``k``): ``errors`` (``mae``),
``overlap`` (``iou``, Fig 6.14's overlap score) and ``pred_times``
(``prediction_time_s``), each ``model`` named as ``ch6_socnav_prediction.DISPLAY`` names
it. The claims compare the thesis' four models (:data:`FOUR`); our extra rows (the causal
cell, the no-change forecast) are left out.
Every function returns an :class:`~thesis_lib.statistics.evidence.Outcome`: *holds*,
*fails*, or *inconclusive* when the seeds do not separate what the claim compares or a
model the claim names was not run. This module is on the workbook floor, apart from the
trainer's, so an edit here keeps every cached predictor (a trainer's key covers the modules
it imports). :func:`table_6_9_claims` states the notebook's claims with these checks.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial
from typing import Any

import pandas as pd

from thesis_lib.experiments.ch6_socnav_prediction import DISPLAY
from thesis_lib.statistics import evidence, intervals, reductions
from thesis_lib.statistics.claims import Claim, Gate
from thesis_lib.training import stopped_improving

#: Table 6.9's four models, as the results name them.
FOUR = tuple(DISPLAY[n] for n in ("lstm", "gru", "transformer", "cglstm"))
#: The baselines the headline's "up to x % lower MAE" names that Table 6.9 has (not its
#: RAU).
NAMED = (DISPLAY["lstm"], DISPLAY["gru"])
#: "About x % above GRU's": the ratio of prediction times within ±5 points of 1 + x / 100.
TIME_BAND = 0.05


def four_models(results: pd.DataFrame) -> list[str]:
    """Which of Table 6.9's four models ``results`` has rows for (in :data:`FOUR`'s
    order)."""
    present = set(results["model"])
    return [m for m in FOUR if m in present]


def _ran(results: pd.DataFrame, *names: str) -> bool:
    four = four_models(results)
    return set(names) <= set(four) and len(four) > 1


def not_run() -> evidence.Outcome:
    """The verdict on a claim whose model was not run: inconclusive."""
    return evidence.Outcome(evidence.INCONCLUSIVE, "a model the claim names was not run")


def time_ratios(pred_times: pd.DataFrame) -> pd.Series:
    """CGLSTM's time per prediction over GRU's, per seed (empty unless both were run)."""
    if not {"CGLSTM", "GRU"} <= set(four_models(pred_times)):
        return pd.Series(dtype=float)
    t = pred_times.set_index("seed")
    return (t.loc[t["model"] == "CGLSTM", "prediction_time_s"]
            / t.loc[t["model"] == "GRU", "prediction_time_s"])


def _best_at_every_k(results: pd.DataFrame, model: str, value: str, lower: bool
                     ) -> evidence.Outcome:
    if not _ran(results, model):
        return not_run()
    four = results[results["model"].isin(four_models(results))]
    return evidence.best_at_every(four, model, over="k", by="model", value=value, lower=lower)


# ----- the thesis' claims, as checks on results ----
def lowest_mae_at_every_k(errors: pd.DataFrame, model: str = "CGLSTM") -> evidence.Outcome:
    """§6.4.9, Table 6.9: the CGLSTM has the lowest MAE of the four models at every horizon
    k. Holds when the seeds separate it from each rival at every k (one-sided Welch at 5 %,
    Holm-corrected over the rivals), fails when a rival is separated ahead of it at some k,
    inconclusive otherwise or when it was not run."""
    return _best_at_every_k(errors, model, "mae", lower=True)


def fastest_predictor(pred_times: pd.DataFrame, model: str = "GRU") -> evidence.Outcome:
    """§6.4.9, Table 6.9: the GRU is the fastest of the four predictors. Holds when its time
    per prediction is separated below every rival's over seeds (one-sided Welch at 5 %,
    Holm-corrected), fails when a rival is separated below it, inconclusive otherwise."""
    if not _ran(pred_times, model):
        return not_run()
    four = pred_times[pred_times["model"].isin(four_models(pred_times))]
    return evidence.best(evidence.per_seed_groups(four, "model", "prediction_time_s"),
                         model, lower=True)


def prediction_time_about(pred_times: pd.DataFrame, claimed_extra_pct: float,
                          band: float = TIME_BAND) -> evidence.Outcome:
    """§6.4.9: the CGLSTM's time per prediction is about ``claimed_extra_pct`` % above the
    GRU's. The per-seed ratio CGLSTM / GRU has a t-based 95 % interval over seeds: inside
    ±``band`` (5 points) of ``1 + claimed_extra_pct / 100`` holds, entirely
    outside that band fails, otherwise (or with one seed) inconclusive."""
    target = 1 + claimed_extra_pct / 100
    return evidence.about(*intervals.mean_interval(time_ratios(pred_times), low=0.0), target,
                          band=(target - band, target + band), what="CGLSTM / GRU")


def highest_overlap_at_every_k(overlap: pd.DataFrame, model: str = "CGLSTM"
                               ) -> evidence.Outcome:
    """§6.4.9, Fig 6.14: the CGLSTM's predictions overlap the actual future most (highest
    IoU) at every k, separated from each of the other three models over seeds at every k
    (one-sided Welch at 5 %, Holm-corrected)."""
    return _best_at_every_k(overlap, model, "iou", lower=False)


def lowest_overlap_at_every_k(overlap: pd.DataFrame, model: str = "Vanilla LSTM"
                              ) -> evidence.Outcome:
    """§6.4.9, Fig 6.14: the Vanilla LSTM's predictions overlap the actual future least
    (lowest IoU) at every k, separated from each of the other three models over seeds at
    every k (one-sided Welch at 5 %, Holm-corrected)."""
    return _best_at_every_k(overlap, model, "iou", lower=True)


def mae_reduction_up_to(errors: pd.DataFrame, stated: float) -> evidence.Outcome:
    """Abstract, §1.2.2, §8.1.2 (on Table 6.9's models): CGLSTM's MAE is "up to ``stated``
    % lower" than the LSTM's and the GRU's: against each, its largest reduction over k (of
    the mean over seeds) has a 95 % interval within a fifth of ``stated``
    (:func:`~thesis_lib.statistics.reductions.up_to`); inconclusive when a model was not
    run or with one seed."""
    return reductions.up_to(errors, "CGLSTM", NAMED, stated)


def thesis_mae_reduction_up_to(published: pd.DataFrame, stated: float) -> bool:
    """Whether the thesis' own Table 6.9 (``published``: ``model``, ``mae_k1`` ...) bears out
    "up to ``stated`` % lower MAE" against the LSTM and the GRU by the same rule
    (:func:`~thesis_lib.statistics.reductions.table_up_to`)."""
    return reductions.table_up_to(published, "CGLSTM", NAMED, stated)


def table_6_9_claims(errors: pd.DataFrame, overlap: pd.DataFrame, pred_times: pd.DataFrame,
                     fits: Mapping[tuple[str, int], Any], claimed_extra_pct: float,
                     thesis_time_ratio: float, *, stated: Mapping[str, float],
                     published: pd.DataFrame) -> list[Claim]:
    """Table 6.9's and Fig 6.14's claims (§6.4.9) on the notebook's *errors*, *overlap* and
    *pred_times*, gated on the four models' training having stopped improving (*fits*:
    (model key, seed) → a fit with its training ``history``). ``claimed_extra_pct``: the
    text's extra prediction time of the CGLSTM over the GRU; ``thesis_time_ratio``: the
    ratio the thesis' own table gives. For each of the headline's *stated* "up to x %" MAE
    reductions (section → x): its size on our errors and on the *published* Table 6.9."""
    mae = errors.groupby(["model", "k"])["mae"].mean().unstack()
    iou = overlap.groupby(["model", "k"])["iou"].mean().unstack()
    t = pred_times.groupby("model")["prediction_time_s"].mean()
    four = four_models(errors)  # Table 6.9's models, where they were run

    def ranking(table: pd.DataFrame, ascending: bool = True) -> str:
        return "; ".join(f"k={k}: " + (" < " if ascending else " > ").join(
            table.loc[four, k].sort_values(ascending=ascending).index) for k in table.columns)

    still = sorted({DISPLAY[n] for (n, _), f in fits.items()
                    if DISPLAY[n] in four and not stopped_improving(f.history)})
    trained = Gate("every model's validation loss had stopped improving (early stopping or a "
                   "best epoch before the last)", lambda: not still,
                   lambda: f"still improving: {', '.join(still)}" if still else "all stopped")
    every_k = "one-sided Welch over seeds at 5 %, Holm, at every k"
    return [
        Claim("CGLSTM has the lowest MAE of the four models at every k (separated from each "
              "over seeds, Holm-corrected, at every k)", "§6.4.9, Table 6.9",
              partial(lowest_mae_at_every_k, errors), min_budget="smoke", gate=trained,
              detail=lambda: ranking(mae), kind="finding", tolerance=every_k),
        Claim("GRU is the fastest of the four predictors (separated over seeds)",
              "§6.4.9, Table 6.9", partial(fastest_predictor, pred_times), min_budget="small",
              detail=lambda: ", ".join(f"{m} {1e3 * t[m]:.3f} ms" for m in four),
              kind="finding", tolerance="one-sided Welch over seeds at 5 %, Holm"),
        Claim(f"CGLSTM's time per prediction is about {claimed_extra_pct:g} % above GRU's "
              f"(ratio {1 + claimed_extra_pct / 100:.2f}, within ±5 points)", "§6.4.9",
              partial(prediction_time_about, pred_times, claimed_extra_pct),
              min_budget="small",
              detail=lambda: f"the thesis' own Table 6.9 gives {thesis_time_ratio:.1f} ×, not "
                             f"the text's {claimed_extra_pct:g} %", kind="finding",
              tolerance=f"95 % interval within ±{100 * TIME_BAND:g} points"),
        Claim("CGLSTM's predictions overlap the actual future most (highest IoU) at every k "
              "(separated over seeds)", "§6.4.9, Fig 6.14",
              partial(highest_overlap_at_every_k, overlap), min_budget="smoke", gate=trained,
              detail=lambda: ranking(iou, ascending=False), kind="finding", tolerance=every_k),
        Claim("The Vanilla LSTM's predictions overlap the actual future least at every k "
              "(separated over seeds)", "§6.4.9, Fig 6.14",
              partial(lowest_overlap_at_every_k, overlap), min_budget="smoke", gate=trained,
              detail=lambda: ranking(iou, ascending=False), kind="finding", tolerance=every_k),
        *reductions.up_to_claims(
            partial(mae_reduction_up_to, errors), partial(thesis_mae_reduction_up_to, published),
            stated, table="Table 6.9", baselines="the LSTM's and the GRU's", gate=trained,
            thesis_shown=lambda: reductions.shown_reductions(reductions.table_reductions(
                published, "CGLSTM", NAMED))),
    ]
