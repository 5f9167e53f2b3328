"""Per-episode metrics of thesis §5.3.2 (and §7.5), measured from positions.

Surface distance ``d = |p_r − p_h| − r_r − r_h``. Defaults are the thesis' definitions:

- ``discomfort_steps`` / ``discomfort_rate``: steps with some ``d`` under the discomfort
  distance; ``personal_space_compliance``: the fraction of steps with every ``d`` at least
  ``personal_space`` (0.5 m);
- ``distance_travelled`` (m), ``simulation_time`` (steps × dt, s), ``idle_time`` (steps
  moving under ``idle_speed`` m, × dt, s);
- ``human_collision``, ``max_steps_reached``, ``success`` (bools), ``cumulative_reward``,
  ``path_length`` (steps), ``outcome``.

The author's chapter-5 scripts measured two of these differently: personal space as a
2.02 m *centre* distance, and idle time as the steps with a "stop" command. Set
``metric_variant="author"`` in the config to get those readings.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from thesis_lib.envs.socnav.config import SocNavConfig


class EpisodeMetrics:
    def __init__(self, c: SocNavConfig):
        self.c = c
        self.steps = self.discomfort = self.compliant = self.idle = 0
        self.distance = self.reward = 0.0

    def update(self, old: np.ndarray, new: np.ndarray, d_humans: np.ndarray, r: float,
               stopped: bool) -> None:
        moved = math.hypot(new[0] - old[0], new[1] - old[1])
        self.steps += 1
        self.distance += moved
        self.reward += r
        d_min = float(d_humans.min()) if len(d_humans) else np.inf
        self.discomfort += d_min < self.c.discomfort_distance
        if self.c.metric_variant == "author":
            self.idle += stopped
            self.compliant += d_min + self.c.robot_radius + self.c.human_radius >= 2.02
        else:
            self.idle += moved < self.c.idle_speed
            self.compliant += d_min >= self.c.personal_space

    def finish(self, outcome: str, steps: int) -> dict[str, Any]:
        n = max(self.steps, 1)
        return {
            "outcome": outcome, "success": outcome == "success",
            "human_collision": outcome == "human_collision",
            "object_collision": outcome == "object_collision",
            "out_of_map": outcome == "out_of_map", "max_steps_reached": outcome == "timeout",
            "path_length": steps, "simulation_time": steps * self.c.dt,
            "distance_travelled": self.distance, "cumulative_reward": self.reward,
            "discomfort_steps": self.discomfort, "discomfort_rate": self.discomfort / n,
            "idle_time": self.idle * self.c.dt,
            "personal_space_compliance": self.compliant / n,
        }


#: The nine metrics of Figs 5.6/5.7 and which way is better (+1: higher, −1: lower).
NINE_METRICS = {"discomfort_rate": -1, "distance_travelled": -1, "simulation_time": -1,
                "human_collision": -1, "max_steps_reached": -1, "cumulative_reward": +1,
                "success": +1, "idle_time": -1, "personal_space_compliance": +1}


def dominated_by(means: Any, directions: dict[str, int] | None = None) -> dict[str, list[str]]:
    """Pareto check over methods: for each row of ``means`` (a DataFrame, one row per
    method, one column per metric), the methods at least as good on every metric and
    better on one. An empty list means the method is non-dominated."""
    directions = directions or NINE_METRICS
    signed = means[list(directions)].astype(float) * np.array(list(directions.values()))
    out: dict[str, list[str]] = {}
    for a, ra in signed.iterrows():
        out[a] = [b for b, rb in signed.iterrows()
                  if b != a and (rb >= ra).all() and (rb > ra).any()]
    return out
