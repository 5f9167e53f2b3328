"""Chapter 7's comparison (thesis_lib.experiments.ch7_comparison): training every kind of model,
testing it through the harness, and the Tables 7.3–7.6 / Figs 7.11–7.12 reductions."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from stable_baselines3.common.noise import NormalActionNoise

from thesis_lib.agents.horizon import SET_B, AdaptiveHorizon, FixedHorizon
from thesis_lib.experiments import ch7_comparison as C
from thesis_lib.experiments.ch7_comparison import findings as K
from thesis_lib.experiments.ch7_comparison import tables as CT
from thesis_lib.workbook import thesis
from thesis_lib.workbook.animation import record_episode
from thesis_lib.workbook.budgets import preset
from thesis_lib.workbook.registry import REGISTRY

SMOKE = preset("tables_7_3_7_4", "smoke")


def test_unknown_model_lists_the_valid_ones(tmp_path):
    with pytest.raises(ValueError, match="unknown model.*'sacc'.*valid: sac, ppo"):
        C.train_model("sacc", C.ENVIRONMENTS["lunarlander"], 10, 0, tmp_path, SMOKE)


def test_registry_offers_exactly_the_built_models():
    for artefact in ("tables_7_3_7_4", "tables_7_5_7_6"):
        param = {p.name: p for p in REGISTRY.get(artefact).params}["models"]
        assert tuple(param.choices) == tuple(C.MODELS) and param.default is None
        for budget in ("smoke", "small", "full"):  # None: every model but at medium
            assert preset(artefact, budget).models == tuple(C.MODELS)


def test_horizon_rules():
    assert C.horizon_rule("sac_cglstm_adaptive", SMOKE) == AdaptiveHorizon(SET_B)
    assert C.horizon_rule("sac_cglstm_fixed", {"fixed_horizon": 8}) == FixedHorizon(8)


def test_every_thesis_row_has_a_name_we_use():
    for t in ("table_7_3", "table_7_4", "table_7_5", "table_7_6"):
        rows = C.thesis_rows(thesis.load(t))
        assert set(C.MODELS.values()) <= set(rows.index), t
        assert set(C.TABLE_COLUMNS) >= set(rows.columns), t


def test_td3_gets_gaussian_action_noise_and_reloads(tmp_path):
    env = C.ENVIRONMENTS["lunarlander"]
    first = C.train_model("td3", env, 150, 0, tmp_path, SMOKE)
    assert isinstance(first.agent.action_noise, NormalActionNoise)
    assert first.train_seconds > 0 and list(first.curve.columns) == ["step", "return"]
    again = C.train_model("td3", env, 150, 0, tmp_path, SMOKE)
    assert again.train_seconds == first.train_seconds  # loaded, not retrained


def test_hybrid_is_tested_with_noise_under_its_wrapper(tmp_path):
    env = C.ENVIRONMENTS["lunarlander"]
    trained = C.train_model("sac_cglstm_adaptive", env, 250, 0, tmp_path, SMOKE)
    assert trained.run is not None and trained.name.endswith("(Adaptive Prediction Horizon)")
    noisy = trained.evaluate(2, seed=100, noise_std=0.085)
    again = trained.evaluate(2, seed=100, noise_std=0.085)
    clean = trained.evaluate(2, seed=100)
    assert list(noisy["model"].unique()) == [trained.name]
    pd.testing.assert_series_equal(noisy["return"], again["return"])
    assert not np.allclose(noisy["return"], clean["return"])
    # the look-ahead runs inside the wrapper's step and is counted as inference
    assert (noisy["inference_ms"] > noisy["simulation_ms"]).all()
    # the watched episode is the table's episode 0: same reset, noise and actions
    watched = record_episode(trained.agent, trained.test_env(0.085, seed=100,
                                                             render_mode="rgb_array"), seed=100)
    assert watched.total_return == pytest.approx(noisy["return"].iloc[0])
    assert watched.length == noisy["length"].iloc[0] and "horizon" in watched.captions[-1]


def test_per_seed_table_by_hand():
    def ep(model, seed, ret, length, success):
        return {"model": model, "train_seed": seed, "return": ret, "length": length,
                "success": success, "inference_ms": 1.0, "simulation_ms": 2.0,
                "seconds": 36.0}

    rows = pd.DataFrame([ep("PPO", 0, 1.0, 10, True), ep("SAC", 1, -1.0, 30, False),
                         ep("SAC", 0, 3.0, 20, True), ep("SAC", 0, 1.0, 40, False)])
    table = C.per_seed_table(rows)
    pairs = list(zip(table["model"], table["seed"], strict=True))
    assert pairs == [("SAC", 0), ("SAC", 1), ("PPO", 0)]
    sac0 = table.iloc[0]
    assert sac0["success_rate_pct"] == 50 and sac0["avg_return"] == 2.0
    assert sac0["avg_path_length"] == 20 and sac0["computational_efficiency_h"] == 0.02
    assert np.isnan(table.iloc[1]["avg_path_length"])
    assert set(C.TABLE_COLUMNS) <= set(table.columns)


def test_curve_band_by_hand():
    a = pd.DataFrame({"step": [10, 20], "return": [0.0, 2.0]})
    b = pd.DataFrame({"step": [5, 20], "return": [4.0, 4.0]})
    band = CT.curve_band([a, b], steps=20, smooth=1, points=4)  # grid 5, 10, 15, 20
    assert list(band["step"]) == [5, 10, 15, 20]
    assert band["mean"][0] == band["min"][0] == 4.0  # a has not finished an episode yet
    assert band["mean"][2] == pytest.approx((1.0 + 4.0) / 2)
    assert band["min"][3] == 2.0 and band["max"][3] == 4.0
    empty = CT.curve_band([a.iloc[:0]], steps=20, smooth=1, points=4)
    assert empty["mean"].isna().all()


def test_dreamer_is_trained_reloaded_and_tested_through_the_harness(tmp_path):
    env = C.ENVIRONMENTS["litesocnav"]
    trained = C.train_model("dreamer_cglstm", env, 120, 0, tmp_path, SMOKE)
    assert trained.agent.cell == "cglstm"
    rows = trained.evaluate(2, seed=5)
    assert list(rows["model"].unique()) == ["DreamerV3 + CGLSTM"] and len(rows) == 2
    again = C.train_model("dreamer_cglstm", env, 120, 0, tmp_path, SMOKE)
    assert again.train_seconds == trained.train_seconds  # loaded, not retrained
    pd.testing.assert_frame_equal(again.evaluate(2, seed=5)[["return", "length"]],
                                  rows[["return", "length"]])


def test_full_budget_is_the_thesis_setting():
    """§7.4.3: batch 64 and hidden 256 for every model, five seeds."""
    for table in (C.LUNARLANDER, C.LITESOCNAVGYM):
        full = table["full"]
        assert full.seeds == 5
        assert full.sac.batch_size == 64
        assert all(C.baseline_kwargs(a, full)["policy_kwargs"]["net_arch"] == [256, 256]
                   for a in C.SB3_BASELINES)
        assert full.dreamer.batch_size == 64 and full.dreamer.deter == 256
        assert full.predictor["hidden"] == 256 and full.trainer["batch_size"] == 64
    assert (C.LUNARLANDER["full"].steps, C.LITESOCNAVGYM["full"].steps) == (500_000, 5_000_000)


def test_the_competence_gate_reads_the_best_models_success():
    import pandas as pd

    episodes = pd.DataFrame({"model": ["SAC"] * 4 + ["PPO"] * 4,
                             "success": [True, True, False, True, False, False, False, True]})
    assert K.best_success(episodes) == ("SAC", 0.75)
    assert K.best_success(episodes.iloc[:0]) == ("none", 0.0)
    per_seed = pd.DataFrame({"model": ["SAC", "SAC", "PPO"], "seed": [0, 1, 0],
                             "avg_return": [1.0, 2.0, 3.0]})
    assert {k: v.tolist() for k, v in K.by_model(per_seed, "avg_return").items()} == {
        "SAC": [1.0, 2.0], "PPO": [3.0]}


def test_competence_needs_half_of_enough_test_episodes():
    import pandas as pd

    good = pd.DataFrame({"model": "SAC", "success": [True] * 15 + [False] * 5})
    assert K.competent(good)[0] and "75 % of 20" in K.competent(good)[1]
    assert not K.competent(good.iloc[:10])[0]  # too few episodes to say
    assert not K.competent(good.assign(success=False))[0]
    assert not K.competent(good.iloc[:0])[0]


def test_readings_and_what_the_noise_does_to_them():
    def ep(model, landed, rest, crashed, step):
        return {"model": model, "landed": landed, "at_rest": rest, "crashed": crashed,
                "timed_out": not (rest or crashed), "touchdown": step is not None,
                "inside_flags": step is not None, "touchdown_step": step or np.nan,
                "length": 300 if rest else 1000, "return": 100.0}

    clean = pd.DataFrame([ep("SAC", True, True, False, 150), ep("SAC", True, True, False, 170)])
    noisy = pd.DataFrame([ep("SAC", True, False, False, 140), ep("SAC", False, False, True, None)])
    readings = CT.readings_table({"noise-free": clean, "noisy": noisy})
    assert list(readings["test"]) == ["noise-free", "noisy"]
    assert readings["landed (%)"].tolist() == [100.0, 50.0]
    assert readings["touchdown step (landed)"].tolist() == [160.0, 140.0]
    effect = CT.noise_effect(readings).set_index("reading")
    assert effect.loc["at_rest", "change"] == -100.0 and effect.loc["crashed", "noisy"] == 50.0
    assert CT.noise_effect(CT.readings_table({})).empty


def test_timing_ratios_compare_models_not_machines():
    per_seed = pd.DataFrame({"model": ["SAC", "SAC", "PPO", "PPO"], "seed": [0, 1, 0, 1],
                             "avg_inference_time_ms": [1.0, 2.0, 0.5, 1.0],
                             "avg_simulation_time_ms": [1.0, 1.0, 1.0, 1.0]})
    thesis_rows = pd.DataFrame({"avg_inference_time_ms": [6.0, 3.0],
                                "avg_simulation_time_ms": [12.0, 12.0]}, index=["SAC", "PPO"])
    r = CT.timing_ratios(per_seed, thesis_rows).set_index(["model", "metric"])
    row = r.loc[("PPO", "avg_inference_time_ms / SAC's")]
    assert row["ours"] == 0.5 and row["thesis"] == 0.5 and row["seeds"] == 2
    assert set(CT.machine_bound(["SAC"])) == {("SAC", c) for c in CT.MACHINE_BOUND}
