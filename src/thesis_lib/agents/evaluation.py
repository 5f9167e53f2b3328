"""Chapter 7's evaluation harness (thesis §7.5, Tables 7.3–7.6): greedy test episodes of
any agent with SB3's ``predict(obs, state, episode_start, deterministic)`` face (recurrent
agents such as DreamerV3 carry their state through it), per-episode rows, and the table's
summary.

Timing: ``inference_ms`` is the agent's time per step, ``simulation_ms`` the environment's.
An env wrapper that acts for the agent inside ``step`` (the predictive look-ahead of SAC +
CGLSTM) reports that time in a cumulative ``agent_seconds`` attribute; it is moved from
simulation to inference.

Success (spec decision): in ``LunarLander-v3``, the episode ends with the lander at rest
(gymnasium's terminal +100 landing reward, not a crash or leaving the screen); in the
social-navigation envs, ``info["outcome"] == "success"``. Observation noise (σ = 0.085 for
the thesis' noisy LunarLander tables) is added at test time only, by
:class:`~thesis_lib.agents.observation_noise.ObservationNoise`, from its own seeded generator.
"""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

from thesis_lib.agents import metrics
from thesis_lib.agents.observation_noise import ObservationNoise

LANDED_REWARD = 100.0  # gymnasium's LunarLander reward when the lander comes to rest


def succeeded(reward: float, terminated: bool, info: dict[str, Any]) -> bool:
    """Whether an episode that just ended was a success (see the module docstring)."""
    if "outcome" in info:
        return info["outcome"] == "success"
    return bool(terminated and reward == LANDED_REWARD)


def _mean_finite(values: list[float]) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def evaluate(agent, env: gym.Env, /, episodes: int, seed: int, noise_std: float = 0.0,
             deterministic: bool = True, **labels: Any) -> pd.DataFrame:
    """``episodes`` greedy episodes (episode ``i`` reset with ``seed + i``), one row each:
    ``labels``, episode, return, length, success, and the milliseconds per step spent in
    the agent (``inference_ms``) and in the environment (``simulation_ms``), and the
    episode's mean policy entropy (``entropy``) where the env reports one per step in
    ``info["entropy"]`` (the predictive wrapper of chapter 7 does; NaN otherwise)."""
    if noise_std and hasattr(env, "agent_seconds"):
        raise ValueError("observation noise must reach the agent's own wrapper from inside: "
                         "build the env with the noise under it (AdaptiveRun.test_env) and "
                         "pass noise_std=0")
    if noise_std:
        env = ObservationNoise(env, noise_std)
    rows = []
    for i in range(episodes):
        t0 = time.perf_counter()
        agent0 = getattr(env, "agent_seconds", 0.0)
        obs, _ = env.reset(seed=seed + i)
        reset_agent = getattr(env, "agent_seconds", 0.0) - agent0
        ret, steps, state, done, entropies = 0.0, 0, None, False, []
        infer, sim = reset_agent, time.perf_counter() - t0 - reset_agent
        while not done:
            t0 = time.perf_counter()
            action, state = agent.predict(obs, state=state, episode_start=np.array([steps == 0]),
                                          deterministic=deterministic)
            t1 = time.perf_counter()
            agent0 = getattr(env, "agent_seconds", 0.0)
            obs, reward, terminated, truncated, info = env.step(action)
            in_env = getattr(env, "agent_seconds", 0.0) - agent0
            sim += time.perf_counter() - t1 - in_env
            infer += t1 - t0 + in_env
            ret, steps, done = ret + float(reward), steps + 1, terminated or truncated
            entropies.append(float(info.get("entropy", np.nan)))
        rows.append({**labels, "episode": i, "return": ret, "length": steps,
                     "success": succeeded(float(reward), terminated, info),
                     "inference_ms": 1e3 * infer / steps, "simulation_ms": 1e3 * sim / steps,
                     "seconds": infer + sim, "entropy": _mean_finite(entropies)})
    return pd.DataFrame(rows)


def summarise(episodes: pd.DataFrame) -> dict[str, float]:
    """The columns of Tables 7.3–7.6 from per-episode rows: success rate (%), average
    return, average successful path length, the Eq. 7.6 score, inference and simulation
    ms per step, and the evaluation's total hours."""
    rate = metrics.success_rate(episodes["success"])
    path = metrics.average_successful_path_length(episodes["length"], episodes["success"])
    weighted = (float(metrics.weighted_success_efficiency(rate, path))
                if np.isfinite(path) else float("nan"))
    steps = episodes["length"].sum()
    return {"success_rate": rate, "average_return": metrics.average_return(episodes["return"]),
            "average_successful_path_length": path, "weighted_score": weighted,
            "inference_ms_per_step": float((episodes["inference_ms"] * episodes["length"]).sum()
                                           / steps),
            "simulation_ms_per_step": float((episodes["simulation_ms"] * episodes["length"])
                                            .sum() / steps),
            "evaluation_hours": float(episodes["seconds"].sum() / 3600)}


class RandomAgent:
    """A uniformly random policy with SB3's ``predict`` face (the baseline of a learning
    curve); its action space is seeded once, so its episodes are reproducible."""

    def __init__(self, action_space: gym.Space, seed: int = 0):
        self.action_space = action_space
        self.action_space.seed(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.action_space.sample(), None


def trajectories(agent, env: gym.Env, episodes: int, seed: int, length: int,
                 deterministic: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The first ``length`` steps of ``episodes`` episodes (episode ``i`` reset with
    ``seed + i``) as ``obs [N, length, O]`` and ``actions [N, length, ...]`` (``actions[t]``
    taken at ``obs[t]``); episodes that end sooner are left out, so ``N ≤ episodes``."""
    obs_out, act_out = [], []
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        o, a, state, done = [obs], [], None, False
        while not done and len(a) < length:
            action, state = agent.predict(obs, state=state, episode_start=np.array([not a]),
                                          deterministic=deterministic)
            obs, _, terminated, truncated, _ = env.step(action)
            a.append(action)
            o.append(obs)
            done = terminated or truncated
        if len(a) == length:
            obs_out.append(np.asarray(o[:length]))
            act_out.append(np.asarray(a))
    if not obs_out:
        shape = env.observation_space.shape
        return np.zeros((0, length, *shape), np.float32), np.zeros((0, length))
    return np.stack(obs_out), np.stack(act_out)
