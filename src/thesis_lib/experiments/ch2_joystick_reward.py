"""The reward along a scripted approach to the goal (thesis §2.5, Figure 2.3).

The notebook drives SocNavGym-v1 to the goal by joystick once per reward function and
keeps a *trace*: one row per step with ``seed``, ``reward_fn``, ``step``,
``goal_distance``, ``reward`` and ``outcome``. The thesis' claims are decided here from
that trace, on our stand-in for the SNGNN reward (``discomfort``).
"""

from __future__ import annotations

import pandas as pd

STAND_IN = "discomfort"
"""our stand-in for the SNGNN-based reward the thesis drove (not available here)"""


# ----- the thesis' claims, as checks on results ----
def rises_by_half_way(trace: pd.DataFrame, reward_fn: str = STAND_IN) -> pd.Series:
    """Per episode (index: seed), whether ``reward_fn``'s cumulative reward half-way
    through the episode (step ``len // 2``) is above its value after the first step."""
    rows = trace[trace["reward_fn"] == reward_fn]
    return rows.groupby("seed").apply(
        lambda g: g["reward"].cumsum().iloc[len(g) // 2] > g["reward"].cumsum().iloc[0],
        include_groups=False)


def reward_rises_on_approach(trace: pd.DataFrame, reward_fn: str = STAND_IN) -> bool:
    """§2.5, Fig 2.3: driving to the goal raises the reward. Holds when the cumulative
    reward is up by half-way in *every* episode (:func:`rises_by_half_way`); an exact
    comparison, no tolerance."""
    return bool(rises_by_half_way(trace, reward_fn).all())


def reward_not_strictly_negative(trace: pd.DataFrame, reward_fn: str = STAND_IN) -> bool:
    """§2.5: the reward is not strictly negative. Holds when some step of ``reward_fn``
    pays more than zero; an exact comparison, no tolerance."""
    return bool((trace.loc[trace["reward_fn"] == reward_fn, "reward"] > 0).any())
