"""A ``Monitor``-style wrapper: one tidy row per finished episode.

    env = EpisodeRecorder(gym.make("LiteSocNavGym-v0"), agent="SAC")
    ... run episodes ...
    env.frame()  # DataFrame: agent, episode, seed, outcome, success, path_length, ...

    record_test_episodes(model, SocNavEnv(), episodes=50, seed=10_000, frame="world")

Every per-episode metric of :mod:`thesis_lib.envs.socnav.metrics` becomes a column.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import pandas as pd


class EpisodeRecorder(gym.Wrapper):
    def __init__(self, env: gym.Env, **labels: Any):
        super().__init__(env)
        self.labels, self.rows = labels, []
        self._seed: int | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self._seed = seed if seed is not None else self._seed
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "metrics" in info:
            self.rows.append({**self.labels, "episode": len(self.rows), "seed": self._seed,
                              **info["metrics"]})
        return obs, reward, terminated, truncated, info

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame(self.rows)


def record_test_episodes(model: Any, /, env: gym.Env, episodes: int, seed: int,
                         deterministic: bool = True, **labels: Any) -> pd.DataFrame:
    """``episodes`` test episodes of ``model`` (SB3's ``predict`` face; episode ``i`` reset
    with seed ``seed + i``), one row each: ``labels`` (which may name the ``agent``),
    episode, seed, the env's ``info["metrics"]`` when it reports them (SocNav envs), and
    always ``return`` and ``length``."""
    recorder, rows = EpisodeRecorder(env, **labels), []
    for i in range(episodes):
        obs, _ = recorder.reset(seed=seed + i)
        ret, length, done, info = 0.0, 0, False, {}
        while not done:
            action, _ = model.predict(obs, deterministic=deterministic)
            obs, r, terminated, truncated, info = recorder.step(action)
            ret, length, done = ret + float(r), length + 1, terminated or truncated
        row = dict(recorder.rows[-1]) if "metrics" in info else {**labels, "seed": seed + i}
        rows.append({**row, "episode": i, "return": ret, "length": length})
    return pd.DataFrame(rows)
