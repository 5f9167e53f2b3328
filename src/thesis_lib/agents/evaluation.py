"""Chapter 7's evaluation harness (thesis §7.5, Tables 7.3–7.6): greedy test episodes of
any agent with SB3's ``predict(obs, state, episode_start, deterministic)`` face (recurrent
agents such as DreamerV3 carry their state through it), per-episode rows, and the table's
summary.

Timing: ``inference_ms`` is the agent's time per step, ``simulation_ms`` the environment's.
An env wrapper that acts for the agent inside ``step`` (the predictive look-ahead of SAC +
CGLSTM) reports that time in a cumulative ``agent_seconds`` attribute; it is moved from
simulation to inference.

Success: in ``LunarLander-v3`` the reading of :mod:`thesis_lib.agents.landing` (by default
*landed*: both legs down at the end and no crash, path length the steps to the first two-leg
touchdown; *at rest*, gymnasium's terminal +100, is recorded beside it); in the
social-navigation envs, ``info["outcome"] == "success"``. Observation noise (σ = 0.085 for
the thesis' noisy LunarLander tables) is added at test time only, by
:class:`~thesis_lib.agents.observation_noise.ObservationNoise`, from its own seeded
generator; the outcome is read from the simulator, not from the noisy observation.
"""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

from thesis_lib.agents import landing, metrics
from thesis_lib.agents.observation_noise import ObservationNoise

LANDED_REWARD = 100.0  # gymnasium's LunarLander reward when the lander comes to rest


def succeeded(reward: float, terminated: bool, info: dict[str, Any]) -> bool:
    """Whether an episode that just ended was a success by its last step alone: the
    social-navigation envs' ``info["outcome"]``, else LunarLander's *at rest* reading
    (:mod:`thesis_lib.agents.landing` reads *landed*, which needs the whole episode)."""
    if "outcome" in info:
        return info["outcome"] == "success"
    return bool(terminated and reward == LANDED_REWARD)


def _mean_finite(values: list[float]) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def evaluate(agent, env: gym.Env, /, episodes: int, seed: int, noise_std: float = 0.0,
             deterministic: bool = True, **labels: Any) -> pd.DataFrame:
    """``episodes`` greedy episodes (episode ``i`` reset with ``seed + i``), one row each:
    ``labels``, episode, return, length, success, ``path_length`` (the steps counted as
    the path of a success), the milliseconds per step spent in the agent
    (``inference_ms``) and in the environment (``simulation_ms``), and the episode's mean
    policy entropy (``entropy``) where the env reports one per step in ``info["entropy"]``
    (the predictive wrapper of chapter 7 does; NaN otherwise). In LunarLander the rows also
    carry :data:`thesis_lib.agents.landing.COLUMNS`, and ``success`` is the default
    reading. :func:`evaluate_steps` gives the same episodes with a row per step too."""
    return evaluate_steps(agent, env, episodes, seed, noise_std, deterministic, **labels)[0]


def evaluate_steps(agent, env: gym.Env, /, episodes: int, seed: int, noise_std: float = 0.0,
                   deterministic: bool = True, **labels: Any
                   ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """:func:`evaluate`'s episode rows, and one row per step: ``labels``, episode, step
    (1 for the first), the step's ``inference_ms`` (the agent's time, look-ahead included),
    and ``entropy`` and ``horizon`` where the env reports them (NaN otherwise)."""
    if noise_std and hasattr(env, "agent_seconds"):
        raise ValueError("observation noise must reach the agent's own wrapper from inside: "
                         "build the env with the noise under it (AdaptiveRun.test_env) and "
                         "pass noise_std=0")
    if noise_std:
        env = ObservationNoise(env, noise_std)
    lander = landing.is_lunar_lander(env)
    rows, per_step = [], []
    for i in range(episodes):
        t0 = time.perf_counter()
        agent0 = getattr(env, "agent_seconds", 0.0)
        obs, _ = env.reset(seed=seed + i)
        reset_agent = getattr(env, "agent_seconds", 0.0) - agent0
        ret, steps, state, done, entropies = 0.0, 0, None, False, []
        infer, sim = reset_agent, time.perf_counter() - t0 - reset_agent
        log = landing.LandingLog(env) if lander else None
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
            if log is not None:
                log.step(steps, terminated, truncated)
            per_step.append({**labels, "episode": i, "step": steps,
                             "inference_ms": 1e3 * (t1 - t0 + in_env),
                             "entropy": entropies[-1],
                             "horizon": float(info.get("horizon", np.nan))})
        row = {**labels, "episode": i, "return": ret, "length": steps,
               "success": succeeded(float(reward), terminated, info),
               "path_length": float(steps),
               "inference_ms": 1e3 * infer / steps, "simulation_ms": 1e3 * sim / steps,
               "seconds": infer + sim, "entropy": _mean_finite(entropies)}
        if log is not None:
            row.update(log.outcome())
        rows.append(row)
    return landing.with_reading(pd.DataFrame(rows)), pd.DataFrame(per_step)


def summarise(episodes: pd.DataFrame) -> dict[str, float]:
    """The columns of Tables 7.3–7.6 from per-episode rows: success rate (%), average
    return, average successful path length (of ``path_length``, else ``length``), the
    Eq. 7.6 score (0 for no success: its efficiency term needs a successful path),
    inference and simulation ms per step, and the evaluation's total hours. Another
    LunarLander reading: ``summarise(with_reading(rows, "at_rest"))``
    (:func:`thesis_lib.agents.landing.with_reading`)."""
    path_length = episodes["path_length"] if "path_length" in episodes else episodes["length"]
    rate = metrics.success_rate(episodes["success"])
    path = metrics.average_successful_path_length(path_length, episodes["success"])
    # Eq. 7.6 for a run that never succeeded: 0.7 · 0 %, and no path to be efficient on
    weighted = (float(metrics.weighted_success_efficiency(rate, path))
                if np.isfinite(path) else 0.0)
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
