"""Chapter 5's experiment plumbing: settings per agent, the agent cache, the test tables and
the Pareto check."""

from __future__ import annotations

import pandas as pd
import pytest
import torch

from thesis_lib.agents import sb3_runs
from thesis_lib.envs.socnav import SOCNAV_V1
from thesis_lib.envs.socnav.metrics import NINE_METRICS, dominated_by
from thesis_lib.experiments import ch5_world_model_agents as W
from thesis_lib.world_models import VAE, LSTMWorldModel
from thesis_lib.world_models.latent import WorldModel


def test_hyperparameters_follow_the_author_per_model():
    base = W.hyperparameters("vanilla")
    assert base["gamma"] == 0.99 and base["policy_kwargs"]["net_arch"] == [512, 128]
    maspm = W.hyperparameters("maspm", net_arch=(128, 128))
    assert maspm["gamma"] == 0.98 and maspm["policy_kwargs"]["net_arch"] == [128, 128]
    two = W.hyperparameters("2stepahead")
    assert two["policy_kwargs"]["optimizer_class"] is torch.optim.AdamW
    assert W.hyperparameters("maspm", use_author_overrides=False)["gamma"] == 0.99


def test_agents_are_declared_per_input_trunk_and_seed_and_keyed_by_the_world_model(
        tmp_path, monkeypatch):
    preset = {"agent": W.AgentTraining(steps=120, learning_starts=32, train_freq=4),
              "world_model": W.SETTINGS["smoke"].world_model}
    runs = [W.declare(b, s, preset, tmp_path, net_arch=arch) for b in ("vanilla", "maspm")
            for s in (0, 1) for arch in ((512, 128), (128, 128))]
    assert len({r.checkpoint for r in runs}) == 8 and len({r.name for r in runs}) == 8
    assert all(r.checkpoint.parent == tmp_path and r.steps == 120 for r in runs)
    assert W.declare("vanilla", 0, preset, tmp_path).kwargs["world_model_settings"] is None
    assert W.declare("maspm", 0, preset, tmp_path).checkpoint == runs[4].checkpoint  # stable

    torch.manual_seed(0)
    wm = WorldModel(VAE(SOCNAV_V1.obs_size).eval(), LSTMWorldModel(16).eval())
    wm.lstm_run = type("Run", (), {"key": "abc"})()
    ckpt = runs[4].checkpoint
    model = W.train_agent("maspm", wm, preset, 0, checkpoint=ckpt)
    assert model.num_timesteps >= 120 and sb3_runs.training_seconds(ckpt) > 0
    curve = sb3_runs.training_curve(ckpt)
    assert list(curve.columns) == ["step", "return", "length", "outcome"]

    def no_training(*args, **kwargs):
        raise AssertionError("a trained agent must be loaded, not retrained")

    monkeypatch.setattr("stable_baselines3.dqn.dqn.DQN.learn", no_training)
    again = W.train_agent("maspm", wm, preset, 0, checkpoint=ckpt)
    obs = torch.zeros(1, 80)
    with torch.no_grad():
        assert torch.equal(model.q_net(obs), again.q_net(obs))
    wm.lstm_run.key = "retrained"  # another world model: the agent's key changes
    with pytest.raises(AssertionError, match="must be loaded"):
        W.train_agent("maspm", wm, preset, 0, checkpoint=ckpt)
    with pytest.raises(ValueError, match="unknown agent input"):
        W.declare("dreamer", 0, preset, tmp_path)


def test_evaluation_tables_have_the_nine_metrics_per_episode():
    table = W.evaluate_controller("SFM", 3)
    assert len(table) == 3 and set(NINE_METRICS) <= set(table.columns)
    assert (table["agent"] == "SFM").all()
    assert table["outcome"].notna().all()
    with pytest.raises(ValueError, match="unknown controller"):
        W.evaluate_controller("joystick", 1)


def test_pareto_check():
    means = pd.DataFrame({"success": [0.9, 0.5, 0.9], "human_collision": [0.1, 0.3, 0.05]},
                         index=["a", "b", "c"])
    dirs = {"success": +1, "human_collision": -1}
    assert dominated_by(means, dirs) == {"a": ["c"], "b": ["a", "c"], "c": []}
    tie = pd.DataFrame({"success": [0.5, 0.5]}, index=["x", "y"])
    assert dominated_by(tie, {"success": +1}) == {"x": [], "y": []}  # equal is not better


def test_the_chapter_5_gate_compares_the_best_agent_with_a_random_policy():
    from thesis_lib.experiments import ch5_world_model_agents as W

    random_rows = W.evaluate_random(3)
    assert len(random_rows) == 3 and {"success", "cumulative_reward"} <= set(random_rows)
    again = W.evaluate_random(3)
    pd.testing.assert_frame_equal(random_rows, again)  # the same episodes, reproducibly
    ok, shown = W.learned({"DQN": 0.7, "MASPM": -0.9}, random_return=-0.95)
    assert ok and "DQN ends at 0.700" in shown
    assert not W.learned({"DQN": -0.6}, random_return=-0.95)[0]
