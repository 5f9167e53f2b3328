"""FallingBall-v0 (thesis §6.3): a ball falls and bounces on a floor it cannot see.

The observation is ``[x, y, vy]`` with ``x`` fixed at 0.5; the floor is not in it, so a
predictor has to infer where the bounce happens from the history. There is nothing to
control (one no-op action) and no reward: the environment exists to make trajectories
for next-state prediction. Dynamics, in this order, per step (the author's code):

    y  += 0.5 · vy
    vy  = clip(vy − 0.0008, −1, 1)
    if y − r ≤ floor:  y = floor + r,  vy = −0.8 · vy      (r = 0.2, floor = −1)

Episodes last 500 steps (``truncated``; a ball never terminates) and start at
``y0 ~ U[−0.8, 1.0)``, ``vy0 = −0.02``. :func:`step_dynamics` is the single definition,
used by the env and, vectorised over episodes, by the dataset builder.
"""

from __future__ import annotations

import numbers
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

X, GRAVITY, DT, RADIUS, FLOOR, RESTITUTION = 0.5, 0.0008, 0.5, 0.2, -1.0, 0.8
EPISODE_STEPS, Y0_RANGE, VY0 = 500, (-0.8, 1.0), -0.02


def step_dynamics(y: np.ndarray, vy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One step for any number of balls: new ``y``, new ``vy`` and whether each bounced."""
    y = y + DT * vy
    vy = np.clip(vy - GRAVITY, -1.0, 1.0)
    bounced = y - RADIUS <= FLOOR
    y = np.where(bounced, FLOOR + RADIUS, y)
    vy = np.where(bounced, -RESTITUTION * vy, vy)
    return y, vy, bounced


class FallingBallEnv(gym.Env):
    """The thesis' FallingBallEnv with the Gymnasium API. ``render_mode="rgb_array"``
    draws the ball (and the floor the agent never sees) into a ``size`` × ``size`` image
    (``size`` a positive int). Stepping after the episode's truncation, before
    ``reset()``, is refused (``RuntimeError``)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, render_mode: str | None = None, size: int = 96):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        if not (isinstance(size, numbers.Integral) and not isinstance(size, bool) and size > 0):
            raise ValueError(f"size is the image's side in pixels, a positive int, got {size!r}")
        self.render_mode, self.size = render_mode, int(size)
        self.observation_space = spaces.Box(np.array([0, -1, -1], np.float32),
                                            np.array([1, 1, 1], np.float32), dtype=np.float32)
        self.action_space = spaces.Discrete(1)  # nothing to control
        self._y = self._vy = 0.0
        self._t = 0

    def _obs(self) -> np.ndarray:
        return np.array([X, self._y, self._vy], dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._y, self._vy, self._t = float(self.np_random.uniform(*Y0_RANGE)), VY0, 0
        return self._obs(), {"bounced": False}

    def step(self, action):
        if self._t >= EPISODE_STEPS:
            raise RuntimeError(f"the episode has ended: call reset() first (it is "
                               f"truncated after {EPISODE_STEPS} steps)")
        if not self.action_space.contains(action):
            raise ValueError(f"FallingBall has a single no-op action 0, got {action!r}")
        y, vy, bounced = step_dynamics(np.float64(self._y), np.float64(self._vy))
        self._y, self._vy, self._t = float(y), float(vy), self._t + 1
        return self._obs(), 0.0, False, self._t >= EPISODE_STEPS, {"bounced": bool(bounced)}

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        s = self.size
        img = np.full((s, s, 3), 255, np.uint8)
        to_px = lambda v: (1 - (v + 1) / 2) * (s - 1)  # noqa: E731  world [-1, 1] → rows
        img[int(round(to_px(FLOOR))) - 1:, :] = (120, 120, 120)  # the floor
        rr, cc = np.mgrid[:s, :s]
        r_px = RADIUS / 2 * (s - 1)
        ball = (rr - to_px(self._y)) ** 2 + (cc - X * (s - 1)) ** 2 <= r_px ** 2
        img[ball] = (220, 60, 40)
        return img
