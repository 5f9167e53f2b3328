"""A ``Monitor``-style wrapper: one tidy row per finished episode.

    env = EpisodeRecorder(gym.make("LiteSocNavGym-v0"), agent="SAC")
    ... run episodes ...
    env.frame()  # DataFrame: agent, episode, seed, outcome, success, path_length, ...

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
