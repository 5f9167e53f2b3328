"""The reward functions of the thesis' social-navigation runs, chosen by ``config.reward``.

- ``lite`` (chapter 7, LiteSocNavGym): out of map −0.5, goal +1, collision −0.5, timeout
  −0.3; otherwise −0.003 per step plus ``0.005 · (d_min − 0.5)`` when the nearest human's
  surface distance ``d_min`` is under 0.5 m. The constants live in the config.
- ``ch5`` (chapter 5): goal +1; collision, out of map and timeout −1; −0.0005 per step;
  ``0.01 · (d_min − 1.0)`` when ``d_min`` is under 1 m. SocNavGym-v1 gives the −0.0005
  only on steps with ``d_min`` under its 0.9999 m (``alive_in_discomfort_only``), and
  measures ``d_min`` to the segment each human sweeps next (``discomfort_measure``).
- ``simple`` (§2.5): +1 at the goal, −1 for a collision or leaving the map, 0 otherwise.
- ``discomfort``: the chapter-5 terminal values, a per-step discomfort cost summed over
  every human within ``discomfort_distance``, and a progress term
  ``progress_factor · (previous − current goal distance)``, as SocNavGym's SNGNN-based
  reward combines discomfort with progress. It stands in for that reward, whose trained
  graph network is not available: it is *not* SNGNN.
"""

from __future__ import annotations

import numpy as np

from thesis_lib.envs.socnav.config import SocNavConfig

OUTCOMES = ("success", "human_collision", "object_collision", "out_of_map", "timeout")


def reward(c: SocNavConfig, outcome: str | None, d_humans: np.ndarray,
           progress: float = 0.0) -> float:
    """The step's reward for ``outcome`` (``None`` while the episode goes on);
    ``progress`` is how much closer to its goal the robot got this step (m)."""
    if c.reward == "simple":
        return {"success": 1.0, "human_collision": -1.0, "object_collision": -1.0,
                "out_of_map": -1.0}.get(outcome or "", 0.0)
    if outcome is not None:
        terminal = {"success": c.goal_reward, "human_collision": c.collision_reward,
                    "object_collision": c.collision_reward, "out_of_map": c.out_of_map_reward,
                    "timeout": c.timeout_reward}
        return float(terminal[outcome])
    dd, r = c.discomfort_distance, c.alive_reward
    if c.reward == "discomfort":
        cost = c.discomfort_factor * np.clip(dd - d_humans, 0, None).sum() / dd
        return float(r - cost + c.progress_factor * progress)
    d_min = float(d_humans.min()) if len(d_humans) else np.inf
    if d_min < dd:
        return float(r + c.discomfort_factor * (d_min - dd))
    return 0.0 if c.alive_in_discomfort_only else float(r)
