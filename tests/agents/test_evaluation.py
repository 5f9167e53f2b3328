"""Chapter 7's evaluation harness: success, noise, per-episode rows and the table summary."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch

import thesis_lib.envs  # noqa: F401  (registers LiteSocNavGym-v0)
from thesis_lib.agents.evaluation import evaluate, succeeded, summarise
from thesis_lib.agents.observation_noise import ObservationNoise


class Constant:
    """An agent that always takes the same action."""

    def __init__(self, action):
        self.action = action

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.action, None


class Counting(Constant):
    """A recurrent stand-in: its state counts the steps since the episode started."""

    def __init__(self, action):
        super().__init__(action)
        self.seen: list[int] = []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        state = 0 if state is None or episode_start[0] else state + 1
        self.seen.append(state)
        return self.action, state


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


class ReportsEntropy(gym.Wrapper):
    """Reports a known entropy per step (NaN on the first, as a wrapper not yet predicting)."""

    def reset(self, **kwargs):
        self.t = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.t += 1
        entropy = float("nan") if self.t == 1 else float(self.t)
        return obs, reward, terminated, truncated, {**info, "entropy": entropy}


def test_episode_entropy_is_the_mean_of_the_reported_steps():
    agent = Constant(np.zeros(2, np.float32))
    plain = evaluate(agent, gym.make("LunarLander-v3", continuous=True), 2, seed=0)
    assert plain["entropy"].isna().all()  # no entropy reported: none made up
    rows = evaluate(agent, ReportsEntropy(gym.make("LunarLander-v3", continuous=True)), 2,
                    seed=0)
    for n, entropy in zip(rows["length"], rows["entropy"], strict=True):
        assert entropy == pytest.approx(np.mean(np.arange(2, n + 1)))  # steps 2..n


def test_recurrent_state_is_carried_and_reset_per_episode():
    agent = Counting(np.zeros(2, np.float32))
    rows = evaluate(agent, gym.make("LunarLander-v3", continuous=True), 2, seed=0)
    first = rows["length"][0]
    assert agent.seen[:first] == list(range(first))
    assert agent.seen[first] == 0 and len(agent.seen) == rows["length"].sum()


def test_noise_outside_a_predictive_wrapper_is_refused():
    env = gym.make("LunarLander-v3", continuous=True)
    env.agent_seconds = 0.0  # what a wrapper acting for the agent exposes
    with pytest.raises(ValueError, match="noise must reach"):
        evaluate(Constant(np.zeros(2, np.float32)), env, 1, seed=0, noise_std=0.085)


def test_steps_rows_match_the_episodes():
    from thesis_lib.agents.evaluation import evaluate_steps

    env = ReportsEntropy(gym.make("LunarLander-v3", continuous=True))
    episodes, steps = evaluate_steps(Constant(np.zeros(2, np.float32)), env, 2, seed=0,
                                     model="m")
    assert len(steps) == episodes["length"].sum() and (steps["model"] == "m").all()
    first = steps[steps["episode"] == 0]
    assert list(first["step"]) == list(range(1, episodes["length"][0] + 1))
    assert np.isnan(first["entropy"].iloc[0]) and first["entropy"].iloc[1] == 2.0
    assert first["horizon"].isna().all() and (steps["inference_ms"] > 0).all()
    # the episode's inference per step is at least its steps' (the reset's look-ahead adds);
    # equal when the reset adds nothing, so up to the rounding of a mean times a count
    total = episodes["inference_ms"][0] * episodes["length"][0]
    assert total >= first["inference_ms"].sum() * (1 - 1e-12)


def test_look_ahead_counts_as_inference_adaptive_vs_fixed_in_one_run():
    """The same SAC and predictor tested with fixed-8 and with the adaptive rule: the
    look-ahead shows up in inference time, and the adaptive rule at low entropy (horizon
    1) costs less than fixed-8. The work is counted exactly (horizons used); the times are
    each the least of three alternating tries, since a loaded machine only ever adds
    time to a try."""
    from stable_baselines3 import SAC

    from thesis_lib.agents.horizon import SET_B, AdaptiveHorizon, FixedHorizon
    from thesis_lib.agents.predictive_wrapper import PredictiveHorizonWrapper
    from thesis_lib.agents.predictor import SequencePredictor

    base = gym.make("LunarLander-v3", continuous=True)
    pred = SequencePredictor(8, 2, window=8, hidden=32)
    sac = SAC("MlpPolicy", PredictiveHorizonWrapper(base, pred), seed=0,
              policy_kwargs={"net_arch": [16]})
    with torch.no_grad():  # a confident actor: entropy near 0 → set B's horizon 1
        sac.actor.log_std.bias.fill_(-10.0)
    def per_step_ms(rows: pd.DataFrame) -> float:
        return float((rows["inference_ms"] * rows["length"]).sum() / rows["length"].sum())

    rules = {"fixed8": FixedHorizon(8), "adaptive": AdaptiveHorizon(SET_B), "plain": None}
    ms: dict[str, list[float]] = {name: [] for name in rules}
    for _ in range(3):
        for name, rule in rules.items():
            if rule is None:  # no look-ahead: the wrapper is not attached to the agent
                ms[name].append(per_step_ms(evaluate(sac, PredictiveHorizonWrapper(base, pred),
                                                     2, seed=0)))
                continue
            env = PredictiveHorizonWrapper(gym.make("LunarLander-v3", continuous=True), pred,
                                           rule, seed=0).attach(sac)
            rows = evaluate(sac, env, 2, seed=0)
            assert env.agent_seconds > env.timing.total_s > 0
            ms[name].append(per_step_ms(rows))
            assert rows["entropy"].notna().all()  # the wrapper reports the policy's entropy
            assert set(env.horizon_counts) == {8 if name == "fixed8" else 1}
            if name == "adaptive":
                assert (rows["entropy"] < rule.breaks[0]).all()  # in set B's lowest bin
    least = {name: min(times) for name, times in ms.items()}
    assert least["plain"] < least["adaptive"] < least["fixed8"], ms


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
    # Eq. 7.6 scores a run that never succeeded 0 (it keeps its seed in the means)
    assert np.isnan(none["average_successful_path_length"]) and none["weighted_score"] == 0.0
    # the path of a success is ``path_length`` where the rows carry one
    touchdown = summarise(episodes.assign(path_length=[4.0, np.nan, 6.0, np.nan]))
    assert touchdown["average_successful_path_length"] == 5.0


def test_random_agent_and_trajectories_are_reproducible():
    from thesis_lib.agents.evaluation import RandomAgent, trajectories

    env = gym.make("CartPole-v1")
    obs, acts = trajectories(RandomAgent(env.action_space, seed=1), env, 6, seed=0, length=8)
    again, acts2 = trajectories(RandomAgent(env.action_space, seed=1), env, 6, seed=0,
                                length=8)
    assert obs.shape[1:] == (8, 4) and acts.shape[1:] == (8,) and 1 <= len(obs) <= 6
    np.testing.assert_array_equal(obs, again)
    np.testing.assert_array_equal(acts, acts2)
    first, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs[0, 0], first)  # seed 0: episode 0 outlasts 8 steps
    none, _ = trajectories(RandomAgent(env.action_space), env, 2, seed=0, length=600)
    assert none.shape == (0, 600, 4)  # CartPole-v1 ends at 500 steps
