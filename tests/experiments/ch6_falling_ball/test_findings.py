"""The FallingBall findings (§6.3–6.4.2) hold, fail and stay inconclusive on constructed
results, as the notebooks' verdict cells call them."""

from __future__ import annotations

import pandas as pd
import pytest

from thesis_lib.experiments.ch6_falling_ball import findings as claims
from thesis_lib.statistics.claims import evaluate
from thesis_lib.statistics.evidence import FAILS, HOLDS, INCONCLUSIVE
from thesis_lib.statistics.reductions import up_to_figures
from thesis_lib.workbook import thesis

LSTM, GRU, TRANSFORMER, CGLSTM = "Vanilla LSTM", "GRU", "Transformer Model", "CGLSTM"
CELL = "CGLSTM (causal cell)"
SEEDS = (0, 1, 2)
JITTER = (0.98, 1.0, 1.02)  # per seed, so the seeds have a spread


def per_seed(values: dict[str, float], column: str, seeds=SEEDS, **fixed) -> list[dict]:
    """One row per model and seed: ``values[model]`` times a small per-seed jitter."""
    return [{"model": m, "seed": s, column: v * JITTER[s % 3], **fixed}
            for m, v in values.items() for s in seeds]


# --- Fig 6.2 -------------------------------------------------------------------------------

def sizes(full_share: float) -> pd.DataFrame:
    return pd.DataFrame({"dataset": ["balanced", "unbalanced", "full"],
                         "bounce_share": [0.5, full_share, full_share]})


def test_bounces_under_represented():
    assert claims.bounces_under_represented(sizes(0.12)) is True
    assert claims.bounces_under_represented(sizes(0.5)) is False  # "fewer than half"
    assert claims.bounces_under_represented(sizes(0.7)) is False


# --- Fig 6.9 -------------------------------------------------------------------------------

def fig_6_9_results(reductions: list[float], val: dict[str, float] | None = None
                    ) -> pd.DataFrame:
    """Two models trained on the balanced and the unbalanced set, one seed per entry of
    ``reductions`` (% lower test error after balancing); validation losses ``val`` on the
    balanced set (the unbalanced set's have CGLSTM worst, and must not count)."""
    val = val or {GRU: 2.0, CGLSTM: 1.0}
    rows = []
    for seed, cut in enumerate(reductions):
        for model in val:
            unbalanced = 1.0 + 0.1 * seed
            balanced = unbalanced * (1 - cut / 100)
            for ds, err in (("balanced", balanced), ("unbalanced", unbalanced)):
                loss = val[model] * JITTER[seed % 3] if ds == "balanced" else (
                    9.0 if model == CGLSTM else 1.0)
                rows.append({"dataset": ds, "model": model, "seed": seed,
                             "final_val_loss": loss, "test_mae_k1": err,
                             "test_mse_k1": err ** 2})
    return pd.DataFrame(rows)


def test_balancing_lowers_error_holds_fails_and_is_inconclusive():
    near = fig_6_9_results([24.0, 25.0, 27.0])
    assert claims.balancing_lowers_error(near, 25.0).verdict == HOLDS
    within_band = fig_6_9_results([31.0, 32.0, 33.0])  # misses 25, inside 25 ± 10
    assert claims.balancing_lowers_error(within_band, 25.0).verdict == HOLDS
    worse = fig_6_9_results([-6.0, -5.0, -4.0])  # balancing hurt
    assert claims.balancing_lowers_error(worse, 25.0).verdict == FAILS
    straddling = fig_6_9_results([36.0, 40.0, 44.0])  # misses 25, crosses 35
    assert claims.balancing_lowers_error(straddling, 25.0).verdict == INCONCLUSIVE
    one_seed = fig_6_9_results([25.0])
    assert claims.balancing_lowers_error(one_seed, 25.0).verdict == INCONCLUSIVE


def test_balancing_lowers_error_reads_the_metric_and_the_band():
    r = fig_6_9_results([24.0, 25.0, 26.0])  # MSE falls by 1 - 0.75² ≈ 44 %
    assert claims.balancing_lowers_error(r, 15.0, metric="mse").verdict == FAILS
    assert claims.balancing_lowers_error(r, 44.0, metric="mse").verdict == HOLDS
    assert claims.balancing_lowers_error(r, 5.0, band=10.0).verdict == FAILS
    assert claims.balancing_lowers_error(r, 5.0, band=30.0).verdict == HOLDS


def test_balancing_lowers_error_without_both_sets_is_inconclusive():
    r = fig_6_9_results([24.0, 25.0, 26.0])
    only_balanced = r[r["dataset"] == "balanced"]
    assert claims.balancing_lowers_error(only_balanced, 25.0).verdict == INCONCLUSIVE


def test_cglstm_lowest_validation_loss():
    assert claims.cglstm_lowest_validation_loss(
        fig_6_9_results([25.0] * 3, {GRU: 2.0, LSTM: 1.5, CGLSTM: 1.0})).verdict == HOLDS
    assert claims.cglstm_lowest_validation_loss(
        fig_6_9_results([25.0] * 3, {GRU: 0.5, LSTM: 1.5, CGLSTM: 1.0})).verdict == FAILS
    assert claims.cglstm_lowest_validation_loss(
        fig_6_9_results([25.0], {GRU: 2.0, CGLSTM: 1.0})).verdict == INCONCLUSIVE
    assert claims.cglstm_lowest_validation_loss(  # no CGLSTM
        fig_6_9_results([25.0] * 3, {GRU: 2.0, LSTM: 1.0})).verdict == INCONCLUSIVE


# --- Figs 6.3-6.8 --------------------------------------------------------------------------

def panels(share: dict[str, dict[str, float]], seeds=SEEDS) -> pd.DataFrame:
    """``share[dataset][model]``: the share of predictions within the tolerance."""
    return pd.DataFrame([{**row, "dataset": ds} for ds, per_model in share.items()
                         for row in per_seed(per_model, "within_tolerance", seeds)])


def test_cglstm_predictions_match_best():
    good = {ds: {CGLSTM: 0.9, GRU: 0.5, LSTM: 0.6} for ds in ("balanced", "full")}
    assert claims.cglstm_predictions_match_best(panels(good)).verdict == HOLDS
    beaten = {**good, "full": {CGLSTM: 0.5, GRU: 0.9, LSTM: 0.6}}
    assert claims.cglstm_predictions_match_best(panels(beaten)).verdict == FAILS
    one_seed = panels(good, seeds=(0,))  # as the notebook draws them
    assert claims.cglstm_predictions_match_best(one_seed).verdict == INCONCLUSIVE
    alone = panels({"balanced": {CGLSTM: 0.9}})
    assert claims.cglstm_predictions_match_best(alone).verdict == INCONCLUSIVE


# --- Table 6.3 -----------------------------------------------------------------------------

def timings(ms: dict[str, float]) -> pd.DataFrame:
    return pd.DataFrame({"model": list(ms), "prediction_time_s": [v / 1e3 for v in ms.values()]})


THESIS_MS = {LSTM: 1.08, GRU: 0.91, TRANSFORMER: 14.17, CGLSTM: 3.25, CELL: 5.0}


def test_prediction_time_ranking():
    assert claims.prediction_time_ranking(timings(THESIS_MS)).verdict == HOLDS
    slow_gru = {**THESIS_MS, GRU: 5.0}  # GRU slower than CGLSTM, by more than 10 %
    assert claims.prediction_time_ranking(timings(slow_gru)).verdict == FAILS
    close = {**THESIS_MS, CGLSTM: 1.15}  # above the LSTM, but within 10 %
    assert claims.prediction_time_ranking(timings(close)).verdict == INCONCLUSIVE
    assert claims.prediction_time_ranking(timings(close), tolerance=0.01).verdict == HOLDS
    no_transformer = {m: v for m, v in THESIS_MS.items() if m != TRANSFORMER}
    assert claims.prediction_time_ranking(timings(no_transformer)).verdict == INCONCLUSIVE


# --- Table 6.6 -----------------------------------------------------------------------------

def long_run(loss: dict[str, float], seconds: dict[str, float] | None = None,
             seeds=SEEDS) -> pd.DataFrame:
    rows = pd.DataFrame(per_seed(loss, "final_training_loss", seeds))
    seconds = seconds or dict.fromkeys(loss, 100.0)
    return rows.assign(wall_clock_s=rows["model"].map(seconds))


THESIS_LOSS = {LSTM: 3.26e-4, GRU: 3.26e-4, TRANSFORMER: 1.26e-4, CGLSTM: 3.18e-4}


def test_transformer_lowest_final_loss():
    assert claims.transformer_lowest_final_loss(
        long_run({**THESIS_LOSS, CGLSTM: 2.0e-4})).verdict == HOLDS
    assert claims.transformer_lowest_final_loss(
        long_run({**THESIS_LOSS, GRU: 0.5e-4})).verdict == FAILS
    assert claims.transformer_lowest_final_loss(  # one seed, as the thesis ran
        long_run(THESIS_LOSS, seeds=(0,))).verdict == INCONCLUSIVE
    assert claims.transformer_lowest_final_loss(
        long_run({GRU: 1e-4, CGLSTM: 2e-4})).verdict == INCONCLUSIVE


def test_cglstm_lowest_recurrent_final_loss_ignores_the_transformer():
    lead = {**THESIS_LOSS, CGLSTM: 2.0e-4}  # the Transformer is lower still: not a rival
    assert claims.cglstm_lowest_recurrent_final_loss(long_run(lead)).verdict == HOLDS
    assert claims.cglstm_lowest_recurrent_final_loss(
        long_run({**THESIS_LOSS, LSTM: 1.0e-4})).verdict == FAILS
    # the thesis' 3.18e-4 against 3.26e-4 is inside a 2 % per-seed jitter
    assert claims.cglstm_lowest_recurrent_final_loss(
        long_run(THESIS_LOSS)).verdict == INCONCLUSIVE


def test_cglstm_time_between_gru_and_transformer():
    def verdict(s: dict[str, float], **kw) -> str:
        return claims.cglstm_time_between_gru_and_transformer(
            long_run(THESIS_LOSS, {LSTM: 100.0, **s}), **kw).verdict

    assert verdict({GRU: 100.0, CGLSTM: 130.0, TRANSFORMER: 200.0}) == HOLDS
    assert verdict({GRU: 100.0, CGLSTM: 80.0, TRANSFORMER: 200.0}) == FAILS
    # the thesis' own 1.21 × and 1.32 ×: the second step is under 10 %
    assert verdict({GRU: 100.0, CGLSTM: 121.0, TRANSFORMER: 132.0}) == INCONCLUSIVE
    assert verdict({GRU: 100.0, CGLSTM: 121.0, TRANSFORMER: 132.0}, tolerance=0.05) == HOLDS
    no_gru = long_run({CGLSTM: 1.0, TRANSFORMER: 1.0}, {CGLSTM: 1.0, TRANSFORMER: 2.0})
    assert claims.cglstm_time_between_gru_and_transformer(no_gru).verdict == INCONCLUSIVE


# --- Tables 6.4/6.5 ------------------------------------------------------------------------

def k_step(mae: dict[int, dict[str, float]], seeds=SEEDS) -> pd.DataFrame:
    """``mae[k][model]`` on all test windows in the autoregressive reading (MSE: its
    square), and rows that must not count: the direct reading and the bounce-ahead subset
    with CGLSTM worst, and a causal-cell row better than every model."""
    rows = []
    for k, per_model in mae.items():
        worst = max(per_model.values()) * 10
        for mode, subset, errs in (
                ("autoregressive", "all", {**per_model, CELL: min(per_model.values()) / 10}),
                ("direct", "all", {**per_model, CGLSTM: worst}),
                ("autoregressive", "bounce ahead", {**per_model, CGLSTM: worst})):
            rows += per_seed(errs, "mae", seeds, k=k, mode=mode, subset=subset)
    out = pd.DataFrame(rows)
    return out.assign(mse=out["mae"] ** 2)


LEADS = {CGLSTM: 1.0, GRU: 2.0, LSTM: 2.0, TRANSFORMER: 1.5}


@pytest.mark.parametrize("metric", ["mae", "mse"])
def test_cglstm_lowest_error_at_every_k(metric):
    def verdict(mae, seeds=SEEDS) -> str:
        return claims.cglstm_lowest_error_at_every_k(k_step(mae, seeds), metric).verdict

    assert verdict({1: LEADS, 10: LEADS}) == HOLDS
    assert verdict({1: LEADS, 10: {**LEADS, TRANSFORMER: 0.5}}) == FAILS  # beaten at k = 10
    assert verdict({1: LEADS, 10: {**LEADS, TRANSFORMER: 1.01}}) == INCONCLUSIVE  # level
    assert verdict({1: LEADS}, seeds=(0,)) == INCONCLUSIVE
    assert verdict({1: {m: v for m, v in LEADS.items() if m != CGLSTM}}) == INCONCLUSIVE


# --- the headline's "up to x % lower MAE", on Table 6.4's models --------------------------

def test_cglstm_mae_reduction_up_to_reads_the_largest_reduction_against_each():
    """The largest reduction over k decides, against the LSTM and the GRU only (the
    Transformer is not named); the direct reading and the subsets do not count."""
    def verdict(mae, seeds=SEEDS) -> str:
        return claims.cglstm_mae_reduction_up_to(k_step(mae, seeds), 30.0).verdict

    near = {CGLSTM: 0.7, GRU: 1.0, LSTM: 1.0, TRANSFORMER: 0.1}  # 30 % at k = 10
    assert verdict({1: {**near, CGLSTM: 0.95}, 10: near}) == HOLDS
    assert verdict({1: LEADS, 10: near}) == FAILS  # 50 % at k = 1: the largest
    assert verdict({1: {**near, CGLSTM: 0.75}, 10: {**near, CGLSTM: 0.76}}) == INCONCLUSIVE
    assert verdict({10: near}, seeds=(0,)) == INCONCLUSIVE
    assert claims.cglstm_mae_reduction_up_to(k_step({1: {CGLSTM: 1.0, GRU: 2.0}}), 30.0
                                             ).detail == "not run: Vanilla LSTM"


def test_the_thesis_own_table_6_4_is_far_beyond_every_stated_figure():
    published = thesis.load("table_6_4")  # the largest reductions: 86.5 % and 88.9 % (k = 5)
    assert not any(claims.thesis_mae_reduction_up_to(published, x) for x in (30, 50, 5))
    assert claims.thesis_mae_reduction_up_to(published, 87.0)
    shrunk = published.assign(mae_k5=published["mae_k5"].where(
        published["model"] != CGLSTM, 1.5e-4), mae_k1=published["mae_k1"].where(
        published["model"] != CGLSTM, 1.2e-4))  # now 27 % and 31 % at k = 1 / k = 3
    assert claims.thesis_mae_reduction_up_to(shrunk.drop(columns=["mae_k3", "mae_k10"]), 30.0)


def test_tables_6_4_6_5_claims_state_each_figure_with_its_thesis_check():
    said = thesis.load("prose_headline_claims")
    built = claims.tables_6_4_6_5_claims(k_step({1: LEADS, 10: LEADS}).assign(
        stopped_improving=True), stated=up_to_figures(said), published=thesis.load("table_6_4"))
    verdicts = evaluate(built, "small")
    shown = {v.claim: v.verdict for v in verdicts}
    assert sum("CGLSTM's MAE is up to 30 % lower" in c for c in shown) == 1
    thesis_checks = [v for v in verdicts if v.kind == "consistency"]
    assert [v.verdict for v in thesis_checks] == [FAILS] * 3
    assert "Vanilla LSTM 86.5 % (mae_k5), GRU 88.9 % (mae_k5)" in thesis_checks[0].detail
