"""Test-time observation noise (thesis §7.6.2: σ = 0.085 on LunarLander's noisy tables).

Its own module, apart from the evaluation harness: the hybrids' trainer builds its test
env with it, so a change to how test episodes are scored does not retrain them.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np


class ObservationNoise(gym.ObservationWrapper):
    """Adds ``N(0, std²)`` to every observation; the generator is reseeded on
    ``reset(seed=...)``, so a noisy evaluation is reproducible."""

    def __init__(self, env: gym.Env, std: float):
        super().__init__(env)
        if not std >= 0:
            raise ValueError(f"noise std must be >= 0, got {std}")
        self.std, self.rng = float(std), np.random.default_rng()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.rng = np.random.default_rng([seed, 7])
        return super().reset(seed=seed, options=options)

    def observation(self, observation):
        noisy = observation + self.rng.normal(0.0, self.std, np.shape(observation))
        return noisy.astype(np.asarray(observation).dtype)
