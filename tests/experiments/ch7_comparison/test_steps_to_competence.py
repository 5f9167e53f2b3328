"""Steps to competence of the SB3 baselines in either chapter-7 environment
(``benchmarks/steps_to_competence.py``, issue 35): the file's migration, the per-algorithm
competence a LiteSocNavGym ``medium`` is to be sized by, and tiny real measurements."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import repo_scripts

from thesis_lib.experiments import ch7_adaptive_horizon as H
from thesis_lib.experiments.ch7_comparison import competence as K
from thesis_lib.experiments.ch7_comparison.findings import COMPETENCE, COMPETENCE_EPISODES

OLD_COLUMNS = ["config", "seed", "step", "success_rate", "mean_return", "train_seconds",
               "machine", "measured"]


def _benchmark():
    return repo_scripts.load("benchmarks/steps_to_competence.py")


def _old_file(path, measured="2026-12-15"):
    """A file as the benchmark wrote it before the env and algo columns."""
    pd.DataFrame({"config": ["thesis", "thesis", "zoo"], "seed": 0, "step": [10, 20, 10],
                  "success_rate": [0.1, 0.9, 0.5], "mean_return": [-1.0, 2.0, 0.5],
                  "train_seconds": [1.0, 2.0, 1.5], "machine": "vm", "measured": measured},
                 columns=OLD_COLUMNS).to_csv(path, index=False)
    return path


def _socnav_rows(algo, rates, episodes=COMPETENCE_EPISODES, seed=0, env="litesocnav"):
    return pd.DataFrame({"env": env, "algo": algo, "config": K.config_label(algo),
                         "seed": seed, "step": 10_000 * np.arange(1, len(rates) + 1),
                         "success_rate": rates, "episodes": episodes})


# -- the file: one for every env and algorithm, an old one read with its meaning -----------
def test_a_file_without_env_and_algo_is_lunarlander_sac_at_rest(tmp_path):
    table = H.read_steps_to_competence(_old_file(tmp_path / "stc.csv"))
    assert list(table.columns) == list(H.STEPS_TO_COMPETENCE_COLUMNS)
    assert (table["env"] == "lunarlander").all() and (table["algo"] == "sac").all()
    assert (table["success_reading"] == "at_rest").all()  # measured before "landed"
    assert table["episodes"].isna().all() and table["train_cpu_s"].isna().all()
    assert list(table["success_rate"]) == [0.1, 0.9, 0.5]  # the numbers untouched
    assert H.read_steps_to_competence(tmp_path / "stc.csv", env="litesocnav").empty
    assert H.read_steps_to_competence(tmp_path / "missing.csv").empty


def test_an_old_row_measured_after_the_landed_reading_is_an_error(tmp_path):
    with pytest.raises(ValueError, match="landed or at rest"):
        H.read_steps_to_competence(_old_file(tmp_path / "stc.csv", measured="2026-12-20"))


def test_the_published_rows_of_lunarlander_sac_keep_their_meaning():
    table = H.read_steps_to_competence(env="lunarlander", algo="sac")
    old = table[table["config"].isin(["thesis", "zoo"])]
    assert not old.empty and (old["success_reading"] == "at_rest").all()


def test_save_migrates_the_file_and_replaces_only_its_own_run(tmp_path):
    bench, out = _benchmark(), _old_file(tmp_path / "stc.csv")
    row = {"env": "litesocnav", "algo": "ppo", "config": K.config_label("ppo"), "seed": 0,
           "step": 1024, "success_rate": 0.25, "success_reading": "goal", "episodes": 20,
           "mean_return": 0.1, "train_cpu_s": 1.0, "train_seconds": 2.0, "machine": "vm",
           "measured": "2027-01-01"}
    bench.save([row], out)
    bench.save([{**row, "step": 2048}], out)  # the same run again: replaces its rows
    table = pd.read_csv(out)
    assert list(table.columns) == bench.COLUMNS
    assert list(table["step"][table["env"] == "litesocnav"]) == [2048]
    old = table[table["env"] == "lunarlander"]
    assert len(old) == 3 and (old["algo"] == "sac").all()
    assert list(old["success_rate"]) == [0.1, 0.9, 0.5]


def test_steps_to_competence_is_per_env_and_algorithm():
    rows = pd.concat([_socnav_rows("sac", [0.9, 0.9]), _socnav_rows("ppo", [0.9, 0.1]),
                      _socnav_rows("sac", [0.1, 0.1], env="lunarlander")])
    steps = H.steps_to_competence(rows).set_index(["env", "algo"])["competent_from_step"]
    assert steps["litesocnav", "sac"] == 10_000
    assert np.isnan(steps["litesocnav", "ppo"]) and np.isnan(steps["lunarlander", "sac"])


# -- LiteSocNavGym's competence per algorithm: the chapter-7 gate ---------------------------
def test_baseline_competence_needs_the_gate_twice_in_a_row():
    rates = [0.2, COMPETENCE, 0.3, COMPETENCE, 0.8]
    rows = pd.concat([_socnav_rows("sac", rates), _socnav_rows("ppo", [0.1, 0.4, 0.45]),
                      _socnav_rows("sac", [0.9, 0.9], env="lunarlander")])
    steps = K.baseline_steps_to_competence("litesocnav", rows)
    assert set(steps["env"]) == {"litesocnav"}
    got = steps.set_index("algo")
    assert got.loc["sac", "competent_from_step"] == 40_000  # holds: 4th and 5th tests
    assert got.loc["sac", "last_step_tested"] == 50_000
    assert np.isnan(got.loc["ppo", "competent_from_step"])  # fails: never at the gate
    assert got.loc["sac", "config"] == K.config_label("sac")


def test_baseline_competence_counts_no_test_on_too_few_episodes():
    rows = _socnav_rows("sac", [1.0, 1.0], episodes=COMPETENCE_EPISODES - 1)
    assert np.isnan(K.baseline_steps_to_competence("litesocnav", rows)
                    .iloc[0]["competent_from_step"])
    assert K.baseline_steps_to_competence("litesocnav", rows, episodes=1).iloc[0][
        "competent_from_step"] == 10_000


def test_a_budget_config_is_labelled_by_its_settings():
    assert K.config_label("sac") == K.config_label("sac", "medium") != K.config_label("ppo")
    assert K.config_label("sac").startswith("medium-")
    assert K.config_label("sac", "small") != K.config_label("sac")


# -- the benchmark: medium's settings as the batch's trainer hands them to SB3 --------------
@pytest.mark.parametrize("algo", ["sac", "ppo", "td3", "ddpg"])
def test_a_medium_run_builds_what_the_comparison_trains(algo):
    model, label = _benchmark().build("litesocnav", algo, "medium", 0, max_steps=5_000)
    kwargs = K.measured_kwargs(algo)
    assert label == K.config_label(algo)
    assert model.batch_size == kwargs["batch_size"]
    assert model.policy_kwargs["net_arch"] == kwargs["policy_kwargs"]["net_arch"] == [256, 256]
    if algo == "ppo":
        assert model.n_steps == kwargs["n_steps"] and model.gamma == kwargs["gamma"]
    else:
        assert model.learning_starts == kwargs["learning_starts"]
        assert model.buffer_size == 5_000  # capped at the steps, as sb3_runs.train does
    if algo in ("td3", "ddpg"):
        assert np.allclose(model.action_noise._sigma, kwargs["action_noise_std"])


def test_lunarlanders_own_configs_are_sac_on_lunarlander_only():
    bench = _benchmark()
    with pytest.raises(ValueError, match="LunarLander SAC"):
        bench.check_run("litesocnav", "sac", "zoo")
    with pytest.raises(ValueError, match="LunarLander SAC"):
        bench.check_run("lunarlander", "ppo", "thesis")
    with pytest.raises(ValueError, match="unknown config"):
        bench.check_run("litesocnav", "sac", "huge")


def test_the_command_line_defaults_per_env():
    bench = _benchmark()
    a, d = bench.parse(["--env", "litesocnav", "--algos", "sac", "ppo", "--jobs", "2"])
    assert a.algos == ["sac", "ppo"] and d["configs"] == ["medium"]
    assert d["episodes"] == COMPETENCE_EPISODES and d["gate"] == COMPETENCE
    assert d["max_steps"] == 500_000 and d["every"] == 10_000
    _, lunar = bench.parse(["--every", "5000"])
    assert lunar["configs"] == ["thesis", "zoo"] and lunar["gate"] == 0.9
    assert lunar["every"] == 5_000 and lunar["episodes"] == 10


def test_a_tiny_litesocnav_sac_measurement_tests_and_stops_at_the_gate(tmp_path):
    out = tmp_path / "stc.csv"
    rows = _benchmark().measure("medium", 0, max_steps=600, every=100, episodes=2, gate=0.0,
                                confirm=2, out=out, env="litesocnav", algo="sac")
    assert [r["step"] for r in rows] == [100, 200]  # two tests in a row at a gate of 0
    table = pd.read_csv(out)
    assert list(table.columns) == list(H.STEPS_TO_COMPETENCE_COLUMNS)
    assert list(table["step"]) == [100, 200] and set(table["algo"]) == {"sac"}
    assert set(table["config"]) == {K.config_label("sac")}
    assert set(table["success_reading"]) == {"goal"} and set(table["episodes"]) == {2}
    assert (table["train_cpu_s"].diff().dropna() >= 0).all()


def test_a_tiny_litesocnav_ppo_measurement_tests_on_rollout_boundaries(tmp_path):
    bench, out = _benchmark(), tmp_path / "stc.csv"
    rows = bench.measure("medium", 0, max_steps=300, every=150, episodes=2, gate=1.01,
                         confirm=2, out=out, env="litesocnav", algo="ppo")
    assert [r["step"] for r in rows] == [1_024]  # medium's one rollout
    # smoke's rollouts of 128: the first boundary at or past 150, 300, then the end (400)
    rows = bench.measure("smoke", 0, max_steps=400, every=150, episodes=2, gate=1.01,
                         confirm=2, out=out, env="litesocnav", algo="ppo")
    assert [r["step"] for r in rows] == [256, 384, 512]
    table = pd.read_csv(out)
    assert set(table["config"]) == {K.config_label("ppo"), K.config_label("ppo", "smoke")}
    assert table["success_rate"].between(0, 1).all()
