"""Chapter 7's evaluation harness: success, noise, per-episode rows and the table summary."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import thesis_lib.envs  # noqa: F401  (registers LiteSocNavGym-v0)
from thesis_lib.agents.evaluation import ObservationNoise, evaluate, succeeded, summarise


class Constant:
    """An agent that always takes the same action."""

    def __init__(self, action):
        self.action = action

    def predict(self, obs, deterministic=True):
        return self.action, None


def test_success_readings():
    assert succeeded(100.0, True, {})  # LunarLander: at rest
    assert not succeeded(-100.0, True, {})  # crashed
    assert not succeeded(100.0, False, {})  # cut by the time limit
    assert succeeded(-0.3, True, {"outcome": "success"})  # SocNav reports its outcome
    assert not succeeded(1.0, True, {"outcome": "human_collision"})


def test_noise_is_seeded_and_zero_noise_is_identity():
    env = gym.make("LunarLander-v3", continuous=True)
    clean, _ = env.reset(seed=3)
    a, _ = ObservationNoise(gym.make("LunarLander-v3", continuous=True), 0.085).reset(seed=3)
    b, _ = ObservationNoise(gym.make("LunarLander-v3", continuous=True), 0.085).reset(seed=3)
    np.testing.assert_array_equal(a, b)
    assert 0.01 < np.abs(a - clean).mean() < 0.2
    same, _ = ObservationNoise(gym.make("LunarLander-v3", continuous=True), 0.0).reset(seed=3)
    np.testing.assert_array_equal(same, clean)
    with pytest.raises(ValueError, match="noise std"):
        ObservationNoise(env, -1.0)


def test_evaluate_rows_are_reproducible():
    agent = Constant(np.zeros(2, np.float32))
    a = evaluate(agent, gym.make("LunarLander-v3", continuous=True), 3, seed=10,
                 noise_std=0.085, agent="constant")
    b = evaluate(agent, gym.make("LunarLander-v3", continuous=True), 3, seed=10,
                 noise_std=0.085, agent="constant")
    assert list(a["episode"]) == [0, 1, 2] and (a["agent"] == "constant").all()
    pd.testing.assert_series_equal(a["return"], b["return"])
    assert (a["inference_ms"] > 0).all() and (a["simulation_ms"] > 0).all()
    assert a["success"].dtype == bool
    soc = evaluate(Constant(np.array([1.0, 0.0], np.float32)), gym.make("LiteSocNavGym-v0"),
                   2, seed=0)
    assert len(soc) == 2 and soc["length"].min() >= 1


def test_summary_by_hand():
    episodes = pd.DataFrame({"return": [1.0, -1.0, 2.0, 0.0], "length": [10, 50, 30, 40],
                             "success": [True, False, True, False],
                             "inference_ms": [1.0, 2.0, 1.0, 2.0],
                             "simulation_ms": [0.5, 0.5, 0.5, 0.5],
                             "seconds": [360.0, 360.0, 360.0, 360.0]})
    s = summarise(episodes)
    assert s["success_rate"] == 50.0 and s["average_return"] == 0.5
    assert s["average_successful_path_length"] == 20.0
    assert s["weighted_score"] == pytest.approx(0.7 * 50 + 0.3 / 20)
    assert s["inference_ms_per_step"] == pytest.approx((10 + 100 + 30 + 80) / 130)
    assert s["simulation_ms_per_step"] == pytest.approx(0.5)
    assert s["evaluation_hours"] == pytest.approx(0.4)
    none = summarise(episodes.assign(success=False))
    assert np.isnan(none["average_successful_path_length"]) and np.isnan(none["weighted_score"])
